//! Objectives: what evolution minimises.
//!
//! An [`Objective`] maps programs to errors (lower is better everywhere; an experiment that
//! maximises a fitness negates it). A *stationary* objective always gives a program the same
//! error, so evolution caches it per individual; a non-stationary one (a robot whose
//! situation changes, a memory buffer that fills) makes evolution re-score every member of a
//! tournament each time it competes.
//!
//! [`Regression`] is the symbolic-regression objective: output 0 of the machine against a
//! target column, through any [`Evaluator`] backend.

use std::sync::Arc;

use crate::cases::Cases;
use crate::evaluator::Evaluator;
use crate::fitness::{self, FitnessSpec, Score, TargetStats};
use crate::machine::{MachineSpec, Value};
use crate::program::Program;

/// What is optimised.
pub trait Objective: Send + Sync {
    /// One error per program, in order; lower is better, non-finite means unusable. May run
    /// in parallel but must not depend on thread count.
    fn score(&self, programs: &[&Program]) -> Vec<f64>;

    /// `true` if a program's error never changes (so it may be cached).
    fn stationary(&self) -> bool {
        true
    }
}

/// Why a regression objective cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ObjectiveError {
    #[error("the data has {got} input columns but the machine has {expected} inputs")]
    Inputs { got: usize, expected: usize },
    #[error("the data has no target column")]
    NoTarget,
    #[error("the data has no rows")]
    Empty,
    #[error("the machine is {machine} but the data is {data}")]
    Kind { machine: &'static str, data: &'static str },
    #[error("{0}")]
    Machine(#[from] crate::machine::MachineError),
}

/// Symbolic regression: output 0 against `cases.target` under `spec`.
pub struct Regression<T: Value> {
    pub machine: MachineSpec,
    pub evaluator: Arc<dyn Evaluator<T>>,
    pub cases: Cases<T>,
    pub target: TargetStats,
    pub spec: FitnessSpec,
}

impl<T: Value> Regression<T> {
    pub fn new(
        machine: MachineSpec,
        evaluator: Arc<dyn Evaluator<T>>,
        cases: Cases<T>,
        spec: FitnessSpec,
    ) -> Result<Regression<T>, ObjectiveError> {
        machine.validate()?;
        if machine.kind != T::KIND {
            return Err(ObjectiveError::Kind {
                machine: machine.kind.name(),
                data: T::KIND.name(),
            });
        }
        if cases.n_inputs() != machine.inputs.len() {
            return Err(ObjectiveError::Inputs {
                got: cases.n_inputs(),
                expected: machine.inputs.len(),
            });
        }
        if cases.is_empty() {
            return Err(ObjectiveError::Empty);
        }
        if cases.target.is_empty() {
            return Err(ObjectiveError::NoTarget);
        }
        let target = TargetStats::of(&cases);
        Ok(Regression { machine, evaluator, cases, target, spec })
    }

    /// Full scores (error and linear-scaling coefficients).
    pub fn scores(&self, programs: &[&Program]) -> Vec<Score> {
        self.evaluator.score(&self.machine, programs, &self.cases, &self.target, &self.spec)
    }

    pub fn score_one(&self, program: &Program) -> Score {
        self.scores(&[program]).into_iter().next().unwrap_or(Score::WORST)
    }

    /// Output 0 of `program` on every case, with the linear scaling `scale` applied if given.
    pub fn predict(&self, program: &Program, scale: Option<(f64, f64)>) -> Vec<f64> {
        let raw = self.evaluator.predict(&self.machine, program, &self.cases);
        let col = raw.into_iter().next().unwrap_or_default();
        col.into_iter()
            .map(|v| match scale {
                Some((a, b)) => a + b * v.to_f64(),
                None => v.to_f64(),
            })
            .collect()
    }

    /// R² of the (scaled, if the spec scales) program against the target.
    pub fn r_squared(&self, program: &Program) -> Option<f64> {
        let score = self.score_one(program);
        let pred = self.predict(program, score.scale);
        let target: Vec<f64> = self.cases.target.iter().map(|v| v.to_f64()).collect();
        fitness::r_squared(&pred, &target)
    }
}

impl<T: Value> Objective for Regression<T> {
    fn score(&self, programs: &[&Program]) -> Vec<f64> {
        self.scores(programs).into_iter().map(|s| s.error).collect()
    }
}

/// Any closure over a batch is an objective (handy for tests and quick experiments).
pub struct FnObjective<F> {
    pub f: F,
    pub stationary: bool,
}

impl<F: Fn(&[&Program]) -> Vec<f64> + Send + Sync> Objective for FnObjective<F> {
    fn score(&self, programs: &[&Program]) -> Vec<f64> {
        (self.f)(programs)
    }
    fn stationary(&self) -> bool {
        self.stationary
    }
}
