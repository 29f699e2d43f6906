//! `evojit view DIR [--at MINUTE]`: replays a saved controller (Experiment 1) or world model
//! (Experiment 2, planning with the model fixed, no learning) in a fresh simulator for
//! `run.view_min` simulated minutes, renders the trajectory and classifies the strategy.

use std::path::{Path, PathBuf};

use evojit_engine::model::Model;
use evojit_sim::khepera;
use serde::Serialize;

use super::config::ExperimentConfig;
use super::control::ProgramController;
use super::planner::{ModelController, Planner};
use super::render::{self, Scene};
use super::strategy::{self, Measures};
use super::track::Sample;
use super::{Controller, Khepera, Sensor};
use crate::backend;
use crate::error::{self, Error};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[derive(Clone, Debug, Serialize)]
pub struct ViewResult {
    pub model: PathBuf,
    pub strategy: String,
    pub collisions_per_min: f64,
    pub picture: PathBuf,
    pub measures: Measures,
}

/// The model file for `--at MINUTE` (the latest per-minute model at or before it), or the
/// final model.
pub fn model_path(dir: &Path, at: Option<f64>) -> error::Result<PathBuf> {
    let Some(at) = at else { return Ok(dir.join("model.json")) };
    let wanted = at.floor().max(1.0) as u64;
    // The saved minutes are listed, not probed one by one: `--at 1e9` must not stat a
    // billion names.
    let saved = std::fs::read_dir(dir.join("models"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| saved_minute(&e.file_name().to_string_lossy()))
        .filter(|&m| (1..=wanted).contains(&m))
        .max();
    saved.map(|m| dir.join("models").join(format!("min-{m:04}.json"))).ok_or_else(|| {
        Error::user(format!("{}: no model saved at or before minute {at}", dir.display()))
    })
}

/// The minute of a snapshot's file name, `min-NNNN.json`.
fn saved_minute(name: &str) -> Option<u64> {
    let digits = name.strip_prefix("min-")?.strip_suffix(".json")?;
    // Only the names the run writes (`{m:04}`), so that the path rebuilt from `m` exists.
    (digits.len() >= 4 && digits.bytes().all(|b| b.is_ascii_digit()))
        .then(|| digits.parse().ok())
        .flatten()
        .filter(|m| format!("{m:04}") == digits)
}

pub fn view(config: &ExperimentConfig, dir: &Path, at: Option<f64>) -> error::Result<ViewResult> {
    let path = model_path(dir, at)?;
    let model = Model::load(&path).map_err(|e| Error::user(e.to_string()))?;
    let run = config.run();
    let evaluator = backend::evaluator::<i32>(run.backend);
    let mut controller: Box<dyn Controller> = match config {
        ExperimentConfig::Direct(_) => Box::new(ProgramController {
            machine: model.machine.clone(),
            evaluator,
            program: model.program(),
        }),
        ExperimentConfig::Memory(c) => Box::new(ModelController {
            planner: Planner { machine: model.machine.clone(), evaluator },
            model: model.program(),
            state: 0,
            ties: c.memory.ties,
            rng: Xoshiro256PlusPlus::seed_from_u64(run.seed),
        }),
    };
    let (mut world, id) = super::new_world(config.arena(), config.robot(), run.seed)?;
    let periods = (run.view_min * 60.0 / khepera::CONTROL_PERIOD).round() as u64;
    let mut samples = Vec::with_capacity(periods as usize + 1);
    let mut ir = Khepera { world: &mut world, id }.read();
    samples.push(Sample::of(&world, id, (0, 0), ir));
    for _ in 0..periods {
        let m = controller.act(&ir);
        world.control_step(id, m.0, m.1, khepera::CONTROL_PERIOD);
        ir = Khepera { world: &mut world, id }.read();
        samples.push(Sample::of(&world, id, m, ir));
    }
    let (s, measures) = strategy::classify(&samples);
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let picture = dir.join(format!("view-{stem}.svg"));
    render::trajectory_svg(
        &picture,
        &Scene::of(&world),
        &samples,
        0.0,
        &format!("{}: {} replayed for {:.1} min ({})", config.name(), stem, run.view_min, s.name()),
    )?;
    Ok(ViewResult {
        model: path,
        strategy: s.name().into(),
        collisions_per_min: measures.collisions_per_min,
        picture,
        measures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_picks_the_latest_saved_minute_at_or_before_it() {
        let dir = std::env::temp_dir().join(format!("evojit-view-at-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("models")).unwrap();
        for m in [1, 3, 12] {
            std::fs::write(dir.join("models").join(format!("min-{m:04}.json")), "{}").unwrap();
        }
        // Not a name the run writes: never picked.
        std::fs::write(dir.join("models/min-7.json"), "{}").unwrap();
        let at = |x: f64| {
            model_path(&dir, Some(x)).map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        };
        assert_eq!(at(0.5).unwrap(), "min-0001.json");
        assert_eq!(at(2.9).unwrap(), "min-0001.json");
        assert_eq!(at(8.0).unwrap(), "min-0003.json");
        // Far beyond the run: the last snapshot, at once (this probed 1e9 names before).
        assert_eq!(at(1e9).unwrap(), "min-0012.json");
        assert_eq!(at(f64::MAX).unwrap(), "min-0012.json");
        std::fs::remove_dir_all(dir.join("models")).unwrap();
        let err = at(5.0).unwrap_err().to_string();
        assert!(err.contains("no model saved at or before minute 5"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
