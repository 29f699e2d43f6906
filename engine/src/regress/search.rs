//! The seam between the regression driver and a representation.
//!
//! A [`Search`] owns its population, its objective on the training data and the test data;
//! the driver only steps it, reads its best error and asks for the final [`Fitted`] model.
//! [`LinearSearch`] is the linear register-machine GP of this crate; the tree-GP search
//! ([`super::tree_search::TreeSearch`]) implements the same trait and plugs into the same
//! driver, results folder and CLI.

use std::sync::Arc;

use crate::cases::Cases;
use crate::data::Dataset;
use crate::disasm;
use crate::evaluator::{EvalStats, Evaluator};
use crate::evolve::{Evolution, StepReport};
use crate::fitness::{self, TargetStats};
use crate::machine::{Kind, Value};
use crate::model::Model;
use crate::objective::Regression;

use super::RegressError;
use super::config::RegressConfig;
use super::problem::Problem;

/// A representation's evolutionary search on one regression problem.
pub trait Search {
    /// A short name of the representation (`linear`, `tree`), for results and reports.
    fn representation(&self) -> &'static str;
    /// One generation equivalent (population-many evaluations).
    fn step(&mut self) -> StepReport;
    /// The statistics of the current population (before any step: the initial one).
    fn report(&self) -> StepReport;
    fn evaluations(&self) -> u64;
    /// Whether the best member meets the run's target: zero error on an integer machine,
    /// training R² ≥ `target_r2` under linear scaling.
    fn solved(&self) -> bool;
    /// The best member as a fitted model.
    fn fitted(&self) -> Fitted;
    /// What the evaluation backend did (programs interpreted and compiled).
    fn eval_stats(&self) -> EvalStats;
}

/// The best model of a search, with what is needed to report it and draw it.
#[derive(Clone, Debug)]
pub struct Fitted {
    /// Training error under the run's fitness.
    pub error: f64,
    pub r2_train: Option<f64>,
    pub r2_test: Option<f64>,
    pub length: usize,
    pub effective_length: usize,
    /// The program for people (one line per instruction or node).
    pub program: String,
    /// The infix formula, when the representation has one.
    pub expression: Option<String>,
    pub train_predictions: Vec<f64>,
    pub test_predictions: Option<Vec<f64>>,
    /// The model file's contents (JSON).
    pub model: serde_json::Value,
    /// Tree runs: the Pareto front of training error against size (empty otherwise).
    pub front: Vec<FrontPoint>,
}

/// One point of a run's error/size front.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FrontPoint {
    /// Training error under the run's fitness.
    pub error: f64,
    /// Training R² under linear scaling (`None` without scaling).
    pub r2_train: Option<f64>,
    /// Nodes.
    pub size: usize,
    pub program: String,
    pub expression: Option<String>,
    /// The run's model: the smallest point within the tolerance of the best error.
    pub chosen: bool,
}

/// Linear GP on the register machine of a [`RegressConfig`], values `T` (i32 or f32).
pub struct LinearSearch<T: Value> {
    config: RegressConfig,
    evolution: Evolution,
    train: Regression<T>,
    test: Option<Regression<T>>,
    evaluator: Arc<dyn Evaluator<T>>,
}

pub(super) fn cases<T: Value>(d: &Dataset) -> Result<Cases<T>, RegressError> {
    Cases::from_f64(&d.columns, &d.target).map_err(|e| RegressError::Internal(e.to_string()))
}

impl<T: Value> LinearSearch<T> {
    /// The initial population of `config` (drawn from its seed) on `problem`'s data.
    pub fn new(
        config: &RegressConfig,
        problem: &Problem,
        evaluator: Arc<dyn Evaluator<T>>,
    ) -> Result<LinearSearch<T>, RegressError> {
        let objective = |d: &Dataset| {
            Regression::new(
                config.machine.clone(),
                evaluator.clone(),
                cases::<T>(d)?,
                config.fitness,
            )
            .map_err(RegressError::input)
        };
        let train = objective(&problem.train)?;
        let test = problem.test.as_ref().map(objective).transpose()?;
        let evolution = Evolution::new(config.gp.clone(), config.machine.clone(), config.seed)
            .map_err(RegressError::input)?;
        Ok(LinearSearch { config: config.clone(), evolution, train, test, evaluator })
    }

    pub fn evolution(&self) -> &Evolution {
        &self.evolution
    }
}

/// The `meta` of a model file: where the model comes from and how well it fits.
pub(super) fn provenance(
    config: &RegressConfig,
    error: f64,
    r2_train: Option<f64>,
    r2_test: Option<f64>,
) -> serde_json::Value {
    serde_json::json!({
        "problem": config.problem,
        "seed": config.seed,
        "fitness": config.fitness,
        "error": error,
        "r2_train": r2_train,
        "r2_test": r2_test,
    })
}

/// Whether a best training `error` meets the run's target: zero error on an integer
/// machine, training R² ≥ `target_r2` under linear scaling (mse), never otherwise.
pub(super) fn solved_at(config: &RegressConfig, target: &TargetStats, error: f64) -> bool {
    let sst = target.sst();
    match (config.machine.kind, config.fitness.linear_scaling) {
        (Kind::I32, _) => error == 0.0,
        (_, true) => sst > 0.0 && 1.0 - error * target.n as f64 / sst >= config.target_r2,
        _ => false,
    }
}

impl<T: Value> Search for LinearSearch<T> {
    fn representation(&self) -> &'static str {
        "linear"
    }

    fn step(&mut self) -> StepReport {
        self.evolution.step(&self.train)
    }

    fn report(&self) -> StepReport {
        self.evolution.report()
    }

    fn evaluations(&self) -> u64 {
        self.evolution.evaluations()
    }

    fn solved(&self) -> bool {
        solved_at(&self.config, &self.train.target, self.evolution.best().1)
    }

    fn fitted(&self) -> Fitted {
        let (best, error) = self.evolution.best();
        let machine = &self.config.machine;
        let scale = self.train.score_one(best).scale;
        let r2 = |set: &Regression<T>| -> (Vec<f64>, Option<f64>) {
            let pred = set.predict(best, scale);
            let y: Vec<f64> = set.cases.target.iter().map(|v| v.to_f64()).collect();
            let r2 = fitness::r_squared(&pred, &y);
            (pred, r2)
        };
        let (train_predictions, r2_train) = r2(&self.train);
        let (test_predictions, r2_test) = match &self.test {
            Some(t) => {
                let (p, r) = r2(t);
                (Some(p), r)
            }
            None => (None, None),
        };
        let model = Model::new(
            machine.clone(),
            best,
            scale,
            provenance(&self.config, error, r2_train, r2_test),
        );
        Fitted {
            front: Vec::new(),
            error,
            r2_train,
            r2_test,
            length: best.len(),
            effective_length: best.effective(machine).map(|c| c.len()).unwrap_or(0),
            program: disasm::listing(best, machine, true),
            expression: model.expression.clone(),
            train_predictions,
            test_predictions,
            // A model is plain data; serialising it cannot fail.
            model: serde_json::to_value(&model).unwrap_or_default(),
        }
    }

    fn eval_stats(&self) -> EvalStats {
        self.evaluator.stats()
    }
}
