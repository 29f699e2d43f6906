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
    (1..=wanted)
        .rev()
        .map(|m| dir.join("models").join(format!("min-{m:04}.json")))
        .find(|p| p.exists())
        .ok_or_else(|| {
            Error::user(format!("{}: no model saved at or before minute {at}", dir.display()))
        })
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
