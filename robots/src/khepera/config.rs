//! The experiment files: one serde struct per experiment *is* its TOML file.
//!
//! A file starts with `experiment = "khepera-direct"` or `experiment = "khepera-memory"`,
//! which selects the struct; every table rejects unknown keys, and [`validate`](ControlConfig::validate)
//! checks ranges. Errors are one line: `FILE:LINE: [section] message` for syntax and unknown
//! keys, `FILE: section.field = value: allowed range` for values. The resolved struct (defaults
//! filled in) is echoed into `header.json`, so a results folder always records its experiment.

use std::path::Path;

use evojit_engine::{BackendKind, GpParams};
use evojit_sim::ArenaConfig;
use serde::{Deserialize, Serialize};

use crate::config_check::{within, within_because};
use crate::error::{self, Error};
use crate::lifecycle::file;

pub const DIRECT: &str = "khepera-direct";
pub const MEMORY: &str = "khepera-memory";

/// The shipped experiment files (also the embedded defaults).
pub const DIRECT_TOML: &str = include_str!("../../experiments/khepera-direct.toml");
pub const MEMORY_TOML: &str = include_str!("../../experiments/khepera-memory.toml");

/// How simulated time relates to wall time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeMode {
    /// Simulated time; a fixed amount of GP work per control period; reproducible.
    Accelerated,
    /// The robot's 300 ms are wall-clock and learning runs as fast as it can (the paper's).
    Realtime,
}

/// `[run]`: length, clock, bookkeeping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub seed: u64,
    /// Simulated minutes.
    pub duration_min: f64,
    pub time_mode: TimeMode,
    /// Simulated minutes between checkpoints (a killed run resumes from the last one).
    pub checkpoint_every_min: f64,
    /// Simulated seconds between log records (the direct experiment logs once per
    /// generation equivalent and ignores this).
    pub log_every_s: f64,
    /// Evaluation backend (`interp`, `jit`, `auto`), chosen through `backend::evaluator`.
    pub backend: BackendKind,
    /// Control periods between trajectory samples.
    pub record_every_periods: u32,
    /// Length of the obstacle-avoidance window (s): see `emergence`.
    pub avoidance_window_s: f64,
    /// Minimum mean forward speed in the window, as a fraction of top speed.
    pub avoidance_min_speed: f64,
    /// Simulated minutes `evojit view` replays.
    pub view_min: f64,
}

/// `[robot]`: the Khepera and where it starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// IR noise σ in reading units (the sim's default is 20).
    pub ir_noise: f64,
    /// Relative wheel-speed noise (the sim's default is 0.03).
    pub motor_noise: f64,
    /// Clearance (m) of the random start pose from everything.
    pub start_clearance: f64,
    /// Wheel speed (m/s) per motor level; the sim's Khepera default is 0.008 (one Khepera
    /// speed unit). The seed does not say which commands its 16 levels were sent as.
    #[serde(default = "default_speed_per_level")]
    pub speed_per_level: f64,
    /// Metres beyond which an IR sensor reads 0 (the cut of the sim's Enki-based curve; the
    /// seed's Khepera measures "in a short range: 2-5 cm"). Default 0.055.
    #[serde(default = "default_ir_range")]
    pub ir_range: f64,
}

fn default_ir_range() -> f64 {
    evojit_sim::sensors::IrModel::default().max_range
}

fn default_speed_per_level() -> f64 {
    evojit_sim::khepera::SPEED_PER_LEVEL
}

/// `[fitness]`: eq. (3), fitness = α(m1 + m2 − |m1 − m2|) − β Σ s_i with signed levels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitnessConfig {
    pub alpha: i32,
    pub beta: i32,
}

/// Buffer replacement once it is full (seed §8.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// Shift out the oldest event (the paper's first attempt: forgets childhood).
    Fifo,
    /// The first `protected` childhood events stay forever; FIFO among the others.
    ProtectChildhood,
}

/// Which childhood events `protect-childhood` keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protect {
    /// The first `protected` events.
    First,
    /// The `protected` childhood events with the most sensor activity Σs: the early
    /// encounters with obstacles, mistakes and escapes ("crucial to remember", §8.3).
    Painful,
}

/// How the planner breaks ties between equally good predicted actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ties {
    /// Uniformly at random (planner RNG): a model indifferent between actions explores.
    Random,
    /// Higher pleasure min(m1, m2), then smaller |m1 − m2|, then lower action index.
    Pleasure,
    /// The first best action in action-index order (a plain `if f > best` scan).
    First,
}

/// `[memory]`: the event buffer, childhood and learning effort.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemoryConfig {
    /// Events in the buffer (the paper: 50).
    pub size: usize,
    pub policy: Policy,
    /// protect-childhood: events kept fixed (≤ size − 1).
    pub protected: usize,
    /// protect-childhood: which childhood events are kept.
    pub protect: Protect,
    /// Planner tie-breaking.
    pub ties: Ties,
    /// Childhood: probability of a random action instead of the planned one.
    pub childhood_noise: f64,
    /// Childhood: periods a random action is held before another is drawn (1: a new one
    /// every period). Held actions carry the robot across the arena into walls and
    /// obstacles, for a "stimulating childhood" (§8.3) instead of jitter on the spot.
    pub childhood_hold: u32,
    /// Accelerated mode: learning tournaments per control period.
    pub tournaments_per_period: u64,
    /// Members re-scored on the current buffer when choosing the best model.
    pub best_candidates: usize,
    /// Periods of eq. (3) fitness averaged into an event's target: 1 is the paper's (the
    /// fitness right after the action); h > 1 stores the mean over the h periods that follow
    /// the action (the planner still re-plans every period), see `memory.rs`.
    #[serde(default = "one")]
    pub horizon: u32,
}

fn one() -> u32 {
    1
}

/// `experiment = "khepera-direct"`: Experiment 1 (seed §7, Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlConfig {
    pub experiment: String,
    pub run: RunConfig,
    pub robot: RobotConfig,
    pub fitness: FitnessConfig,
    pub gp: GpParams,
    #[serde(default)]
    pub arena: ArenaConfig,
}

/// `experiment = "khepera-memory"`: Experiment 2 (seed §8-9, Table 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemoryExpConfig {
    pub experiment: String,
    pub run: RunConfig,
    pub robot: RobotConfig,
    pub fitness: FitnessConfig,
    pub memory: MemoryConfig,
    pub gp: GpParams,
    #[serde(default)]
    pub arena: ArenaConfig,
}

/// A loaded experiment file.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ExperimentConfig {
    Direct(ControlConfig),
    Memory(MemoryExpConfig),
}

fn bad(field: &str, value: impl std::fmt::Display, rule: &str) -> String {
    format!("{field} = {value}: {rule}")
}

impl RunConfig {
    fn validate(&self) -> Result<(), String> {
        within("run.duration_min", self.duration_min, 0.01, 10_000.0)?;
        within("run.checkpoint_every_min", self.checkpoint_every_min, 0.05, 10_000.0)?;
        within("run.log_every_s", self.log_every_s, 0.3, 3600.0)?;
        within("run.record_every_periods", self.record_every_periods as u64, 1, 1000)?;
        within("run.avoidance_window_s", self.avoidance_window_s, 3.0, 3600.0)?;
        within("run.avoidance_min_speed", self.avoidance_min_speed, 0.0, 1.0)?;
        within("run.view_min", self.view_min, 0.01, 600.0)
    }
}

impl RobotConfig {
    fn validate(&self) -> Result<(), String> {
        within("robot.ir_noise", self.ir_noise, 0.0, 500.0)?;
        within("robot.motor_noise", self.motor_noise, 0.0, 1.0)?;
        within("robot.start_clearance", self.start_clearance, 0.0, 0.2)?;
        within("robot.speed_per_level", self.speed_per_level, 0.001, 0.1)?;
        within("robot.ir_range", self.ir_range, 0.01, 0.2)
    }
}

impl FitnessConfig {
    fn validate(&self) -> Result<(), String> {
        within("fitness.alpha", self.alpha, 0, 1024)?;
        within("fitness.beta", self.beta, 0, 1024)
    }
}

impl MemoryConfig {
    fn validate(&self) -> Result<(), String> {
        within("memory.size", self.size as u64, 4, 4096)?;
        within_because("memory.protected", self.protected, 0, self.size - 1, "memory.size - 1")?;
        within("memory.childhood_noise", self.childhood_noise, 0.0, 1.0)?;
        within("memory.childhood_hold", self.childhood_hold as u64, 1, 1000)?;
        within("memory.tournaments_per_period", self.tournaments_per_period, 1, 10_000_000)?;
        within("memory.best_candidates", self.best_candidates as u64, 1, 10_000)?;
        within("memory.horizon", self.horizon as u64, 1, 100)
    }
}

fn check_gp(gp: &GpParams, max_population: usize) -> Result<(), String> {
    gp.validate().map_err(|e| e.to_string())?;
    if gp.selection != evojit_engine::SelectionKind::SteadyState {
        return Err(bad("gp.selection", gp.selection.name(), "these experiments use steady-state"));
    }
    within("gp.population", gp.population as u64, 4, max_population as u64)
}

impl ControlConfig {
    pub fn validate(&self) -> Result<(), String> {
        self.run.validate()?;
        self.robot.validate()?;
        self.fitness.validate()?;
        check_gp(&self.gp, 100_000)?;
        self.arena.validate().map_err(|e| e.to_string())
    }
}

impl MemoryExpConfig {
    pub fn validate(&self) -> Result<(), String> {
        self.run.validate()?;
        self.robot.validate()?;
        self.fitness.validate()?;
        self.memory.validate()?;
        check_gp(&self.gp, 1_000_000)?;
        self.arena.validate().map_err(|e| e.to_string())
    }
}

impl ExperimentConfig {
    pub fn name(&self) -> &'static str {
        match self {
            ExperimentConfig::Direct(_) => DIRECT,
            ExperimentConfig::Memory(_) => MEMORY,
        }
    }
    pub fn run(&self) -> &RunConfig {
        match self {
            ExperimentConfig::Direct(c) => &c.run,
            ExperimentConfig::Memory(c) => &c.run,
        }
    }
    pub fn run_mut(&mut self) -> &mut RunConfig {
        match self {
            ExperimentConfig::Direct(c) => &mut c.run,
            ExperimentConfig::Memory(c) => &mut c.run,
        }
    }
    pub fn arena(&self) -> &ArenaConfig {
        match self {
            ExperimentConfig::Direct(c) => &c.arena,
            ExperimentConfig::Memory(c) => &c.arena,
        }
    }
    pub fn robot(&self) -> &RobotConfig {
        match self {
            ExperimentConfig::Direct(c) => &c.robot,
            ExperimentConfig::Memory(c) => &c.robot,
        }
    }
    pub fn fitness(&self) -> &FitnessConfig {
        match self {
            ExperimentConfig::Direct(c) => &c.fitness,
            ExperimentConfig::Memory(c) => &c.fitness,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        match self {
            ExperimentConfig::Direct(c) => c.validate(),
            ExperimentConfig::Memory(c) => c.validate(),
        }
    }

    /// Parses and validates a Khepera experiment file's text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> error::Result<ExperimentConfig> {
        let config = match file::experiment_key(text, origin, &[DIRECT, MEMORY])?.as_str() {
            DIRECT => ExperimentConfig::Direct(file::parse_toml(text, origin)?),
            MEMORY => ExperimentConfig::Memory(file::parse_toml(text, origin)?),
            other => {
                return Err(Error::user(format!(
                    "{origin}: experiment = \"{other}\": unknown experiment (allowed: {DIRECT}, {MEMORY})"
                )));
            }
        };
        config.validate().map_err(|m| Error::user(format!("{origin}: {m}")))?;
        Ok(config)
    }

    /// Reads an experiment file.
    pub fn load(path: &Path) -> error::Result<ExperimentConfig> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
        ExperimentConfig::parse(&text, &path.display().to_string())
    }

    /// The config echoed in a results header, read back on resume/view.
    pub fn from_json(value: &serde_json::Value) -> anyhow::Result<ExperimentConfig> {
        let kind = value.get("experiment").and_then(|v| v.as_str()).unwrap_or_default();
        Ok(match kind {
            DIRECT => ExperimentConfig::Direct(serde_json::from_value(value.clone())?),
            MEMORY => ExperimentConfig::Memory(serde_json::from_value(value.clone())?),
            other => anyhow::bail!("unknown experiment '{other}' in header"),
        })
    }
}
