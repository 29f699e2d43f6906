//! Both Khepera experiments as [`Family`]s of the generic lifecycle: Experiment 1 (direct
//! control, key `khepera-direct`) and Experiment 2 (the memory-based world model, key
//! `khepera-memory`). Progress is in simulated minutes; the best program is saved every
//! simulated minute as `models/min-NNNN.json`.

use std::path::{Path, PathBuf};

use serde_json::Value as Json;

use super::config::{ControlConfig, DIRECT, ExperimentConfig, MEMORY, MemoryExpConfig, RunConfig};
use super::control::ControlExperiment;
use super::memory::MemoryExperiment;
use super::run::{self, Adapter};
use super::{batch, view};
use crate::error;
use crate::lifecycle::{Experiment, Family, Report, Schedule, Summary};

/// Experiment 1: direct control without memory.
pub struct ControlFamily;

/// Experiment 2: the memory-based world model.
pub struct MemoryFamily;

fn schedule(run: &RunConfig) -> Schedule {
    Schedule {
        seed: run.seed,
        total: run.duration_min,
        unit: "simulated minutes",
        checkpoint_every: run.checkpoint_every_min,
        snapshot_every: Some((1.0, "min")),
    }
}

fn view_report(config: &ExperimentConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
    let v = view::view(config, dir, at)?;
    let lines = vec![
        format!(
            "replayed {}: {} , {:.1} collisions/min",
            v.model.display(),
            v.strategy,
            v.collisions_per_min
        ),
        format!("picture: {}", v.picture.display()),
    ];
    Ok(Report { json: serde_json::to_value(&v)?, lines })
}

impl Family for ControlFamily {
    type Config = ControlConfig;
    const KEY: &'static str = DIRECT;

    fn validate(config: &ControlConfig) -> Result<(), String> {
        config.validate()
    }
    fn schedule(config: &ControlConfig) -> Schedule {
        schedule(&config.run)
    }
    fn set_seed(config: &mut ControlConfig, seed: u64) {
        config.run.seed = seed;
    }
    fn build(config: &ControlConfig) -> anyhow::Result<Box<dyn Experiment>> {
        let run = Box::new(ControlExperiment::new(config.clone())?);
        Ok(Box::new(Adapter { config: ExperimentConfig::Direct(config.clone()), run }))
    }
    fn restore(config: &ControlConfig, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
        let run = Box::new(ControlExperiment::restore(config.clone(), state)?);
        Ok(Box::new(Adapter { config: ExperimentConfig::Direct(config.clone()), run }))
    }
    fn view(config: &ControlConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
        view_report(&ExperimentConfig::Direct(config.clone()), dir, at)
    }
    fn plot(config: &ControlConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
        run::plot(&ExperimentConfig::Direct(config.clone()), dir)
    }
    fn batch(_: &ControlConfig, runs: &[Summary], out: &Path) -> Report {
        batch::table(runs, out)
    }
}

impl Family for MemoryFamily {
    type Config = MemoryExpConfig;
    const KEY: &'static str = MEMORY;

    fn validate(config: &MemoryExpConfig) -> Result<(), String> {
        config.validate()
    }
    fn schedule(config: &MemoryExpConfig) -> Schedule {
        schedule(&config.run)
    }
    fn set_seed(config: &mut MemoryExpConfig, seed: u64) {
        config.run.seed = seed;
    }
    fn build(config: &MemoryExpConfig) -> anyhow::Result<Box<dyn Experiment>> {
        let run = Box::new(MemoryExperiment::new(config.clone())?);
        Ok(Box::new(Adapter { config: ExperimentConfig::Memory(config.clone()), run }))
    }
    fn restore(config: &MemoryExpConfig, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
        let run = Box::new(MemoryExperiment::restore(config.clone(), state)?);
        Ok(Box::new(Adapter { config: ExperimentConfig::Memory(config.clone()), run }))
    }
    fn view(config: &MemoryExpConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
        view_report(&ExperimentConfig::Memory(config.clone()), dir, at)
    }
    fn plot(config: &MemoryExpConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
        run::plot(&ExperimentConfig::Memory(config.clone()), dir)
    }
    fn batch(_: &MemoryExpConfig, runs: &[Summary], out: &Path) -> Report {
        batch::table(runs, out)
    }
}
