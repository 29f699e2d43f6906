//! The GP stage as an experiment family (key `boxpush-gp`): progress in generations, one log
//! record per generation, the best program saved as `model.json` (a tree model) and printed
//! as an S-expression (`best.txt`), its share of fresh random trials reaching the goal in
//! the summary (`gp_success_rate`, `gp_seconds`).

use std::path::{Path, PathBuf};

use evojit_engine::tree::control::{self, World};
use evojit_engine::tree::{PrimitiveSet, Tree, TreeModel};
use evojit_sim::boxpush::{IdealSim, Scene};
use serde_json::{Value as Json, json};

use super::config::{GP_KEY, GpConfig, GpSection};
use super::gp::{FRESH, GpStage, IdealWorld, starts};
use super::render;
use crate::error::{self, Error};
use crate::lifecycle::{Experiment, Family, Finished, Report, Schedule, Summary};
use crate::output;

/// Seed 001 §2.2.2's GP stage.
pub struct GpFamily;

struct GpExperiment {
    config: GpConfig,
    stage: GpStage,
}

impl Experiment for GpExperiment {
    fn progress(&self) -> f64 {
        self.stage.generation() as f64
    }
    fn advance(&mut self) -> anyhow::Result<Json> {
        Ok(self.stage.step())
    }
    fn status(&self, r: &Json) -> String {
        format!(
            "best {:.4} reached {:.2}",
            r["best"].as_f64().unwrap_or(0.0),
            r["best_reached"].as_f64().unwrap_or(0.0)
        )
    }
    fn state(&mut self) -> anyhow::Result<Json> {
        self.stage.state()
    }
    fn snapshot(&self) -> anyhow::Result<Json> {
        let (best, _) = self.stage.best();
        Ok(serde_json::to_value(TreeModel::new(&self.stage.evo.set, best, None))?)
    }
    fn finish(&self, dir: &Path) -> anyhow::Result<Finished> {
        let set = &self.stage.evo.set;
        let (best, err) = self.stage.best();
        let model = TreeModel::new(set, best, None);
        output::write_atomic(&dir.join("model.json"), model.to_json().as_bytes())?;
        let sexpr = best.to_sexpr(set);
        output::write_atomic(&dir.join("best.txt"), format!("{sexpr}\n").as_bytes())?;
        let success = self.stage.fresh_success(best, self.config.run.fresh_trials);
        let records = render::read_log(dir).map_err(|e| anyhow::anyhow!("{e}"))?;
        let fit = dir.join("fitness.svg");
        render::fitness_svg(&fit, &records)?;
        let lines = vec![
            format!("best program ({} nodes, error {err:.4}): {sexpr}", best.len()),
            format!(
                "fresh trials reaching the goal: {:.1} % of {}; GP stage {:.2} s wall ({} backend)",
                100.0 * success,
                self.config.run.fresh_trials,
                self.stage.seconds,
                self.stage.runner.name()
            ),
        ];
        Ok(Finished {
            details: json!({
                "gp_success_rate": success,
                "gp_seconds": self.stage.seconds,
                "best_error": err,
                "best_size": best.len(),
                "best_program": sexpr,
                "backend": self.stage.runner.name(),
            }),
            pictures: vec![fit],
            lines,
        })
    }
}

/// Runs `tree` from `scene` in the ideal world, recording the scene after every step.
pub fn ideal_track(
    section: &GpSection,
    set: &PrimitiveSet,
    tree: &Tree,
    scene: Scene,
) -> Vec<Scene> {
    struct Rec<'a> {
        w: IdealWorld,
        track: &'a mut Vec<Scene>,
    }
    impl World for Rec<'_> {
        fn sense(&self, s: usize) -> usize {
            self.w.sense(s)
        }
        fn act(&mut self, a: usize, n: usize) {
            self.w.act(a, n);
            self.track.push(*self.w.sim.scene());
        }
        fn done(&self) -> bool {
            self.w.done()
        }
    }
    let mut track = vec![scene];
    let mut rec = Rec {
        w: IdealWorld { sim: IdealSim::new(&section.world, scene), idle_limit: section.idle_limit },
        track: &mut track,
    };
    let _ = control::run_trial(tree, set, &mut rec, section.max_steps);
    track
}

fn load_model(dir: &Path) -> error::Result<Tree> {
    let (_, tree) =
        TreeModel::load(&dir.join("model.json")).map_err(|e| Error::user(e.to_string()))?;
    Ok(tree)
}

impl Family for GpFamily {
    type Config = GpConfig;
    const KEY: &'static str = GP_KEY;

    fn validate(config: &GpConfig) -> Result<(), String> {
        config.validate()
    }
    fn schedule(config: &GpConfig) -> Schedule {
        Schedule {
            seed: config.run.seed,
            total: config.gp.generations as f64,
            unit: "generations",
            checkpoint_every: config.run.checkpoint_every as f64,
            snapshot_every: None,
        }
    }
    fn set_seed(config: &mut GpConfig, seed: u64) {
        config.run.seed = seed;
    }
    fn build(config: &GpConfig) -> anyhow::Result<Box<dyn Experiment>> {
        let stage = GpStage::new(&config.gp, config.run.seed)?;
        Ok(Box::new(GpExperiment { config: config.clone(), stage }))
    }
    fn restore(config: &GpConfig, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
        let stage = GpStage::restore(&config.gp, config.run.seed, state)?;
        Ok(Box::new(GpExperiment { config: config.clone(), stage }))
    }
    /// Replays the saved best program on the first fresh start (`--at K`: the K-th) and draws it.
    fn view(config: &GpConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
        let tree = load_model(dir)?;
        let set = PrimitiveSet::box_pushing();
        let k = at.unwrap_or(0.0).max(0.0) as usize;
        let scene = starts(&config.gp.start, config.run.seed, FRESH, k + 1)[k];
        let track = ideal_track(&config.gp, &set, &tree, scene);
        let w = &config.gp.world;
        let pic = dir.join(format!("view-trial-{k}.svg"));
        let mut sim = IdealSim::new(w, scene);
        if let Some(last) = track.last() {
            sim.reset(*last);
        }
        let title =
            format!("fresh trial {k}: {} steps, reached {}", track.len() - 1, sim.reached());
        render::trial_svg(&pic, &title, &track, (w.robot_radius, w.box_radius, w.goal_radius))?;
        Ok(Report {
            json: json!({"trial": k, "steps": track.len() - 1, "reached": sim.reached(), "picture": pic, "program": tree.to_sexpr(&set)}),
            lines: vec![tree.to_sexpr(&set), title, format!("picture: {}", pic.display())],
        })
    }
    fn plot(_: &GpConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
        let records = render::read_log(dir)?;
        let fit = dir.join("fitness.svg");
        render::fitness_svg(&fit, &records)?;
        Ok(vec![fit])
    }
    fn batch(_: &GpConfig, runs: &[Summary], out: &Path) -> Report {
        let get =
            |r: &Summary, k: &str| r.details.get(k).and_then(Json::as_f64).unwrap_or(f64::NAN);
        let mut lines = vec![format!(
            "{:>6} {:>10} {:>10} {:>8} {:>8}",
            "seed", "success%", "gp_s", "size", "error"
        )];
        for r in runs {
            lines.push(format!(
                "{:>6} {:>10.1} {:>10.2} {:>8} {:>8.4}",
                r.seed,
                100.0 * get(r, "gp_success_rate"),
                get(r, "gp_seconds"),
                get(r, "best_size"),
                get(r, "best_error")
            ));
        }
        let (m, sd) = super::stats::mean_sd(
            &runs.iter().map(|r| get(r, "gp_success_rate")).collect::<Vec<_>>(),
        );
        let (tm, tsd) =
            super::stats::mean_sd(&runs.iter().map(|r| get(r, "gp_seconds")).collect::<Vec<_>>());
        lines.push(format!(
            "success {:.1} ± {:.1} %, GP stage {tm:.2} ± {tsd:.2} s over {} seeds (target: >= 95 %, <= 2 s; the paper: ~10 min on an Athlon XP 1800+)",
            100.0 * m,
            100.0 * sd,
            runs.len()
        ));
        lines.push(format!("results: {}", out.display()));
        Report {
            json: json!({"runs": runs.len(), "gp_success_mean": m, "gp_success_sd": sd, "gp_seconds_mean": tm, "gp_seconds_sd": tsd}),
            lines,
        }
    }
}
