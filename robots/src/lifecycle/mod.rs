//! One experiment lifecycle for every family (seed 003 §3.5): run, checkpoint, resume, view,
//! plot, batch, the results folder and the JSON summary, written once.
//!
//! A family (Khepera direct control, Khepera memory, and the ones to come) implements
//! [`Family`]: its config type *is* its TOML file, it builds an [`Experiment`] from a config
//! (or restores one from checkpoint state, validated), and it knows how to finish, view,
//! plot and aggregate a batch. `evojit run FILE` reads the file's `experiment` key and finds
//! the family in a [`Registry`] (the shipped one: `crate::families::registry`).
//!
//! Results folder: `header.json` (format, version, experiment, seed, the full config),
//! `log.ndjson` (one record per [`Experiment::advance`]), `checkpoint.json` (periodic, on
//! interrupt and at the end: the experiment's state plus the log's byte length),
//! `models/<prefix>-NNNN.json` snapshots when the family asks for them, `summary.json` and
//! the family's pictures. Resuming truncates the log to the checkpoint's length, so a
//! resumed run writes exactly the log of an uninterrupted one.

pub mod batch;
pub mod file;
pub mod registry;
pub mod run;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value as Json;

use crate::error;

pub use batch::{BatchSummary, batch, parse_seeds};
pub use registry::{Registry, Setup};
pub use run::{Outcome, launch, plot, resume, view};

/// A running experiment, advanced one log record at a time.
pub trait Experiment: Send {
    /// How far the run is, in its family's progress unit ([`Schedule::unit`]).
    fn progress(&self) -> f64;
    /// Runs until the next log record and returns it.
    fn advance(&mut self) -> anyhow::Result<Json>;
    /// A short status for a progress bar, from the last record.
    fn status(&self, record: &Json) -> String {
        let _ = record;
        String::new()
    }
    /// The full state for a checkpoint ([`Family::restore`] reads it back).
    fn state(&mut self) -> anyhow::Result<Json>;
    /// The current best individual as a file (written as a periodic snapshot).
    fn snapshot(&self) -> anyhow::Result<Json>;
    /// Files to leave beside an interrupt checkpoint (e.g. the track so far).
    fn on_interrupt(&self, dir: &Path) -> anyhow::Result<()> {
        let _ = dir;
        Ok(())
    }
    /// Ends the run: writes the family's final files and pictures into `dir` and returns
    /// the family's part of the summary.
    fn finish(&self, dir: &Path) -> anyhow::Result<Finished>;
}

/// What a finished experiment reports.
#[derive(Clone, Debug)]
pub struct Finished {
    /// Family-specific summary fields (a JSON object, merged into `summary.json`).
    pub details: Json,
    pub pictures: Vec<PathBuf>,
    /// The report for people, one line each.
    pub lines: Vec<String>,
}

/// How long a run lasts and how often it is saved, in the family's progress unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    pub seed: u64,
    pub total: f64,
    /// e.g. "simulated minutes", "generations", "levels".
    pub unit: &'static str,
    pub checkpoint_every: f64,
    /// A snapshot of the best individual every this many units, as
    /// `models/<prefix>-NNNN.json` (NNNN = units, 1-based).
    pub snapshot_every: Option<(f64, &'static str)>,
}

/// `run`/`resume`/`batch` summary: the common fields and the family's own.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub experiment: String,
    pub seed: u64,
    pub progress: f64,
    pub unit: String,
    pub wall_seconds: f64,
    pub results: PathBuf,
    pub pictures: Vec<PathBuf>,
    #[serde(flatten)]
    pub details: serde_json::Map<String, Json>,
    #[serde(skip)]
    pub lines: Vec<String>,
}

/// What a command shows: one JSON object with `--json`, the lines otherwise.
#[derive(Clone, Debug)]
pub struct Report {
    pub json: Json,
    pub lines: Vec<String>,
}

/// How a run is driven: where it writes, how it is stopped, who watches it.
#[derive(Clone, Default)]
pub struct RunOptions {
    /// Results folder (default: `results/<experiment>-seed<N>`).
    pub out: Option<PathBuf>,
    /// Set from outside (Ctrl-C): finish the current record, checkpoint, return
    /// [`Outcome::Interrupted`].
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Behave as if interrupted once progress reaches this (for tests and scripts).
    pub interrupt_at: Option<f64>,
    pub progress: Option<Arc<dyn Progress>>,
}

/// Watches a run (a progress bar); called from the driving thread.
pub trait Progress: Send + Sync {
    fn start(&self, total: f64, unit: &str);
    fn update(&self, position: f64, status: &str);
    fn finish(&self);
}

/// A family of experiments: one `experiment = "KEY"` in its files.
pub trait Family: Send + Sync + 'static {
    /// The experiment file: a serde struct that rejects unknown fields.
    type Config: Clone + Serialize + DeserializeOwned + Send + Sync + 'static;
    /// The file's `experiment` key.
    const KEY: &'static str;
    /// Range checks, `section.field = value: allowed range` on failure.
    fn validate(config: &Self::Config) -> Result<(), String>;
    fn schedule(config: &Self::Config) -> Schedule;
    fn set_seed(config: &mut Self::Config, seed: u64);
    /// A fresh run from the config and its seed.
    fn build(config: &Self::Config) -> anyhow::Result<Box<dyn Experiment>>;
    /// A run restored from checkpoint state; must reject state that does not fit the config.
    fn restore(config: &Self::Config, state: &Json) -> anyhow::Result<Box<dyn Experiment>>;
    /// `evojit view DIR [--at X]`: replays what a results folder saved.
    fn view(config: &Self::Config, dir: &Path, at: Option<f64>) -> error::Result<Report>;
    /// `evojit plot DIR`: redraws the pictures from the saved files.
    fn plot(config: &Self::Config, dir: &Path) -> error::Result<Vec<PathBuf>>;
    /// `evojit batch`: the table over seeds (beside the paper's, where it has one).
    fn batch(config: &Self::Config, runs: &[Summary], out: &Path) -> Report;
}
