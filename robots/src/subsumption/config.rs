//! The experiment file of both methods (`robots/experiments/subsumption.toml` and
//! `subsumption-direct.toml`): seed 001 §3.4.1's parameters, with their ranges.

use serde::{Deserialize, Serialize};

use evojit_engine::tree::PrimitiveSet;

use super::level2::{self, Aggregate};
use super::trial::Rules;
use crate::config_check::within;
use crate::lifecycle::Schedule;

/// `experiment` key of evolutionary subsumption.
pub const SUBSUMPTION: &str = "subsumption";
/// `experiment` key of the direct-GP baseline.
pub const DIRECT: &str = "subsumption-direct";

/// One experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubsumptionConfig {
    pub experiment: String,
    #[serde(default)]
    pub run: RunSection,
    /// Level 1 (subsumption only; the direct baseline has no levels and ignores it).
    #[serde(default)]
    pub level1: Level1Section,
    /// Level 2 (the direct baseline evolves its one program with these parameters).
    #[serde(default)]
    pub level2: Level2Section,
    #[serde(default)]
    pub test: TestSection,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    pub seed: u64,
    /// Generations between checkpoints.
    pub checkpoint_every: f64,
    /// Level 1's evaluator: "jit" (expression trees compiled with Cranelift) or "interp".
    pub backend: String,
}

impl Default for RunSection {
    fn default() -> Self {
        RunSection { seed: 1, checkpoint_every: 5.0, backend: "jit".into() }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Level1Section {
    pub population: usize,
    pub generations: usize,
    /// Random maps per generation (§3.3.2: 10, drawn afresh every generation).
    pub maps: usize,
}

impl Default for Level1Section {
    fn default() -> Self {
        Level1Section { population: 500, generations: 20, maps: 10 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Level2Section {
    /// §3.4.1: 2000.
    pub population: usize,
    pub generations: usize,
    /// §3.4.1: 0.85.
    pub crossover: f64,
    /// §3.4.1: 0.1.
    pub mutation: f64,
    /// Share of the population copied unchanged (§3.4.1: 0.1).
    pub elite: f64,
    /// §3.4.1: 15.
    pub max_depth: usize,
    pub max_size: usize,
    pub tournament: usize,
    /// Fitness cases (maps) at the end of the rise (§3.4.1: 10).
    pub max_cases: usize,
    /// Generations over which the fitness cases rise from 1 to `max_cases`.
    pub ramp: usize,
    /// The eye may act this many times the hand's step limit (plus one full scan).
    pub eye_steps: usize,
    /// The hand's step limit in multiples of its straight-line distance, as path length
    /// (§3.4.1: "2 times the linear distance"; the unit is unstated).
    pub step_limit: f64,
    /// Level 0 sees the gripper (the hand's front half) in a colour of its own; level 2
    /// gets `IFL_ho` / `IFR_ho`, the direct baseline the readings `W_grip`, `D_grip`.
    pub heading: bool,
    /// Fitness over the maps: "max" (§3.4.1) or "mean".
    pub fitness: String,
    /// What a trial's distance measures: "reach" (§3.4.1: hand-cylinder distance when the
    /// hand runs out of steps) or "deliver" (the whole task: plus the cylinder's distance
    /// to the goal area).
    pub trial: String,
}

impl Default for Level2Section {
    fn default() -> Self {
        Level2Section {
            population: 2000,
            generations: 30,
            crossover: 0.85,
            mutation: 0.1,
            elite: 0.1,
            max_depth: 15,
            max_size: 200,
            tournament: 7,
            max_cases: 10,
            ramp: 15,
            eye_steps: 3,
            step_limit: 2.0,
            heading: false,
            fitness: "max".into(),
            trial: "reach".into(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TestSection {
    /// Fresh random maps the success rate is measured on (the issue: 100).
    pub maps: usize,
}

impl Default for TestSection {
    fn default() -> Self {
        TestSection { maps: 100 }
    }
}

impl SubsumptionConfig {
    pub fn is_direct(&self) -> bool {
        self.experiment == DIRECT
    }

    /// Generations of level 1 this run evolves (none for the direct baseline).
    pub fn level1_generations(&self) -> usize {
        if self.is_direct() { 0 } else { self.level1.generations }
    }

    pub fn schedule(&self) -> Schedule {
        Schedule {
            seed: self.run.seed,
            total: (self.level1_generations() + self.level2.generations) as f64,
            unit: "generations",
            checkpoint_every: self.run.checkpoint_every,
            snapshot_every: None,
        }
    }

    /// Range checks: `section.field = value: allowed range`.
    pub fn validate(&self) -> Result<(), String> {
        if self.experiment != SUBSUMPTION && self.experiment != DIRECT {
            return Err(format!(
                "experiment = \"{}\": must be \"{SUBSUMPTION}\" or \"{DIRECT}\"",
                self.experiment
            ));
        }
        if !(self.run.checkpoint_every.is_finite() && self.run.checkpoint_every >= 1.0) {
            return Err(format!(
                "run.checkpoint_every = {}: must be at least 1 (generations)",
                self.run.checkpoint_every
            ));
        }
        if self.run.backend != "jit" && self.run.backend != "interp" {
            return Err(format!(
                "run.backend = \"{}\": must be \"jit\" or \"interp\"",
                self.run.backend
            ));
        }
        let (l1, l2) = (&self.level1, &self.level2);
        within("level1.population", l1.population, 2, 100_000)?;
        within("level1.generations", l1.generations, 1, 10_000)?;
        within("level1.maps", l1.maps, 1, 10_000)?;
        within("level2.population", l2.population, 2, 100_000)?;
        within("level2.generations", l2.generations, 1, 10_000)?;
        within("level2.crossover", l2.crossover, 0.0, 1.0)?;
        within("level2.mutation", l2.mutation, 0.0, 1.0)?;
        within("level2.elite", l2.elite, 0.0, 0.5)?;
        within("level2.max_depth", l2.max_depth, 2, 30)?;
        within("level2.max_size", l2.max_size, 5, 2000)?;
        within("level2.tournament", l2.tournament, 1, 100)?;
        within("level2.max_cases", l2.max_cases, 1, 1000)?;
        within("level2.ramp", l2.ramp, 0, 10_000)?;
        within("level2.eye_steps", l2.eye_steps, 0, 100)?;
        within("level2.step_limit", l2.step_limit, 1.0, 20.0)?;
        if l2.trial != "reach" && l2.trial != "deliver" {
            return Err(format!(
                "level2.trial = \"{}\": must be \"reach\" or \"deliver\"",
                l2.trial
            ));
        }
        if l2.fitness != "max" && l2.fitness != "mean" {
            return Err(format!(
                "level2.fitness = \"{}\": must be \"max\" or \"mean\"",
                l2.fitness
            ));
        }
        within("test.maps", self.test.maps, 1, 100_000)?;
        Ok(())
    }

    /// The trial rules of level 2 (and of the direct baseline).
    pub fn rules(&self) -> Rules {
        let l2 = &self.level2;
        Rules { eye_factor: l2.eye_steps, limit: l2.step_limit, heading: l2.heading }
    }

    /// How a program's distances over the maps make its fitness.
    pub fn aggregate(&self) -> Aggregate {
        if self.level2.fitness == "mean" { Aggregate::Mean } else { Aggregate::Max }
    }

    /// The primitive set of the evolved program (level 2, or the direct baseline's).
    pub fn level2_set(&self) -> PrimitiveSet {
        if self.is_direct() {
            level2::direct_set(self.level2.heading)
        } else {
            level2::subsumption_set(self.level2.heading)
        }
    }

    /// Fitness cases of level-2 generation `g` (0-based): 1 at the start, rising evenly to
    /// `max_cases` after `ramp` generations (§3.4.1: "increase with the generations from 1
    /// to 10").
    pub fn cases_at(&self, g: usize) -> usize {
        let l2 = &self.level2;
        if l2.ramp == 0 || g >= l2.ramp {
            return l2.max_cases;
        }
        1 + (l2.max_cases - 1) * g / l2.ramp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> SubsumptionConfig {
        toml::from_str("experiment = \"subsumption\"").unwrap()
    }

    #[test]
    fn defaults_are_the_papers_and_cases_rise_to_ten() {
        let c = config();
        c.validate().unwrap();
        assert_eq!(c.level2.population, 2000);
        assert_eq!(c.cases_at(0), 1);
        assert!(c.cases_at(7) > 1 && c.cases_at(7) < 10);
        assert_eq!(c.cases_at(15), 10);
        assert_eq!(c.cases_at(29), 10);
        assert!((1..30).all(|g| c.cases_at(g) >= c.cases_at(g - 1)));
    }

    #[test]
    fn bad_values_name_the_field() {
        let mut c = config();
        c.level2.elite = 0.9;
        assert!(c.validate().unwrap_err().starts_with("level2.elite = 0.9"));
        let mut c = config();
        c.run.backend = "gpu".into();
        assert!(c.validate().unwrap_err().starts_with("run.backend"));
        let mut c = config();
        c.level2.fitness = "median".into();
        assert!(c.validate().unwrap_err().starts_with("level2.fitness"));
        let mut c = config();
        c.level2.step_limit = 0.5;
        assert!(c.validate().unwrap_err().starts_with("level2.step_limit"));
    }

    #[test]
    fn nan_rates_are_refused() {
        // NaN compares false both ways: each rate must still be refused, naming its field.
        for (field, set) in [
            (
                "level2.crossover",
                (|c: &mut SubsumptionConfig| c.level2.crossover = f64::NAN) as fn(&mut _),
            ),
            ("level2.mutation", |c| c.level2.mutation = f64::NAN),
            ("level2.elite", |c| c.level2.elite = f64::NAN),
        ] {
            let mut c = config();
            set(&mut c);
            let err = c.validate().unwrap_err();
            assert!(err.starts_with(&format!("{field} = NaN: must be in")), "{err}");
        }
    }
}
