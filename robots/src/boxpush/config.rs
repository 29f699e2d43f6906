//! The GP stage's part of the experiment files (`[gp]`, shared by `boxpush-gp` and the
//! GP+RL experiments) and the `boxpush-gp` file itself.
//!
//! Every table rejects unknown keys; [`GpSection::validate`] checks ranges and names the
//! field (`gp.tree.population = 1: must be in 2..=10000000`).

use evojit_engine::BackendKind;
use evojit_engine::tree::{PrimitiveSet, TreeParams, TreeRunError};
use evojit_sim::boxpush::{IdealParams, StartSpec};
use serde::{Deserialize, Serialize};

use crate::config_check::{within, within_because};

pub const GP_KEY: &str = "boxpush-gp";

/// `[gp]`: the ideal simulator, the trials and the tree GP.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpSection {
    /// Evaluation backend of the control programs: `interp`, `jit` or `auto`.
    pub backend: BackendKind,
    pub generations: usize,
    /// Random starts per fitness evaluation, redrawn every generation.
    pub trials: usize,
    /// Actions per trial at most.
    pub max_steps: usize,
    /// A trial also ends, failed, after this many moves that did not move the box (0: only
    /// the goal and `max_steps` end a trial). Programs that circle forever stop early.
    pub idle_limit: usize,
    /// Share the simulated trajectories of a generation's programs (one trie of world
    /// states per start, `boxpush::trie`): the same results, fewer simulated moves. Off:
    /// every trial simulates every move (the plain path, kept to check and to measure).
    #[serde(default = "yes")]
    pub share_trials: bool,
    /// Parsimony: added to a program's error per node, so that of two programs that push
    /// about as well the smaller wins (seed 001's evolved programs were small, and every
    /// action node gets a Q-table to fill in the RL stage). 0 (default): none.
    #[serde(default)]
    pub size_penalty: f64,
    pub tree: TreeParams,
    pub world: IdealParams,
    pub start: StartSpec,
}

fn yes() -> bool {
    true
}

impl GpSection {
    pub fn validate(&self) -> Result<(), String> {
        let set = PrimitiveSet::box_pushing();
        self.tree.validate(&set).map_err(|e| match e {
            TreeRunError::Limits(l) => format!("gp.tree.operators.{l}"),
            other => format!("gp.{other}"),
        })?;
        // A tournament draws this many members per selection: more than the population
        // only repeats them (and 10^11 draws per child never end).
        let t = &self.tree;
        within_because(
            "gp.tree.tournament_size",
            t.tournament_size,
            1,
            t.population,
            "gp.tree.population",
        )?;
        if !(self.size_penalty.is_finite() && self.size_penalty >= 0.0) {
            return Err(format!(
                "gp.size_penalty = {}: must be finite and >= 0",
                self.size_penalty
            ));
        }
        within("gp.generations", self.generations, 1, 100_000)?;
        within("gp.trials", self.trials, 1, 100_000)?;
        within("gp.max_steps", self.max_steps, 1, 100_000)?;
        self.world.validate("gp.world")?;
        self.start.validate("gp.start")
    }
}

/// `[run]` of `boxpush-gp`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpRun {
    pub seed: u64,
    /// Generations between checkpoints.
    pub checkpoint_every: usize,
    /// Fresh random trials for the final success rate.
    pub fresh_trials: usize,
}

/// The `boxpush-gp` experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpConfig {
    pub experiment: String,
    pub run: GpRun,
    pub gp: GpSection,
}

impl GpConfig {
    pub fn validate(&self) -> Result<(), String> {
        if self.run.checkpoint_every == 0 {
            return Err("run.checkpoint_every = 0: must be at least 1 generation".into());
        }
        within("run.fresh_trials", self.run.fresh_trials, 1, 100_000)?;
        self.gp.validate()
    }
}
