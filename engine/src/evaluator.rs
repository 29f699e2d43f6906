//! The evaluation interface: one trait that the interpreter and every compiled backend
//! implement, so that an experiment chooses its backend by configuration alone.

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cases::Cases;
use crate::fitness::{self, FitnessSpec, LaneSums, Score, TargetStats};
use crate::interp::Prepared;
use crate::machine::{MachineSpec, Value};
use crate::program::Program;

/// Which backend evaluates programs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// The reference interpreter (batched path).
    Interp,
    /// Native code through Cranelift.
    Jit,
    /// Per program: compile when it pays, interpret otherwise.
    #[default]
    Auto,
}

impl std::str::FromStr for BackendKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "interp" => Ok(BackendKind::Interp),
            "jit" => Ok(BackendKind::Jit),
            "auto" => Ok(BackendKind::Auto),
            other => Err(format!("unknown backend '{other}' (allowed: interp, jit, auto)")),
        }
    }
}

impl BackendKind {
    pub const fn name(self) -> &'static str {
        match self {
            BackendKind::Interp => "interp",
            BackendKind::Jit => "jit",
            BackendKind::Auto => "auto",
        }
    }
}

/// Counters a backend keeps about its own decisions, for run statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EvalStats {
    /// Programs evaluated by interpretation.
    pub interpreted: u64,
    /// Programs evaluated as native code.
    pub compiled: u64,
    /// Total time spent compiling, in nanoseconds.
    pub compile_ns: u64,
}

/// Evaluates programs of one machine over fitness cases.
///
/// Implementations must give results that depend only on the programs and the cases (never
/// on thread count or timing): the interpreter defines the exact values.
pub trait Evaluator<T: Value>: Send + Sync {
    fn name(&self) -> &'static str;

    /// Scores a batch of programs (output 0 against the target). Batching lets a compiling
    /// backend compile the whole batch at once; the result is in program order.
    fn score(
        &self,
        machine: &MachineSpec,
        programs: &[&Program],
        cases: &Cases<T>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score>;

    /// Every output of one program on every case: `result[output][case]`.
    fn predict(&self, machine: &MachineSpec, program: &Program, cases: &Cases<T>) -> Vec<Vec<T>>;

    fn stats(&self) -> EvalStats {
        EvalStats::default()
    }
}

/// Which path the interpreter takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InterpPath {
    Scalar,
    #[default]
    Batched,
}

/// The reference interpreter as an [`Evaluator`].
#[derive(Debug, Default)]
pub struct Interpreter {
    pub path: InterpPath,
    evaluated: AtomicU64,
}

impl Interpreter {
    pub fn new(path: InterpPath) -> Interpreter {
        Interpreter { path, evaluated: AtomicU64::new(0) }
    }

    /// The lane sums of one program (invalid programs give `None`).
    pub fn sums<T: Value>(
        &self,
        machine: &MachineSpec,
        program: &Program,
        cases: &Cases<T>,
        spec: &FitnessSpec,
    ) -> Option<LaneSums> {
        let code = program.effective(machine).ok()?;
        let prepared = Prepared::<T>::new(&code, machine);
        Some(match self.path {
            InterpPath::Scalar => prepared.sums_scalar(cases, spec),
            InterpPath::Batched => prepared.sums_batched(cases, spec),
        })
    }
}

impl<T: Value> Evaluator<T> for Interpreter {
    fn name(&self) -> &'static str {
        match self.path {
            InterpPath::Scalar => "interp-scalar",
            InterpPath::Batched => "interp",
        }
    }

    fn score(
        &self,
        machine: &MachineSpec,
        programs: &[&Program],
        cases: &Cases<T>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        self.evaluated.fetch_add(programs.len() as u64, Ordering::Relaxed);
        programs
            .par_iter()
            .map(|p| match self.sums(machine, p, cases, spec) {
                Some(sums) => fitness::finish(spec, &sums, target),
                None => Score::WORST,
            })
            .collect()
    }

    fn predict(&self, machine: &MachineSpec, program: &Program, cases: &Cases<T>) -> Vec<Vec<T>> {
        let mut out = vec![vec![T::default(); cases.len()]; machine.outputs.len()];
        if let Ok(code) = program.effective(machine) {
            let prepared = Prepared::<T>::new(&code, machine);
            match self.path {
                InterpPath::Scalar => prepared.predict_scalar(cases, &mut out),
                InterpPath::Batched => prepared.predict_batched(cases, &mut out),
            }
        }
        out
    }

    fn stats(&self) -> EvalStats {
        EvalStats { interpreted: self.evaluated.load(Ordering::Relaxed), ..EvalStats::default() }
    }
}
