//! The regression loop: step a [`Search`] until a stopping rule fires, then report.
//!
//! Stopping rules, checked before every generation equivalent in this order: the target is
//! met ([`Search::solved`]), the generation budget, the evaluation budget, the wall-clock
//! limit, the caller's interrupt flag. Budgets are checked between steps, so a run may end
//! up to one generation past an evaluation or time budget. The observer sees every step's
//! report (to log it, draw a progress bar) and may abort the run with an error.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::Serialize;

use crate::evaluator::Evaluator;
use crate::evolve::StepReport;
use crate::machine::Value;

use super::RegressError;
use super::config::RegressConfig;
use super::problem::Problem;
use super::search::{Fitted, FrontPoint, LinearSearch, Search};
use super::tree_search::TreeSearch;
use crate::tree::TreeEvaluator;

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    Solved,
    Generations,
    Evaluations,
    TimeLimit,
    Interrupted,
}

/// Called with every step's report.
pub type Observer<'a> = dyn FnMut(&StepReport) -> Result<(), RegressError> + 'a;

/// The outcome of a run (`evojit regress --json` prints this and where the files went).
#[derive(Clone, Debug, Serialize)]
pub struct RegressResult {
    pub problem: String,
    pub seed: u64,
    pub representation: &'static str,
    pub machine: &'static str,
    pub backend: &'static str,
    pub r2_train: Option<f64>,
    pub r2_test: Option<f64>,
    /// Training error of the best program under the run's fitness.
    pub error: f64,
    pub solved: bool,
    pub stop: Stop,
    pub generations: u64,
    pub evaluations: u64,
    /// Wall time of the search, from the creation of the initial population to the stop.
    pub seconds: f64,
    /// Wall time after the stop to choose, prune and fit the model (`Search::fitted`).
    pub fit_seconds: f64,
    pub evaluations_per_second: f64,
    pub length: usize,
    pub effective_length: usize,
    pub program: String,
    pub expression: Option<String>,
    pub interpreted: u64,
    pub compiled: u64,
    /// Tree runs: the error/size front the model was chosen from (see `docs/trees.md`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub front: Vec<FrontPoint>,
}

/// Steps `search` until a stopping rule of `config` fires or `interrupt` is set; its
/// clock (`seconds`, the time limit) starts now.
pub fn drive(
    search: &mut dyn Search,
    config: &RegressConfig,
    interrupt: Option<&AtomicBool>,
    observer: &mut Observer<'_>,
) -> Result<(RegressResult, Fitted), RegressError> {
    drive_since(search, config, Instant::now(), interrupt, observer)
}

/// [`drive`] with the clock started at `started`: [`run_linear`] and [`run_tree`] start it
/// before the initial population is created and scored, so that `seconds` and the time
/// limit cover the whole search, generation 0 included (as another tool's clock does).
pub fn drive_since(
    search: &mut dyn Search,
    config: &RegressConfig,
    started: Instant,
    interrupt: Option<&AtomicBool>,
    observer: &mut Observer<'_>,
) -> Result<(RegressResult, Fitted), RegressError> {
    let budget = config.generations.unwrap_or(u64::MAX);
    let mut generation = 0;
    let stop = loop {
        if search.solved() {
            break Stop::Solved;
        }
        if generation >= budget {
            break Stop::Generations;
        }
        if config.evaluations.is_some_and(|e| search.evaluations() >= e) {
            break Stop::Evaluations;
        }
        if config.time_limit.is_some_and(|t| started.elapsed().as_secs_f64() >= t) {
            break Stop::TimeLimit;
        }
        if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            break Stop::Interrupted;
        }
        let report = search.step();
        generation += 1;
        observer(&report)?;
    };
    let seconds = started.elapsed().as_secs_f64();
    let fitted = search.fitted();
    let fit_seconds = started.elapsed().as_secs_f64() - seconds;
    let stats = search.eval_stats();
    let evaluations = search.evaluations();
    let result = RegressResult {
        problem: config.problem.clone(),
        seed: config.seed,
        representation: search.representation(),
        machine: config.machine.kind.name(),
        backend: config.backend.name(),
        r2_train: fitted.r2_train,
        r2_test: fitted.r2_test,
        error: fitted.error,
        solved: search.solved(),
        stop,
        generations: generation,
        evaluations,
        seconds,
        fit_seconds,
        evaluations_per_second: evaluations as f64 / seconds.max(1e-9),
        length: fitted.length,
        effective_length: fitted.effective_length,
        program: fitted.program.clone(),
        expression: fitted.expression.clone(),
        interpreted: stats.interpreted,
        compiled: stats.compiled,
        front: fitted.front.clone(),
    };
    Ok((result, fitted))
}

/// Linear GP on `problem` with `evaluator` (the backend of `config.backend`, chosen by the
/// caller): [`LinearSearch::new`] then [`drive`].
pub fn run_linear<T: Value>(
    config: &RegressConfig,
    problem: &Problem,
    evaluator: Arc<dyn Evaluator<T>>,
    interrupt: Option<&AtomicBool>,
    observer: &mut Observer<'_>,
) -> Result<(RegressResult, Fitted), RegressError> {
    let started = Instant::now();
    let mut search = LinearSearch::new(config, problem, evaluator)?;
    drive_since(&mut search, config, started, interrupt, observer)
}

/// Tree GP on `problem` with `evaluator` (the tree backend of `config.backend`, chosen by
/// the caller): [`TreeSearch::new`] then [`drive`].
pub fn run_tree(
    config: &RegressConfig,
    problem: &Problem,
    evaluator: Arc<dyn TreeEvaluator>,
    interrupt: Option<&AtomicBool>,
    observer: &mut Observer<'_>,
) -> Result<(RegressResult, Fitted), RegressError> {
    let started = Instant::now();
    let mut search = TreeSearch::new(config, problem, evaluator)?;
    drive_since(&mut search, config, started, interrupt, observer)
}
