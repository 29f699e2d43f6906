//! Tree GP as a regression [`Search`]: the generational algorithm of [`crate::tree`] on
//! expression trees over the f32 machine's operations, scored through a [`TreeEvaluator`]
//! (the reference interpreter or the JIT, chosen by the caller from `config.backend`).
//!
//! Fitness and linear scaling are the linear search's: the same [`FitnessSpec`] and the same
//! reduction, so a tree and a linear program with the same predictions score the same. One
//! step is one generation (population-many children less the elites).
//!
//! With [`TreeRun::score_rows`] the search scores on an evenly spread subsample of the
//! training rows (selection only needs a ranking, and a few thousand rows of a smooth target
//! rank trees nearly as all rows do), while everything reported or decided about the model
//! uses all rows: every generation's best (and any member that reaches the target R² on the
//! subsample) is re-scored on all rows, the run stops when such a tree reaches the target,
//! and the front is re-scored before the model is chosen and pruned.

use std::sync::Arc;

use crate::cases::Cases;
use crate::disasm;
use crate::evaluator::EvalStats;
use crate::evolve::StepReport;
use crate::fitness::FitnessSpec;
use crate::fitness::{self, Score, TargetStats};
use crate::optimize::{self, Optimizer, OptimizingObjective};
use crate::selection::rank_key;
use crate::tree::evolve::{ExprObjective, TreeEvolution, TreeObjective};
use crate::tree::expr::{Postfix, TreeEvaluator};
use crate::tree::front::Front;
use crate::tree::genome::Tree;
use crate::tree::model::TreeModel;

use super::RegressError;
use super::config::{RegressConfig, TreeRun};
use super::problem::Problem;
use super::prune::Pruner;
use super::search::{Fitted, FrontPoint, Search, cases, provenance, solved_at};

/// Tree GP on one regression problem.
pub struct TreeSearch {
    config: RegressConfig,
    run: TreeRun,
    evolution: TreeEvolution,
    train: Cases<f32>,
    train_target: TargetStats,
    test: Option<Cases<f32>>,
    evaluator: Arc<dyn TreeEvaluator>,
    /// Constant optimisation on its subsample of the training cases, if on.
    optimizer: Option<Optimizer>,
    /// Every generation's members, as an error/size front (errors on the scoring rows).
    front: Front,
    /// The scoring subsample and its target statistics, if the search scores on fewer
    /// rows than the training set has.
    subsample: Option<(Cases<f32>, TargetStats)>,
    /// With a subsample: the best tree re-scored on all training rows so far, and its
    /// error there.
    best_full: Option<(Tree, f64)>,
}

/// Members re-scored on all rows per generation at most, besides the best: those that reach
/// the target on the subsample, lowest error first.
const RESCORED: usize = 8;

/// The run's objective: the training error, with constant optimisation when on.
fn objective<'a>(
    evaluator: &'a dyn TreeEvaluator,
    train: &'a Cases<f32>,
    target: TargetStats,
    spec: FitnessSpec,
    optimizer: Option<&'a Optimizer>,
) -> Box<dyn TreeObjective + 'a> {
    let inner = ExprObjective { evaluator, cases: train, target, spec };
    match optimizer {
        Some(optimizer) => Box::new(OptimizingObjective { inner, optimizer }),
        None => Box::new(inner),
    }
}

impl TreeSearch {
    /// The initial ramped half-and-half population of `config` (drawn from its seed), scored.
    pub fn new(
        config: &RegressConfig,
        problem: &Problem,
        evaluator: Arc<dyn TreeEvaluator>,
    ) -> Result<TreeSearch, RegressError> {
        let run = config.tree.clone().ok_or_else(|| {
            RegressError::Internal("a tree search needs a config resolved for trees".into())
        })?;
        let train = cases::<f32>(&problem.train)?;
        let test = problem.test.as_ref().map(cases::<f32>).transpose()?;
        let train_target = TargetStats::of(&train);
        let optimizer =
            run.optimize.map(|o| Optimizer::new(&train, o, config.fitness.linear_scaling));
        let subsample = (run.score_rows > 0 && run.score_rows < train.len()).then(|| {
            let cases = optimize::subsample(&train, run.score_rows);
            let target = TargetStats::of(&cases);
            (cases, target)
        });
        let (cases, target) = match &subsample {
            Some((c, t)) => (c, *t),
            None => (&train, train_target),
        };
        let objective =
            objective(evaluator.as_ref(), cases, target, config.fitness, optimizer.as_ref());
        let evolution = TreeEvolution::new(
            run.params.clone(),
            run.primitive_set.clone(),
            config.seed,
            objective.as_ref(),
        )
        .map_err(RegressError::input)?;
        drop(objective);
        let mut front = Front::default();
        front.offer(&evolution.population, &evolution.errors);
        let mut search = TreeSearch {
            config: config.clone(),
            run,
            evolution,
            train,
            train_target,
            test,
            evaluator,
            optimizer,
            front,
            subsample,
            best_full: None,
        };
        search.rescore_best();
        Ok(search)
    }

    /// With a subsample: re-scores the generation's best and the members that reach the
    /// target on the subsample (at most [`RESCORED`], lowest error first) on all training
    /// rows, and keeps the best of them and of the earlier generations' in `best_full`.
    fn rescore_best(&mut self) {
        let Some((_, sub_target)) = &self.subsample else { return };
        let e = &self.evolution;
        let mut picked: Vec<usize> = (0..e.errors.len())
            .filter(|&i| solved_at(&self.config, sub_target, e.errors[i]))
            .collect();
        picked.sort_by(|&a, &b| rank_key(e.errors[a]).total_cmp(&rank_key(e.errors[b])));
        picked.insert(0, e.best_index());
        let mut trees: Vec<&Tree> = Vec::new();
        for i in picked {
            let t = &e.population[i];
            let known = self.best_full.as_ref().is_some_and(|(b, _)| b == t);
            if !known && !trees.contains(&t) && trees.len() <= RESCORED {
                trees.push(t);
            }
        }
        if trees.is_empty() {
            return;
        }
        let set = &self.run.primitive_set;
        let scores = self.evaluator.score(
            set,
            &trees,
            &self.train,
            &self.train_target,
            &self.config.fitness,
        );
        for (t, s) in trees.into_iter().zip(scores) {
            if self.best_full.as_ref().is_none_or(|(_, b)| rank_key(s.error) < rank_key(*b)) {
                self.best_full = Some((t.clone(), s.error));
            }
        }
    }

    /// The front to choose the model from, on all training rows: with a subsample, every
    /// size's best tree (and the best re-scored tree) scored on all rows.
    fn full_front(&self) -> Option<Front> {
        self.subsample.as_ref()?;
        let mut trees: Vec<Tree> = self.front.trees().cloned().collect();
        trees.extend(self.best_full.as_ref().map(|(t, _)| t.clone()));
        let refs: Vec<&Tree> = trees.iter().collect();
        let set = &self.run.primitive_set;
        let errors: Vec<f64> = self
            .evaluator
            .score(set, &refs, &self.train, &self.train_target, &self.config.fitness)
            .into_iter()
            .map(|s| s.error)
            .collect();
        let mut front = Front::default();
        front.offer(&trees, &errors);
        Some(front)
    }

    pub fn evolution(&self) -> &TreeEvolution {
        &self.evolution
    }

    fn score(&self, tree: &Tree) -> Score {
        let set = &self.run.primitive_set;
        self.evaluator
            .score(set, &[tree], &self.train, &self.train_target, &self.config.fitness)
            .into_iter()
            .next()
            .unwrap_or(Score::WORST)
    }

    /// The chosen model pruned within the model rule's bound (`best_error` plus the front
    /// tolerance), if pruning is on and removed anything.
    fn prune(&self, tree: &Tree, error: f64, best_error: Option<f64>) -> Option<(Tree, f64)> {
        let optimizer = self.optimizer.as_ref().filter(|_| self.run.prune)?;
        let n = self.train_target.n as f64;
        let bound = best_error? + self.run.front_tolerance * self.train_target.sst() / n.max(1.0);
        let pruner = Pruner {
            set: &self.run.primitive_set,
            evaluator: self.evaluator.as_ref(),
            train: &self.train,
            target: &self.train_target,
            spec: &self.config.fitness,
            optimizer,
        };
        let (t, e) = pruner.prune(tree, error, bound);
        (t.len() < tree.len()).then_some((t, e))
    }

    /// Scaled predictions of `tree` on `cases` and their R².
    fn predict(
        &self,
        tree: &Tree,
        cases: &Cases<f32>,
        scale: Option<(f64, f64)>,
    ) -> (Vec<f64>, Option<f64>) {
        let raw = self.evaluator.predict(&self.run.primitive_set, tree, cases);
        let pred: Vec<f64> = raw
            .into_iter()
            .map(|v| match scale {
                Some((a, b)) => a + b * f64::from(v),
                None => f64::from(v),
            })
            .collect();
        let y: Vec<f64> = cases.target.iter().map(|&v| f64::from(v)).collect();
        let r2 = fitness::r_squared(&pred, &y);
        (pred, r2)
    }
}

impl Search for TreeSearch {
    fn representation(&self) -> &'static str {
        "tree"
    }

    fn step(&mut self) -> StepReport {
        let (cases, target) = match &self.subsample {
            Some((c, t)) => (c, *t),
            None => (&self.train, self.train_target),
        };
        let objective = objective(
            self.evaluator.as_ref(),
            cases,
            target,
            self.config.fitness,
            self.optimizer.as_ref(),
        );
        self.evolution.step(objective.as_ref());
        drop(objective);
        self.front.offer(&self.evolution.population, &self.evolution.errors);
        self.rescore_best();
        self.report()
    }

    fn report(&self) -> StepReport {
        let e = &self.evolution;
        let n = e.population.len().max(1) as f64;
        let mean_len = e.population.iter().map(Tree::len).sum::<usize>() as f64 / n;
        let mut report = StepReport::of_errors(
            e.generation as u64,
            e.evaluations,
            &e.errors,
            e.best_index(),
            mean_len,
            mean_len,
        );
        // The best is reported on all training rows (mean and quartiles: scoring rows).
        if let Some((_, error)) = &self.best_full {
            report.best = *error;
        }
        report
    }

    fn evaluations(&self) -> u64 {
        self.evolution.evaluations
    }

    fn solved(&self) -> bool {
        let best = match &self.best_full {
            Some((_, error)) => *error,
            None => self.evolution.best().1,
        };
        solved_at(&self.config, &self.train_target, best)
    }

    fn fitted(&self) -> Fitted {
        let set = &self.run.primitive_set;
        let rescored = self.full_front();
        let full = rescored.as_ref().unwrap_or(&self.front);
        let points = full.points();
        let n = self.train_target.n as f64;
        let sst = self.train_target.sst();
        let chosen = full.choose(self.run.front_tolerance * sst / n.max(1.0));
        let (best, error) = match (chosen, &self.best_full) {
            (Some(k), _) => (points[k].1, points[k].0),
            (None, Some((t, e))) => (t, *e),
            (None, None) => self.evolution.best(),
        };
        let pruned = self.prune(best, error, points.last().map(|p| p.0));
        let (best, error) = match &pruned {
            Some((t, e)) => (t, *e),
            None => (best, error),
        };
        let front = points
            .iter()
            .enumerate()
            .map(|(k, &(e, t))| {
                let scale = self.score(t).scale;
                FrontPoint {
                    error: e,
                    r2_train: (self.config.fitness.linear_scaling && sst > 0.0)
                        .then(|| 1.0 - e * n / sst),
                    size: t.len(),
                    program: t.to_sexpr(set),
                    expression: Postfix::new(t, set)
                        .ok()
                        .and_then(|p| disasm::postfix_expression(&p.steps, &set.terminals, scale)),
                    chosen: chosen == Some(k),
                }
            })
            .collect();
        let scale = self.score(best).scale;
        let (train_predictions, r2_train) = self.predict(best, &self.train, scale);
        let (test_predictions, r2_test) = match &self.test {
            Some(t) => {
                let (p, r) = self.predict(best, t, scale);
                (Some(p), r)
            }
            None => (None, None),
        };
        let expression = Postfix::new(best, set)
            .ok()
            .and_then(|p| disasm::postfix_expression(&p.steps, &set.terminals, scale));
        let model = TreeModel::new(set, best, scale)
            .with_meta(expression.clone(), provenance(&self.config, error, r2_train, r2_test));
        Fitted {
            error,
            r2_train,
            r2_test,
            length: best.len(),
            effective_length: best.len(),
            program: best.to_sexpr(set),
            expression,
            train_predictions,
            test_predictions,
            // A model is plain data; serialising it cannot fail.
            model: serde_json::to_value(&model).unwrap_or_default(),
            front,
        }
    }

    fn eval_stats(&self) -> EvalStats {
        self.evaluator.stats()
    }
}
