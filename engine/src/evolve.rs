//! The evolutionary algorithm: parameters, population, and the step loop.
//!
//! [`Evolution`] runs Nordin's steady-state tournament (or a generational tournament for
//! comparison) over a population of linear programs. One [`Evolution::step`] is one
//! *generation equivalent*: as many offspring evaluations as there are members.
//!
//! Sequential and batched steady state. Nordin's algorithm is sequential: draw 4 distinct
//! members, the better two breed, their two offspring are scored and replace the worse two,
//! then the next tournament sees the changed population. That is `gp.batch = 1`, exactly
//! (the test `engine/tests/steady_state.rs` checks it against the loop written out). With
//! `batch = b > 1` (the *batched variant*), b disjoint tournaments are drawn at once and
//! their 2b offspring scored in one call, which an evaluator can spread over threads or
//! compile together; the variant differs from the sequential algorithm only in that a
//! tournament cannot pick an offspring of another tournament of its own batch. `batch`
//! unset means automatic (population / 8, at most 512): the throughput default of symbolic
//! regression. The Khepera experiments set it in their files (Experiment 1: 1, the paper's
//! loop, because every evaluation drives the robot).
//!
//! Determinism whatever the thread count: every random choice is drawn sequentially from one
//! xoshiro256++ stream; parallelism happens only inside `Objective::score`, which gets whole
//! batches (`batch` disjoint tournaments at once, or a whole generation) and returns errors in
//! order; replacements are then applied in order. Results depend only on the seed.
//!
//! Resumable: `Evolution` is serde-serialisable (population, cached errors bit-exact, RNG
//! state, counters), so a checkpoint restored with [`Evolution::from_json`] continues exactly
//! as the uninterrupted run would.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::init;
use crate::machine::{MachineError, MachineSpec};
use crate::objective::Objective;
use crate::program::{DEFAULT_MAX_LEN, HARD_MAX_LEN, LoadError, Program};
use crate::selection::{GenerationalTournament, Selection, SteadyStateTournament, rank_key};
use crate::variation::{LinearVariation, Variation};

/// Which selection scheme drives evolution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SelectionKind {
    /// Nordin's steady-state 4-tournament.
    #[default]
    SteadyState,
    /// Generational k-tournament with elitism.
    Generational,
}

impl SelectionKind {
    pub const fn name(self) -> &'static str {
        match self {
            SelectionKind::SteadyState => "steady-state",
            SelectionKind::Generational => "generational",
        }
    }
}

impl std::str::FromStr for SelectionKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "steady-state" => Ok(SelectionKind::SteadyState),
            "generational" => Ok(SelectionKind::Generational),
            other => {
                Err(format!("unknown selection '{other}' (allowed: steady-state, generational)"))
            }
        }
    }
}

/// Population limits.
pub const MIN_POPULATION: usize = 4;
pub const MAX_POPULATION: usize = 10_000_000;
/// Upper bound of the automatic batch size.
pub const MAX_AUTO_BATCH: usize = 512;

/// GP parameters (the `[gp]` table of a run configuration). Defaults are the paper's
/// Table 1/2 values, with a regression-sized population.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GpParams {
    pub population: usize,
    /// Maximum program length in instructions (the paper: 256, or 1024).
    pub max_len: usize,
    pub init_len_min: usize,
    pub init_len_max: usize,
    pub crossover_rate: f64,
    pub mutation_rate: f64,
    /// Share of mutations that change an immediate instead of flipping a bit.
    pub immediate_rate: f64,
    pub selection: SelectionKind,
    pub tournament_size: usize,
    /// Generational selection only: members copied unchanged into the next generation.
    /// Bounded by the population under every scheme, so that no file carries a value that
    /// would break the run if its selection were switched.
    pub elitism: usize,
    /// Steady-state only: disjoint tournaments drawn and scored together. 1 is Nordin's
    /// sequential algorithm; more is the batched variant (see the module doc); `None`:
    /// automatic, population/8 in 1..=512.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub batch: Option<usize>,
}

impl Default for GpParams {
    fn default() -> Self {
        GpParams {
            population: 1000,
            max_len: DEFAULT_MAX_LEN,
            init_len_min: init::DEFAULT_INIT_LEN.0,
            init_len_max: init::DEFAULT_INIT_LEN.1,
            crossover_rate: 0.9,
            mutation_rate: 0.05,
            immediate_rate: 0.0,
            selection: SelectionKind::SteadyState,
            tournament_size: 4,
            elitism: 1,
            batch: None,
        }
    }
}

/// An out-of-range parameter: `gp.<field> = <value>: must be ...`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("gp.{field} = {value}: {rule}")]
pub struct ParamError {
    pub field: &'static str,
    pub value: String,
    pub rule: String,
}

fn check_range(
    field: &'static str,
    v: usize,
    lo: usize,
    hi: usize,
    why: &str,
) -> Result<(), ParamError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ParamError {
            field,
            value: v.to_string(),
            rule: format!("must be in {lo}..={hi}{why}"),
        })
    }
}

fn check_rate(field: &'static str, v: f64) -> Result<(), ParamError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ParamError { field, value: v.to_string(), rule: "must be in 0..=1".into() })
    }
}

impl GpParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("population", self.population, MIN_POPULATION, MAX_POPULATION, "")?;
        check_range("max_len", self.max_len, 1, HARD_MAX_LEN, "")?;
        check_range("init_len_min", self.init_len_min, 1, self.max_len, " (max_len)")?;
        check_range(
            "init_len_max",
            self.init_len_max,
            self.init_len_min,
            self.max_len,
            " (init_len_min..=max_len)",
        )?;
        check_rate("crossover_rate", self.crossover_rate)?;
        check_rate("mutation_rate", self.mutation_rate)?;
        check_rate("immediate_rate", self.immediate_rate)?;
        match self.selection {
            SelectionKind::SteadyState => {
                check_range(
                    "tournament_size",
                    self.tournament_size,
                    4,
                    self.population,
                    " (steady-state: 4..=population)",
                )?;
                if let Some(b) = self.batch {
                    let hi = self.population / self.tournament_size;
                    check_range(
                        "batch",
                        b,
                        1,
                        hi,
                        " (population / tournament_size: tournaments are disjoint)",
                    )?;
                }
            }
            SelectionKind::Generational => {
                check_range(
                    "tournament_size",
                    self.tournament_size,
                    1,
                    self.population,
                    " (generational: 1..=population)",
                )?;
            }
        }
        // Every scheme: elites are members of the population, one place left for a child.
        check_range("elitism", self.elitism, 0, self.population - 1, " (population - 1)")?;
        Ok(())
    }

    /// The number of disjoint tournaments per batch actually used.
    pub fn effective_batch(&self) -> usize {
        let cap = (self.population / self.tournament_size.max(1)).max(1);
        self.batch.unwrap_or((self.population / 8).clamp(1, MAX_AUTO_BATCH)).clamp(1, cap)
    }

    /// The variation operator these parameters describe.
    pub fn variation(&self) -> LinearVariation {
        LinearVariation {
            crossover_rate: self.crossover_rate,
            mutation_rate: self.mutation_rate,
            immediate_rate: self.immediate_rate,
            max_len: self.max_len,
        }
    }
}

/// Why an evolution cannot be created or restored.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvolutionError {
    #[error("{0}")]
    Params(#[from] ParamError),
    #[error("{0}")]
    Machine(#[from] MachineError),
    #[error("checkpoint: {0}")]
    Json(String),
    #[error("checkpoint: population[{member}]: {error}")]
    Program { member: usize, error: LoadError },
    #[error("checkpoint: {0}")]
    Inconsistent(String),
}

/// Statistics of the population after a step (errors over finite values only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Steps (generation equivalents) done so far.
    pub step: u64,
    /// Objective evaluations so far (offspring, initial population, re-scored competitors).
    pub evaluations: u64,
    pub best: f64,
    pub best_index: usize,
    pub mean: f64,
    /// 25 %, 50 %, 75 % quantiles (linear interpolation).
    pub quartiles: [f64; 3],
    /// Members with a finite error.
    pub finite: usize,
    pub mean_len: f64,
    pub mean_effective_len: f64,
}

impl StepReport {
    /// The report of a population with these `errors` (any representation): the best is
    /// `errors[best_index]` (NaN counts as +inf), the other statistics are over the finite errors.
    pub fn of_errors(
        step: u64,
        evaluations: u64,
        errors: &[f64],
        best_index: usize,
        mean_len: f64,
        mean_effective_len: f64,
    ) -> StepReport {
        let mut finite: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
        finite.sort_by(f64::total_cmp);
        let quantile = |q: f64| -> f64 {
            if finite.is_empty() {
                return f64::NAN;
            }
            let pos = q * (finite.len() - 1) as f64;
            let lo = pos.floor() as usize;
            let hi = pos.ceil() as usize;
            finite[lo] + (finite[hi] - finite[lo]) * (pos - lo as f64)
        };
        let mean = if finite.is_empty() {
            f64::NAN
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        };
        StepReport {
            step,
            evaluations,
            best: errors.get(best_index).map_or(f64::INFINITY, |&e| rank_key(e)),
            best_index,
            mean,
            quartiles: [quantile(0.25), quantile(0.5), quantile(0.75)],
            finite: finite.len(),
            mean_len,
            mean_effective_len,
        }
    }
}

/// A running evolution.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evolution {
    params: GpParams,
    machine: MachineSpec,
    population: Vec<Program>,
    /// Cached errors; NaN means "not scored yet" (objective NaNs are stored as +inf).
    #[serde(with = "crate::exact::f64_vec")]
    errors: Vec<f64>,
    #[serde(with = "crate::exact::rng")]
    rng: Xoshiro256PlusPlus,
    evaluations: u64,
    steps: u64,
}

impl Evolution {
    /// A random initial population drawn from `seed`. Nothing is scored until the first step.
    pub fn new(
        params: GpParams,
        machine: MachineSpec,
        seed: u64,
    ) -> Result<Evolution, EvolutionError> {
        params.validate()?;
        machine.validate()?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let population = init::random_population(
            &machine,
            params.population,
            params.init_len_min,
            params.init_len_max,
            &mut rng,
        );
        let errors = vec![f64::NAN; population.len()];
        Ok(Evolution { params, machine, population, errors, rng, evaluations: 0, steps: 0 })
    }

    pub fn params(&self) -> &GpParams {
        &self.params
    }
    pub fn machine(&self) -> &MachineSpec {
        &self.machine
    }
    pub fn population(&self) -> &[Program] {
        &self.population
    }
    /// Cached errors, one per member (NaN: not scored yet).
    pub fn errors(&self) -> &[f64] {
        &self.errors
    }
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The member with the lowest cached error (ties: lowest index).
    pub fn best_index(&self) -> usize {
        let mut best = 0;
        for (i, &e) in self.errors.iter().enumerate() {
            if rank_key(e) < rank_key(self.errors[best]) {
                best = i;
            }
        }
        best
    }

    /// The best member and its cached error (+inf if nothing is scored yet).
    pub fn best(&self) -> (&Program, f64) {
        let i = self.best_index();
        (&self.population[i], rank_key(self.errors[i]))
    }

    /// Scores `idx` and stores the errors.
    fn rescore(&mut self, objective: &dyn Objective, idx: &[usize]) {
        if idx.is_empty() {
            return;
        }
        let progs: Vec<&Program> = idx.iter().map(|&i| &self.population[i]).collect();
        let scores = objective.score(&progs);
        self.evaluations += idx.len() as u64;
        for (k, &i) in idx.iter().enumerate() {
            self.errors[i] = sanitize(scores.get(k).copied());
        }
    }

    /// One generation equivalent with the variation described by the parameters.
    pub fn step(&mut self, objective: &dyn Objective) -> StepReport {
        let variation = self.params.variation();
        self.step_with(objective, &variation)
    }

    /// One generation equivalent with a custom variation operator.
    pub fn step_with(
        &mut self,
        objective: &dyn Objective,
        variation: &dyn Variation,
    ) -> StepReport {
        let n = self.population.len();
        let unscored: Vec<usize> = (0..n).filter(|&i| self.errors[i].is_nan()).collect();
        self.rescore(objective, &unscored);
        match self.params.selection {
            SelectionKind::SteadyState => {
                let size = self.params.tournament_size;
                let batch = self.params.effective_batch();
                let mut produced = 0;
                while produced < n {
                    let wanted = (n - produced).div_ceil(2).min(batch);
                    let sel = SteadyStateTournament { size, batch: wanted };
                    produced += self.round(objective, variation, &sel);
                }
            }
            SelectionKind::Generational => {
                let sel = GenerationalTournament {
                    size: self.params.tournament_size,
                    elitism: self.params.elitism,
                };
                self.round(objective, variation, &sel);
            }
        }
        self.steps += 1;
        self.report()
    }

    /// Runs `count` steady-state tournaments (in batches of at most `params.batch` disjoint
    /// ones) and returns the number run: the unit of work for a learner whose budget is set per
    /// control period rather than per generation (the memory-based Khepera experiment).
    pub fn tournaments(&mut self, objective: &dyn Objective, count: u64) -> u64 {
        let variation = self.params.variation();
        let batch = self.params.effective_batch() as u64;
        let mut done = 0;
        while done < count {
            let n = (count - done).min(batch) as usize;
            let sel = SteadyStateTournament { size: self.params.tournament_size, batch: n };
            self.round(objective, &variation, &sel);
            done += n as u64;
        }
        done
    }

    /// Re-scores the members `idx` on `objective`, stores and returns their errors.
    pub fn rescore_members(&mut self, objective: &dyn Objective, idx: &[usize]) -> Vec<f64> {
        self.rescore(objective, idx);
        idx.iter().map(|&i| self.errors[i]).collect()
    }

    /// The indices of the `k` members with the lowest cached errors, best first (ties: lower
    /// index first).
    pub fn ranked(&self, k: usize) -> Vec<usize> {
        let cmp = |a: &usize, b: &usize| {
            rank_key(self.errors[*a]).total_cmp(&rank_key(self.errors[*b])).then(a.cmp(b))
        };
        let mut order: Vec<usize> = (0..self.population.len()).collect();
        let k = k.min(order.len());
        if k == 0 {
            return Vec::new();
        }
        order.select_nth_unstable_by(k - 1, cmp);
        order.truncate(k);
        order.sort_by(cmp);
        order
    }

    /// One selection round; returns the number of offspring evaluated.
    fn round(
        &mut self,
        objective: &dyn Objective,
        variation: &dyn Variation,
        sel: &dyn Selection,
    ) -> usize {
        let competitors = sel.competitors(self.population.len(), &mut self.rng);
        if !objective.stationary() {
            self.rescore(objective, &competitors);
        }
        let matings = sel.matings(&competitors, &self.errors, &mut self.rng);
        let mut children: Vec<(usize, Program)> = Vec::with_capacity(2 * matings.len());
        for m in &matings {
            let (a, b) = variation.vary(
                &self.population[m.parents[0]],
                &self.population[m.parents[1]],
                &self.machine,
                &mut self.rng,
            );
            for (slot, child) in m.replace.iter().zip([a, b]) {
                if let Some(slot) = *slot {
                    children.push((slot, child));
                }
            }
        }
        let progs: Vec<&Program> = children.iter().map(|(_, p)| p).collect();
        let scores = objective.score(&progs);
        self.evaluations += children.len() as u64;
        let count = children.len();
        for (k, (slot, child)) in children.into_iter().enumerate() {
            self.population[slot] = child;
            self.errors[slot] = sanitize(scores.get(k).copied());
        }
        count
    }

    /// Statistics of the current population.
    pub fn report(&self) -> StepReport {
        let n = self.population.len().max(1) as f64;
        let mean_len = self.population.iter().map(|p| p.len()).sum::<usize>() as f64 / n;
        let mean_effective_len = self
            .population
            .iter()
            .map(|p| p.effective(&self.machine).map_or(0, |e| e.len()))
            .sum::<usize>() as f64
            / n;
        StepReport::of_errors(
            self.steps,
            self.evaluations,
            &self.errors,
            self.best_index(),
            mean_len,
            mean_effective_len,
        )
    }

    /// A checkpoint as JSON.
    pub fn to_json(&self) -> String {
        // Every field is plain data (floats stored as bits), so this cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Restores a checkpoint, checking that it is consistent.
    pub fn from_json(json: &str) -> Result<Evolution, EvolutionError> {
        let evo: Evolution =
            serde_json::from_str(json).map_err(|e| EvolutionError::Json(e.to_string()))?;
        evo.check()?;
        Ok(evo)
    }

    /// Consistency of a deserialised evolution.
    pub fn check(&self) -> Result<(), EvolutionError> {
        self.params.validate()?;
        self.machine.validate()?;
        if self.population.len() != self.params.population {
            return Err(EvolutionError::Inconsistent(format!(
                "population has {} members, gp.population is {}",
                self.population.len(),
                self.params.population
            )));
        }
        if self.errors.len() != self.population.len() {
            return Err(EvolutionError::Inconsistent(format!(
                "{} errors for {} members",
                self.errors.len(),
                self.population.len()
            )));
        }
        for (member, p) in self.population.iter().enumerate() {
            p.decode(&self.machine).map_err(|error| EvolutionError::Program { member, error })?;
            if p.is_empty() || p.len() > self.params.max_len {
                return Err(EvolutionError::Inconsistent(format!(
                    "population[{member}] has {} instructions, allowed 1..={}",
                    p.len(),
                    self.params.max_len
                )));
            }
        }
        Ok(())
    }
}

fn sanitize(e: Option<f64>) -> f64 {
    match e {
        Some(e) if !e.is_nan() => e,
        _ => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elitism_is_bounded_by_the_population_under_every_selection() {
        for selection in [SelectionKind::SteadyState, SelectionKind::Generational] {
            let p = GpParams { selection, population: 100, elitism: 99, ..GpParams::default() };
            assert_eq!(p.validate(), Ok(()), "{selection:?}");
            let p = GpParams { elitism: 100, ..p };
            let e = p.validate().unwrap_err();
            assert_eq!(e.field, "elitism", "{selection:?}");
            assert!(e.to_string().contains("must be in 0..=99"), "{e}");
            let p = GpParams { elitism: 99_999_999_999, ..p };
            assert_eq!(p.validate().unwrap_err().field, "elitism", "{selection:?}");
        }
    }
}
