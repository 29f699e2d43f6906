//! The generational algorithm for trees (the papers': 1000 × 50 generations, 2000 × N),
//! through the engine's [`Selection`] seam (by default [`GenerationalTournament`] with
//! elitism) and the [`TreeVariation`] seam.
//!
//! Determinism whatever the thread count: every random choice is drawn sequentially from one
//! xoshiro256++ stream; only [`TreeObjective::errors`] may run in parallel, and it returns the
//! errors in tree order.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::create;
use super::expr::TreeEvaluator;
use super::genome::{LimitError, Tree};
use super::primitives::{PrimitiveSet, SetError};
use super::variation::{TreeOperators, TreeVariation};
use crate::cases::Cases;
use crate::fitness::{FitnessSpec, TargetStats};
use crate::selection::{GenerationalTournament, Selection, rank_key};

/// Scores trees: lower is better.
pub trait TreeObjective: Sync {
    /// The error of every tree, in order.
    fn errors(&self, set: &PrimitiveSet, trees: &[&Tree]) -> Vec<f64>;

    /// Local search on trees about to be scored (Lamarckian: changes are kept), such as
    /// constant optimisation ([`crate::optimize`]); runs on the members that
    /// [`TreeParams::optimize_probability`] picks. It must not depend on the thread count.
    /// By default it does nothing.
    fn improve(&self, _set: &PrimitiveSet, _trees: &mut [&mut Tree]) {}
}

/// Symbolic regression: the error of a tree's predictions on fixed cases.
pub struct ExprObjective<'a> {
    pub evaluator: &'a dyn TreeEvaluator,
    pub cases: &'a Cases<f32>,
    pub target: TargetStats,
    pub spec: FitnessSpec,
}

impl<'a> ExprObjective<'a> {
    pub fn new(
        evaluator: &'a dyn TreeEvaluator,
        cases: &'a Cases<f32>,
        spec: FitnessSpec,
    ) -> ExprObjective<'a> {
        ExprObjective { evaluator, cases, target: TargetStats::of(cases), spec }
    }
}

impl TreeObjective for ExprObjective<'_> {
    fn errors(&self, set: &PrimitiveSet, trees: &[&Tree]) -> Vec<f64> {
        self.evaluator
            .score(set, trees, self.cases, &self.target, &self.spec)
            .into_iter()
            .map(|s| s.error)
            .collect()
    }
}

/// Parameters of a generational tree-GP run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TreeParams {
    pub population: usize,
    pub tournament_size: usize,
    /// Best members copied unchanged into the next generation.
    pub elitism: usize,
    /// Depths of the initial ramped half-and-half population.
    pub init_min_depth: usize,
    pub init_max_depth: usize,
    pub operators: TreeOperators,
    /// Probability that a new member (initial or child) goes through the objective's
    /// [`TreeObjective::improve`] before it is scored; drawn from the run's generator.
    pub optimize_probability: f64,
    /// Parsimony pressure: selection (and elitism) ranks members by error + this × nodes;
    /// [`TreeEvolution::best`] still reads the plain error. 0: off.
    pub parsimony: f64,
    /// New members are improved and scored in this many consecutive chunks, run in
    /// parallel, instead of one call: an objective's own serial work per call (a JIT's
    /// translation, de-duplication and code loading) then overlaps across threads. The
    /// result is the same for every value when the objective scores each tree on its own
    /// (regression does); an objective whose errors depend on the batch (shared trials)
    /// must keep 1, the default, which calls it exactly as before.
    #[serde(skip_serializing_if = "is_one")]
    pub score_chunks: usize,
    /// A child equal to one of its parents (no crossover and no mutation, or a crossover
    /// that swapped equal sub-trees) and not picked for local search takes that parent's
    /// error instead of being scored again, and is not counted in
    /// [`TreeEvolution::evaluations`]. The same run whenever a tree's error depends on the
    /// tree alone (regression: fixed cases, deterministic evaluation); an objective with
    /// shared or random trials must keep `false`, the default.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub reuse_parent_errors: bool,
    /// Operon's "keep-best" reinsertion: the next generation is the best `population` of
    /// the current members and their children together (ranked as selection ranks, ties:
    /// members first, then children in order), instead of the children in their slots
    /// (with `elitism` elites). Stronger selection pressure; off (`false`) by default.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub keep_best: bool,
    /// With `keep_best`: distinct trees first — a tree equal to a better-ranked one (a copy
    /// of a parent, say) is kept only if fewer than `population` distinct trees exist, so
    /// copies do not crowd out diversity. Off by default.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub distinct: bool,
}

fn is_one(v: &usize) -> bool {
    *v == 1
}

impl Default for TreeParams {
    /// Seed 001 §2.2.2: 1000 members, 150 nodes; §3.4: depth 15.
    fn default() -> Self {
        TreeParams {
            population: 1000,
            tournament_size: 7,
            elitism: 1,
            init_min_depth: 2,
            init_max_depth: 6,
            operators: TreeOperators::default(),
            optimize_probability: 0.0,
            parsimony: 0.0,
            score_chunks: 1,
            reuse_parent_errors: false,
            keep_best: false,
            distinct: false,
        }
    }
}

/// A parameter or set that a run cannot start with.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TreeRunError {
    #[error(transparent)]
    Set(#[from] SetError),
    #[error(transparent)]
    Limits(#[from] LimitError),
    #[error("tree.{field} = {value}: {rule}")]
    Param { field: &'static str, value: String, rule: String },
}

impl TreeParams {
    pub fn validate(&self, set: &PrimitiveSet) -> Result<(), TreeRunError> {
        set.validate()?;
        self.operators.limits.validate(set)?;
        let param = |field, value: String, rule: &str| {
            Err(TreeRunError::Param { field, value, rule: rule.into() })
        };
        if !(2..=10_000_000).contains(&self.population) {
            return param("population", self.population.to_string(), "must be in 2..=10000000");
        }
        if !(1..=1_000_000).contains(&self.score_chunks) {
            return param("score_chunks", self.score_chunks.to_string(), "must be in 1..=1000000");
        }
        if self.tournament_size == 0 {
            return param("tournament_size", "0".into(), "must be at least 1");
        }
        if self.elitism >= self.population {
            return param("elitism", self.elitism.to_string(), "must be less than the population");
        }
        if !(self.parsimony.is_finite() && self.parsimony >= 0.0) {
            return param("parsimony", self.parsimony.to_string(), "must be a finite number ≥ 0");
        }
        if self.init_min_depth > self.init_max_depth {
            return param(
                "init_min_depth",
                self.init_min_depth.to_string(),
                "must not exceed tree.init_max_depth",
            );
        }
        let o = &self.operators;
        for (field, v) in [
            ("operators.crossover_rate", o.crossover_rate),
            ("operators.function_rate", o.function_rate),
            ("operators.mutation_rate", o.mutation_rate),
            ("operators.point_rate", o.point_rate),
            ("optimize_probability", self.optimize_probability),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return param(field, v.to_string(), "must be in 0..=1");
            }
        }
        Ok(())
    }
}

/// A population of trees under generational selection.
pub struct TreeEvolution {
    pub params: TreeParams,
    pub set: PrimitiveSet,
    pub population: Vec<Tree>,
    pub errors: Vec<f64>,
    pub generation: usize,
    /// Trees scored so far (the initial population, then every child).
    pub evaluations: u64,
    rng: Xoshiro256PlusPlus,
    selection: Box<dyn Selection>,
    variation: Box<dyn TreeVariation>,
}

impl TreeEvolution {
    /// A ramped half-and-half population, scored.
    pub fn new(
        params: TreeParams,
        set: PrimitiveSet,
        seed: u64,
        objective: &dyn TreeObjective,
    ) -> Result<TreeEvolution, TreeRunError> {
        params.validate(&set)?;
        let selection = Box::new(GenerationalTournament {
            size: params.tournament_size,
            elitism: params.elitism,
        });
        let variation = Box::new(params.operators);
        Self::with_operators(params, set, seed, objective, selection, variation)
    }

    /// As [`TreeEvolution::new`] with other selection and variation (any [`Selection`] whose
    /// matings name the slots to refill works: all children are made from the current
    /// population before any slot is overwritten).
    pub fn with_operators(
        params: TreeParams,
        set: PrimitiveSet,
        seed: u64,
        objective: &dyn TreeObjective,
        selection: Box<dyn Selection>,
        variation: Box<dyn TreeVariation>,
    ) -> Result<TreeEvolution, TreeRunError> {
        params.validate(&set)?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut population = create::ramped_half_and_half(
            &set,
            &params.operators.limits,
            params.population,
            params.init_min_depth,
            params.init_max_depth,
            &mut rng,
        );
        if params.operators.coefficients {
            for t in &mut population {
                t.lift_constants(&set);
            }
        }
        let picks = picks(&params, population.len(), &mut rng);
        let errors = improve_and_score(&params, &set, objective, &mut population, &picks);
        Ok(TreeEvolution {
            params,
            set,
            evaluations: population.len() as u64,
            population,
            errors,
            generation: 0,
            rng,
            selection,
            variation,
        })
    }

    /// One generation: select, vary, score the offspring, replace.
    pub fn step(&mut self, objective: &dyn TreeObjective) {
        let n = self.population.len();
        let competitors = self.selection.competitors(n, &mut self.rng);
        let penalised: Vec<f64>;
        let ranked = if self.params.parsimony > 0.0 {
            let c = self.params.parsimony;
            penalised = self
                .population
                .iter()
                .zip(&self.errors)
                .map(|(t, e)| e + c * t.len() as f64)
                .collect();
            &penalised
        } else {
            &self.errors
        };
        let matings = self.selection.matings(&competitors, ranked, &mut self.rng);
        let mut children: Vec<(usize, Tree, [usize; 2])> = Vec::with_capacity(n);
        for m in &matings {
            let (a, b) = (&self.population[m.parents[0]], &self.population[m.parents[1]]);
            let (ca, cb) = self.variation.vary(a, b, &self.set, &mut self.rng);
            for (slot, child) in m.replace.iter().zip([ca, cb]) {
                if let Some(s) = slot {
                    children.push((*s, child, m.parents));
                }
            }
        }
        let picks = picks(&self.params, children.len(), &mut self.rng);
        // A child known by a parent's error keeps its tree and error aside; the others are
        // scored, in order (the parents are still in place until the loop below).
        let reuse = self.params.reuse_parent_errors;
        let mut placed: Vec<(usize, Option<(Tree, f64)>)> = Vec::with_capacity(children.len());
        let mut trees = Vec::with_capacity(children.len());
        let mut fresh_picks = Vec::with_capacity(children.len());
        for ((slot, tree, parents), &picked) in children.into_iter().zip(&picks) {
            let known = parents
                .iter()
                .find(|&&p| reuse && !picked && self.population[p] == tree)
                .map(|&p| self.errors[p]);
            match known {
                Some(e) => placed.push((slot, Some((tree, e)))),
                None => {
                    placed.push((slot, None));
                    trees.push(tree);
                    fresh_picks.push(picked);
                }
            }
        }
        let errors =
            improve_and_score(&self.params, &self.set, objective, &mut trees, &fresh_picks);
        self.evaluations += trees.len() as u64;
        let mut scored = trees.into_iter().zip(errors);
        let mut offspring = Vec::with_capacity(placed.len());
        for (slot, known) in placed {
            let (tree, e) = match known {
                Some(te) => te,
                None => scored.next().expect("the objective scores every tree it is given"),
            };
            offspring.push((slot, tree, e));
        }
        if self.params.keep_best {
            self.keep_best(offspring);
        } else {
            for (slot, tree, e) in offspring {
                self.population[slot] = tree;
                self.errors[slot] = e;
            }
        }
        self.generation += 1;
    }

    /// [`TreeParams::keep_best`]: the best `population` of members and children.
    fn keep_best(&mut self, offspring: Vec<(usize, Tree, f64)>) {
        let n = self.population.len();
        let c = self.params.parsimony;
        let members = std::mem::take(&mut self.population).into_iter().zip(self.errors.drain(..));
        let mut all: Vec<(Tree, f64)> =
            members.chain(offspring.into_iter().map(|(_, t, e)| (t, e))).collect();
        let key = |(t, e): &(Tree, f64)| rank_key(*e) + c * t.len() as f64;
        // A stable sort: equal keys keep members before children, each in order.
        all.sort_by(|a, b| key(a).total_cmp(&key(b)));
        if self.params.distinct {
            let mut seen = std::collections::HashSet::with_capacity(all.len());
            let (first, copies): (Vec<_>, Vec<_>) =
                all.into_iter().partition(|(t, _)| seen.insert(t.clone()));
            all = first;
            all.extend(copies);
        }
        all.truncate(n);
        (self.population, self.errors) = all.into_iter().unzip();
    }

    /// The best member (first of equals) and its error.
    pub fn best(&self) -> (&Tree, f64) {
        let best = self.best_index();
        (&self.population[best], self.errors[best])
    }

    /// The index of the best member (first of equals; NaN counts as the worst).
    pub fn best_index(&self) -> usize {
        let mut best = 0;
        for (i, &e) in self.errors.iter().enumerate() {
            if rank_key(e) < rank_key(self.errors[best]) {
                best = i;
            }
        }
        best
    }
}

/// Which of `n` new members go through the objective's local search, drawn with
/// `params.optimize_probability` (sequentially, one draw per member, and only when the
/// probability is positive, so a run without it draws exactly as before).
fn picks(params: &TreeParams, n: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<bool> {
    let p = params.optimize_probability;
    if p <= 0.0 {
        return vec![false; n];
    }
    (0..n).map(|_| rng.random_bool(p.min(1.0))).collect()
}

/// Runs the objective's local search on the picked trees, then scores every tree, in
/// `params.score_chunks` consecutive chunks processed in parallel; the errors in tree order.
fn improve_and_score(
    params: &TreeParams,
    set: &PrimitiveSet,
    objective: &dyn TreeObjective,
    trees: &mut [Tree],
    picks: &[bool],
) -> Vec<f64> {
    let run = |trees: &mut [Tree], picks: &[bool]| {
        let mut picked: Vec<&mut Tree> =
            trees.iter_mut().zip(picks).filter(|(_, p)| **p).map(|(t, _)| t).collect();
        if !picked.is_empty() {
            objective.improve(set, &mut picked);
        }
        let refs: Vec<&Tree> = trees.iter().collect();
        objective.errors(set, &refs)
    };
    if params.score_chunks <= 1 || trees.len() < 2 {
        return run(trees, picks);
    }
    let size = trees.len().div_ceil(params.score_chunks);
    trees
        .par_chunks_mut(size)
        .zip(picks.par_chunks(size))
        .map(|(t, p)| run(t, p))
        .collect::<Vec<_>>()
        .concat()
}

/// A tree-GP run between generations, for checkpoints: the population, its errors (as
/// exact bits) and the generator, so that a resumed run continues exactly as the
/// uninterrupted one. Selection and variation are not part of it: a resumed run uses those
/// of [`TreeEvolution::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TreeState {
    pub population: Vec<Tree>,
    #[serde(with = "crate::exact::f64_vec")]
    pub errors: Vec<f64>,
    pub generation: usize,
    /// Trees scored so far ([`TreeEvolution::evaluations`]).
    pub evaluations: u64,
    #[serde(with = "crate::exact::rng")]
    rng: Xoshiro256PlusPlus,
}

impl TreeEvolution {
    /// The state a checkpoint keeps.
    pub fn state(&self) -> TreeState {
        TreeState {
            population: self.population.clone(),
            errors: self.errors.clone(),
            generation: self.generation,
            evaluations: self.evaluations,
            rng: self.rng.clone(),
        }
    }

    /// A run restored from [`TreeEvolution::state`]; rejects a state that does not fit the
    /// parameters and the set (size, trees outside the set or the limits).
    pub fn from_state(
        params: TreeParams,
        set: PrimitiveSet,
        state: TreeState,
    ) -> Result<TreeEvolution, TreeRunError> {
        params.validate(&set)?;
        let bad = |value: String, rule: &str| TreeRunError::Param {
            field: "population",
            value,
            rule: rule.into(),
        };
        if state.population.len() != params.population || state.errors.len() != params.population {
            return Err(bad(
                state.population.len().to_string(),
                "the saved population and errors must have tree.population members",
            ));
        }
        if let Some((k, e)) =
            state.population.iter().enumerate().find_map(|(k, t)| {
                t.check_limits(&set, &params.operators.limits).err().map(|e| (k, e))
            })
        {
            return Err(bad(format!("member {k}"), &e.to_string()));
        }
        let selection = Box::new(GenerationalTournament {
            size: params.tournament_size,
            elitism: params.elitism,
        });
        let variation = Box::new(params.operators);
        Ok(TreeEvolution {
            params,
            set,
            population: state.population,
            errors: state.errors,
            generation: state.generation,
            evaluations: state.evaluations,
            rng: state.rng,
            selection,
            variation,
        })
    }
}

#[cfg(test)]
mod state_tests {
    use super::*;
    use crate::isa::Op;
    use crate::tree::expr::TreeInterpreter;

    #[test]
    fn a_restored_state_continues_as_the_uninterrupted_run() {
        let set = PrimitiveSet::expression(&[Op::Add, Op::Mul], vec!["x".into()], vec![1.0]);
        let xs: Vec<f32> = (0..20).map(|i| i as f32 / 4.0).collect();
        let ys: Vec<f32> = xs.iter().map(|x| x * x + 1.0).collect();
        let cases = Cases::new(vec![xs], ys).unwrap();
        let interp = TreeInterpreter::default();
        let obj = ExprObjective::new(&interp, &cases, FitnessSpec::sae());
        let params = TreeParams { population: 60, elitism: 2, ..TreeParams::default() };
        let mut a = TreeEvolution::new(params.clone(), set.clone(), 5, &obj).unwrap();
        a.step(&obj);
        let text = serde_json::to_string(&a.state()).unwrap();
        let state: TreeState = serde_json::from_str(&text).unwrap();
        let mut b = TreeEvolution::from_state(params.clone(), set.clone(), state).unwrap();
        a.step(&obj);
        b.step(&obj);
        assert_eq!(a.state(), b.state());
        assert_eq!(a.generation, 2);
        let mut short = b.state();
        short.population.pop();
        assert!(TreeEvolution::from_state(params, set, short).is_err());
    }

    /// `x³ + 2` on 30 points, with `+`, `×` and the constants 1, 2.
    fn cubic() -> (PrimitiveSet, Cases<f32>) {
        let set = PrimitiveSet::expression(&[Op::Add, Op::Mul], vec!["x".into()], vec![1.0, 2.0]);
        let xs: Vec<f32> = (0..30).map(|i| i as f32 / 4.0).collect();
        let ys: Vec<f32> = xs.iter().map(|x| x * x * x + 2.0).collect();
        (set, Cases::new(vec![xs], ys).unwrap())
    }

    /// Scoring in parallel chunks gives the very run of one call, on any thread count (the
    /// errors are per tree; the draws come before the chunks).
    #[test]
    fn chunked_scoring_is_the_same_run() {
        let (set, cases) = cubic();
        let interp = TreeInterpreter::default();
        let obj = ExprObjective::new(&interp, &cases, FitnessSpec::sae());
        let run = |chunks: usize, threads: usize| {
            let params =
                TreeParams { population: 90, score_chunks: chunks, ..TreeParams::default() };
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut e = TreeEvolution::new(params, set.clone(), 7, &obj).unwrap();
                e.step(&obj);
                e.step(&obj);
                e.state()
            })
        };
        let one = run(1, 1);
        assert_eq!(one, run(4, 2));
        assert_eq!(one, run(7, 1));
        let bad = TreeParams { score_chunks: 0, ..TreeParams::default() };
        assert!(bad.validate(&set).unwrap_err().to_string().contains("score_chunks"));
    }

    /// Keep-best reinsertion: the new population is the best of members and children, so
    /// every error is at most the worst of the old population's, and they come sorted.
    #[test]
    fn keep_best_keeps_the_best_of_members_and_children() {
        let (set, cases) = cubic();
        let interp = TreeInterpreter::default();
        let obj = ExprObjective::new(&interp, &cases, FitnessSpec::sae());
        let params = TreeParams { population: 90, keep_best: true, ..TreeParams::default() };
        let mut e = TreeEvolution::new(params, set.clone(), 11, &obj).unwrap();
        for _ in 0..3 {
            let worst = e.errors.iter().copied().map(rank_key).fold(f64::MIN, f64::max);
            let best = e.best().1;
            e.step(&obj);
            assert_eq!(e.population.len(), 90);
            assert!(e.errors.windows(2).all(|w| rank_key(w[0]) <= rank_key(w[1])));
            assert!(e.errors.iter().all(|&x| rank_key(x) <= worst));
            assert!(e.best().1 <= best);
            assert_eq!(e.best_index(), 0);
        }
        let refs: Vec<&Tree> = e.population.iter().collect();
        assert_eq!(obj.errors(&set, &refs), e.errors);
    }

    /// With `distinct`, copies (children equal to a parent, mostly) give way to distinct
    /// trees: a population with enough distinct candidates has no duplicates.
    #[test]
    fn distinct_keep_best_keeps_no_copies() {
        let (set, cases) = cubic();
        let interp = TreeInterpreter::default();
        let obj = ExprObjective::new(&interp, &cases, FitnessSpec::sae());
        let params = TreeParams { population: 90, keep_best: true, ..TreeParams::default() };
        let distinct =
            |e: &TreeEvolution| e.population.iter().collect::<std::collections::HashSet<_>>().len();
        let mut plain = TreeEvolution::new(params.clone(), set.clone(), 11, &obj).unwrap();
        let p = TreeParams { distinct: true, ..params };
        let mut e = TreeEvolution::new(p, set.clone(), 11, &obj).unwrap();
        for _ in 0..3 {
            plain.step(&obj);
            e.step(&obj);
        }
        assert_eq!(distinct(&e), 90);
        assert!(distinct(&plain) < 90, "{}", distinct(&plain));
    }

    /// Children equal to a parent take its error: the very same populations and errors
    /// generation by generation, with fewer trees scored.
    #[test]
    fn reusing_parent_errors_is_the_same_run() {
        let (set, cases) = cubic();
        let interp = TreeInterpreter::default();
        let obj = ExprObjective::new(&interp, &cases, FitnessSpec::sae());
        let mut params = TreeParams { population: 90, ..TreeParams::default() };
        params.operators.crossover_rate = 0.5;
        let mut plain = TreeEvolution::new(params.clone(), set.clone(), 3, &obj).unwrap();
        params.reuse_parent_errors = true;
        let mut reusing = TreeEvolution::new(params, set.clone(), 3, &obj).unwrap();
        let bits = |e: &TreeEvolution| e.errors.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for _ in 0..4 {
            plain.step(&obj);
            reusing.step(&obj);
            assert_eq!(plain.population, reusing.population);
            assert_eq!(bits(&plain), bits(&reusing));
        }
        assert!(reusing.evaluations < plain.evaluations, "{}", reusing.evaluations);
        assert_eq!(plain.evaluations, 90 * 5 - 4);
    }
}
