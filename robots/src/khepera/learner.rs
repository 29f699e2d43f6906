//! The learning process of Experiment 2 (seed §8.2, Table 2): steady-state linear GP doing
//! symbolic regression of the fitness over the memory buffer, in chunks of tournaments.
//!
//! The engine's `Evolution::step` is a whole generation equivalent (10 000 evaluations at
//! the paper's population), far more than one 300 ms control period's worth in accelerated
//! mode, so this runs the same Nordin 4-tournament from the engine's own parts
//! (`SteadyStateTournament`, `LinearVariation`, `init`) with a tournament-level budget. The
//! buffer changes every period, so the objective is non-stationary: each tournament's
//! competitors are re-scored on the current buffer before they are ranked (the paper's step 2).
//! Disjoint tournaments are drawn and scored in batches (parallel inside the evaluator),
//! then applied in order, so results depend on the seed only. Serde-serialisable (floats as
//! bits, RNG state as words) for exact checkpoints.

use evojit_engine::selection::{Selection, SteadyStateTournament, rank_key};
use evojit_engine::variation::Variation;
use evojit_engine::{GpParams, MachineSpec, Objective, Program, init};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Learner {
    params: GpParams,
    machine: MachineSpec,
    population: Vec<Program>,
    #[serde(with = "evojit_engine::exact::f64_vec")]
    errors: Vec<f64>,
    #[serde(with = "evojit_engine::exact::rng")]
    rng: Xoshiro256PlusPlus,
    pub tournaments: u64,
    pub evaluations: u64,
}

/// Population statistics (cached errors: each from the buffer it was last scored on).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnerStats {
    pub best: f64,
    pub mean: f64,
    pub quartiles: [f64; 3],
}

impl Learner {
    pub fn new(params: GpParams, machine: MachineSpec, seed: u64) -> Learner {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let population = init::random_population(
            &machine,
            params.population,
            params.init_len_min,
            params.init_len_max,
            &mut rng,
        );
        let errors = vec![f64::NAN; population.len()];
        Learner { params, machine, population, errors, rng, tournaments: 0, evaluations: 0 }
    }

    pub fn machine(&self) -> &MachineSpec {
        &self.machine
    }

    pub fn member(&self, i: usize) -> &Program {
        &self.population[i]
    }

    /// Runs `count` tournaments against `objective`.
    pub fn work(&mut self, objective: &dyn Objective, count: u64) {
        let variation = self.params.variation();
        let batch = self.params.effective_batch() as u64;
        let mut done = 0;
        while done < count {
            let n = (count - done).min(batch) as usize;
            let sel = SteadyStateTournament { size: self.params.tournament_size, batch: n };
            self.round(objective, &variation, &sel);
            done += n as u64;
        }
    }

    fn score(&mut self, objective: &dyn Objective, progs: &[&Program]) -> Vec<f64> {
        self.evaluations += progs.len() as u64;
        objective
            .score(progs)
            .into_iter()
            .map(|e| if e.is_nan() { f64::INFINITY } else { e })
            .collect()
    }

    fn round(
        &mut self,
        objective: &dyn Objective,
        variation: &dyn Variation,
        sel: &SteadyStateTournament,
    ) {
        let competitors = sel.competitors(self.population.len(), &mut self.rng);
        let progs: Vec<Program> = competitors.iter().map(|&i| self.population[i].clone()).collect();
        let scores = self.score(objective, &progs.iter().collect::<Vec<_>>());
        for (&i, e) in competitors.iter().zip(scores) {
            self.errors[i] = e;
        }
        let matings = sel.matings(&competitors, &self.errors, &mut self.rng);
        let mut children = Vec::with_capacity(2 * matings.len());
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
        let scores = self.score(objective, &children.iter().map(|(_, p)| p).collect::<Vec<_>>());
        self.tournaments += matings.len() as u64;
        for ((slot, child), e) in children.into_iter().zip(scores) {
            self.population[slot] = child;
            self.errors[slot] = e;
        }
    }

    /// The best model on the current buffer: `incumbent` and the `k` members with the lowest
    /// cached errors are re-scored on `objective` (cached errors come from older buffers);
    /// ties keep the incumbent, then the lower cached rank.
    pub fn best(
        &mut self,
        objective: &dyn Objective,
        incumbent: &Program,
        k: usize,
    ) -> (Program, f64) {
        let mut order: Vec<usize> = (0..self.population.len()).collect();
        let k = k.min(order.len());
        order.select_nth_unstable_by(k.saturating_sub(1), |&a, &b| {
            rank_key(self.errors[a]).total_cmp(&rank_key(self.errors[b])).then(a.cmp(&b))
        });
        order.truncate(k);
        order.sort_by(|&a, &b| {
            rank_key(self.errors[a]).total_cmp(&rank_key(self.errors[b])).then(a.cmp(&b))
        });
        let mut progs: Vec<&Program> = vec![incumbent];
        progs.extend(order.iter().map(|&i| &self.population[i]));
        let progs: Vec<Program> = progs.into_iter().cloned().collect();
        let scores = self.score(objective, &progs.iter().collect::<Vec<_>>());
        for (&i, &e) in order.iter().zip(&scores[1..]) {
            self.errors[i] = e;
        }
        let mut best = 0;
        for (j, &e) in scores.iter().enumerate() {
            if e < scores[best] {
                best = j;
            }
        }
        (progs[best].clone(), scores[best])
    }

    pub fn stats(&self) -> LearnerStats {
        let mut finite: Vec<f64> = self.errors.iter().copied().filter(|e| e.is_finite()).collect();
        if finite.is_empty() {
            return LearnerStats { best: f64::NAN, mean: f64::NAN, quartiles: [f64::NAN; 3] };
        }
        finite.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let pos = p * (finite.len() - 1) as f64;
            let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
            finite[lo] + (finite[hi] - finite[lo]) * (pos - lo as f64)
        };
        LearnerStats {
            best: finite[0],
            mean: finite.iter().sum::<f64>() / finite.len() as f64,
            quartiles: [q(0.25), q(0.5), q(0.75)],
        }
    }
}
