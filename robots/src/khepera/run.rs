//! The Khepera experiments inside the generic lifecycle: what both of them are while they
//! run ([`KheperaRun`]), and the [`Adapter`] that gives them the lifecycle's
//! [`Experiment`] face (progress in simulated minutes, per-minute model snapshots, the
//! track and pictures at the end).
//!
//! Besides the lifecycle's files, a Khepera results folder holds `models/min-NNNN.json`
//! (the best program at each simulated minute, for `view --at`), `model.json`, `track.json`
//! (per-period samples and the arena scene), `fitness.svg`, `collisions.svg` and
//! `trajectory.svg`.

use std::path::{Path, PathBuf};

use evojit_engine::model::Model;
use evojit_sim::World;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::config::ExperimentConfig;
use super::emergence::time_to_avoidance;
use super::render::{self, Scene, Series};
use super::strategy;
use super::track::{self, Sample};
use crate::error::{self, Error};
use crate::lifecycle::{Experiment, Finished};
use crate::output;

/// A running Khepera experiment, advanced one log record at a time.
pub trait KheperaRun: Send {
    fn sim_seconds(&self) -> f64;
    /// Runs until the next log record and returns it.
    fn advance(&mut self) -> anyhow::Result<Json>;
    /// The full state for a checkpoint.
    fn state(&mut self) -> anyhow::Result<Json>;
    /// The current best program as a model file.
    fn model(&self) -> Model;
    fn track(&self) -> &[Sample];
    fn world(&self) -> &World;
    /// Simulated seconds from which the behaviour is the learned one (after the memory
    /// experiment's childhood; infinite while it lasts). Avoidance is only looked for there.
    fn learning_from(&self) -> f64 {
        0.0
    }
}

/// The stored track and the arena it ran in.
#[derive(Serialize, Deserialize)]
pub struct TrackFile {
    pub scene: Scene,
    pub samples: Vec<Sample>,
}

/// A [`KheperaRun`] as a lifecycle [`Experiment`].
pub struct Adapter {
    pub config: ExperimentConfig,
    pub run: Box<dyn KheperaRun>,
}

impl Adapter {
    fn track_file(&self) -> TrackFile {
        TrackFile { scene: Scene::of(self.run.world()), samples: self.run.track().to_vec() }
    }
}

impl Experiment for Adapter {
    fn progress(&self) -> f64 {
        self.run.sim_seconds() / 60.0
    }

    fn advance(&mut self) -> anyhow::Result<Json> {
        self.run.advance()
    }

    fn status(&self, record: &Json) -> String {
        record["strategy"].as_str().unwrap_or_default().to_string()
    }

    fn state(&mut self) -> anyhow::Result<Json> {
        self.run.state()
    }

    fn snapshot(&self) -> anyhow::Result<Json> {
        Ok(serde_json::to_value(self.run.model())?)
    }

    fn on_interrupt(&self, dir: &Path) -> anyhow::Result<()> {
        output::write_json(&dir.join("track.json"), &self.track_file())
    }

    fn finish(&self, dir: &Path) -> anyhow::Result<Finished> {
        let config = &self.config;
        let run = config.run();
        let model_path = dir.join("model.json");
        output::write_json(&model_path, &self.run.model())?;
        let tf = self.track_file();
        output::write_json(&dir.join("track.json"), &tf)?;
        let pictures = draw_plots(dir, config, &tf)?;
        let (strategy, measures) = strategy::classify(track::last(&tf.samples, 60.0));
        let avoidance = time_to_avoidance(
            &tf.samples,
            run.avoidance_window_s,
            run.avoidance_min_speed,
            self.run.learning_from(),
        )
        .map(|t| t / 60.0);
        let sim_minutes = self.run.sim_seconds() / 60.0;
        let collisions = self.run.world().collisions(evojit_sim::RobotId(0));
        let mut lines = vec![
            format!("{} seed {}: {sim_minutes:.2} simulated minutes", config.name(), run.seed),
            format!("strategy (last minute): {}", strategy.name()),
        ];
        match avoidance {
            Some(t) => {
                lines.push(format!("obstacle avoidance emerged at {t:.2} simulated minutes"))
            }
            None => {
                lines.push(
                    "obstacle avoidance did not emerge (no collision-free minute at speed)".into(),
                );
                lines.push(format!("(how this reproduction stands: docs/{}.md)", config.name()));
            }
        }
        lines.push(format!(
            "collisions: {collisions} in all, {:.1} per minute over the last minute",
            measures.collisions_per_min
        ));
        lines.push(format!("model: {}", model_path.display()));
        Ok(Finished {
            details: json!({
                "strategy": strategy.name(),
                // When the final strategy first appeared for good (Table 3's "time").
                "strategy_since_min": strategy_since(dir, strategy.name()),
                "time_to_avoidance_min": avoidance,
                "collisions_per_min_last": measures.collisions_per_min,
                "collisions": collisions,
                "sim_minutes": sim_minutes,
                "model": model_path,
                "measures": measures,
            }),
            pictures,
            lines,
        })
    }
}

/// The start of the final unbroken stretch of log records showing `name`.
fn strategy_since(dir: &Path, name: &str) -> Option<f64> {
    let log = std::fs::read_to_string(dir.join("log.ndjson")).ok()?;
    let recs: Vec<Json> = log.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    let mut since = None;
    for r in &recs {
        let t = r["t_min"].as_f64().unwrap_or(0.0);
        if r["strategy"].as_str() == Some(name) {
            since.get_or_insert(t);
        } else {
            since = None;
        }
    }
    since
}

/// Draws fitness.svg, collisions.svg and trajectory.svg from the log and the track.
pub fn draw_plots(
    dir: &Path,
    config: &ExperimentConfig,
    tf: &TrackFile,
) -> anyhow::Result<Vec<PathBuf>> {
    let log = std::fs::read_to_string(dir.join("log.ndjson")).unwrap_or_default();
    let recs: Vec<Json> = log.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    let col = |f: &dyn Fn(&Json) -> Option<f64>| -> Vec<(f64, f64)> {
        recs.iter().filter_map(|r| Some((r["t_min"].as_f64()?, f(r)?))).collect()
    };
    let control = matches!(config, ExperimentConfig::Direct(_));
    let (what, ylab) = if control {
        ("population fitness (eq. 3)", "fitness")
    } else {
        ("world-model error over the memory buffer", "SAE")
    };
    let fitness = dir.join("fitness.svg");
    render::plot_svg(
        &fitness,
        &format!("{}: {what}", config.name()),
        "simulated minutes",
        ylab,
        &[
            Series {
                name: "best".into(),
                points: col(&|r| r["best"].as_f64()),
                color: plotters::style::RGBColor(200, 30, 30),
            },
            Series {
                name: "median".into(),
                points: col(&|r| r["quartiles"][1].as_f64()),
                color: plotters::style::RGBColor(30, 30, 200),
            },
        ],
    )?;
    let collisions = dir.join("collisions.svg");
    render::plot_svg(
        &collisions,
        &format!("{}: collisions per simulated minute", config.name()),
        "simulated minutes",
        "collisions / min",
        &[Series {
            name: "collisions/min".into(),
            points: render::collisions_per_minute(&tf.samples),
            color: plotters::style::RGBColor(30, 140, 30),
        }],
    )?;
    let trajectory = dir.join("trajectory.svg");
    let end = tf.samples.last().map_or(0.0, |s| s.t);
    let from = end - config.run().view_min * 60.0;
    let (s, _) = strategy::classify(track::last(&tf.samples, 60.0));
    render::trajectory_svg(
        &trajectory,
        &tf.scene,
        &tf.samples,
        from,
        &format!(
            "{} seed {}: last {:.1} min ({})",
            config.name(),
            config.run().seed,
            config.run().view_min,
            s.name()
        ),
    )?;
    Ok(vec![fitness, collisions, trajectory])
}

/// `evojit plot DIR`: redraws the plots from the log and the track.
pub fn plot(config: &ExperimentConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
    let path = dir.join("track.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::user(format!("{}: {e} (has the run finished?)", path.display())))?;
    let tf: TrackFile =
        serde_json::from_str(&text).map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
    Ok(draw_plots(dir, config, &tf)?)
}
