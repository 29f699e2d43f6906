//! The s-bot experiments as one [`Family`] of the generic lifecycle (key `sbot`; the file's
//! `experiment_type` chooses the experiment). Progress is in generations; a checkpoint is
//! written every `dump_pop_genome_frequency` generations (where §3.5 logs the population,
//! the points a run can resume from), on Ctrl-C (after the generation) and at the end.

use std::path::{Path, PathBuf};

use serde_json::{Value as Json, json};

use super::config::{KEY, SbotExpConfig};
use super::run::SbotRun;
use super::{plot, view};
use crate::error;
use crate::lifecycle::{Experiment, Family, Report, Schedule, Summary};

pub struct SbotFamily;

impl Family for SbotFamily {
    type Config = SbotExpConfig;
    const KEY: &'static str = KEY;

    fn validate(config: &SbotExpConfig) -> Result<(), String> {
        config.validate()
    }
    fn schedule(config: &SbotExpConfig) -> Schedule {
        Schedule {
            seed: config.seed,
            total: config.num_generations as f64,
            unit: "generations",
            checkpoint_every: config.dump_pop_genome_frequency as f64,
            snapshot_every: None,
        }
    }
    fn set_seed(config: &mut SbotExpConfig, seed: u64) {
        config.seed = seed;
    }
    fn build(config: &SbotExpConfig) -> anyhow::Result<Box<dyn Experiment>> {
        Ok(Box::new(SbotRun::new(config.clone())?))
    }
    fn restore(config: &SbotExpConfig, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
        Ok(Box::new(SbotRun::restore(config.clone(), state)?))
    }
    fn view(config: &SbotExpConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
        let v = view::view(config, dir, at)?;
        let lines = vec![
            format!(
                "generation {} elite replayed: fitness {:.3}, {}",
                v.generation,
                v.fitness,
                if v.success { "success" } else { "no success" }
            ),
            format!("picture: {}", v.picture.display()),
            format!("replay: {}", v.animation.display()),
        ];
        Ok(Report { json: serde_json::to_value(&v)?, lines })
    }
    fn plot(config: &SbotExpConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
        plot::draw(config, dir)
    }
    fn batch(config: &SbotExpConfig, runs: &[Summary], out: &Path) -> Report {
        let get = |r: &Summary, k: &str| r.details.get(k).and_then(Json::as_f64);
        let mut lines = vec![format!("{}: {} runs", config.experiment_name, runs.len())];
        lines.push(format!(
            "{:>6} {:>11} {:>12} {:>8} {:>6} {:>8}",
            "seed", "generations", "best fitness", "success", "level", "wall/s"
        ));
        for r in runs {
            lines.push(format!(
                "{:>6} {:>11} {:>12.3} {:>7.1}% {:>6} {:>8.2}",
                r.seed,
                get(r, "generations").unwrap_or(f64::NAN),
                get(r, "best_fitness").unwrap_or(f64::NAN),
                100.0 * get(r, "success_rate").unwrap_or(f64::NAN),
                get(r, "level").map_or("-".into(), |l| l.to_string()),
                r.wall_seconds
            ));
        }
        let n = runs.len().max(1) as f64;
        let mean_success = runs.iter().filter_map(|r| get(r, "success_rate")).sum::<f64>() / n;
        let mean_wall = runs.iter().map(|r| r.wall_seconds).sum::<f64>() / n;
        lines.push(format!(
            "mean success rate {:.1}%, mean wall {mean_wall:.2} s; results: {}",
            100.0 * mean_success,
            out.display()
        ));
        Report {
            json: json!({ "runs": runs, "mean_success_rate": mean_success, "mean_wall_seconds": mean_wall }),
            lines,
        }
    }
}
