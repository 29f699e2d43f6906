//! The learning process of Experiment 2 (seed §8.2, Table 2): steady-state linear GP doing
//! symbolic regression of the fitness over the memory buffer, in chunks of tournaments.
//!
//! The engine's `Evolution::step` is a whole generation equivalent (10 000 evaluations at
//! the paper's population), far more than one 300 ms control period's worth in accelerated
//! mode, so this runs the engine's Nordin 4-tournament with a tournament-level budget
//! (`Evolution::tournaments`). The buffer changes every period, so the objective is
//! non-stationary: each tournament's competitors are re-scored on the current buffer before
//! they are ranked (the paper's step 2). Disjoint tournaments are drawn and scored in batches
//! (parallel inside the evaluator), then applied in order, so results depend on the seed only.
//! Serde-serialisable through `Evolution` for exact checkpoints.

use evojit_engine::{Evolution, EvolutionError, GpParams, MachineSpec, Objective, Program};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Learner {
    evolution: Evolution,
    pub tournaments: u64,
}

/// Population statistics (cached errors: each from the buffer it was last scored on).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnerStats {
    pub best: f64,
    pub mean: f64,
    pub quartiles: [f64; 3],
}

impl Learner {
    pub fn new(
        params: GpParams,
        machine: MachineSpec,
        seed: u64,
    ) -> Result<Learner, EvolutionError> {
        Ok(Learner { evolution: Evolution::new(params, machine, seed)?, tournaments: 0 })
    }

    pub fn params(&self) -> &GpParams {
        self.evolution.params()
    }

    /// Consistency of a deserialised learner: every member decodes on its machine and fits
    /// its parameters (see `Evolution::check`).
    pub fn check(&self) -> Result<(), EvolutionError> {
        self.evolution.check()
    }

    pub fn machine(&self) -> &MachineSpec {
        self.evolution.machine()
    }

    pub fn member(&self, i: usize) -> &Program {
        &self.evolution.population()[i]
    }

    pub fn evaluations(&self) -> u64 {
        self.evolution.evaluations()
    }

    /// Runs `count` tournaments against `objective` (the current buffer).
    pub fn work(&mut self, objective: &dyn Objective, count: u64) {
        self.tournaments += self.evolution.tournaments(&Changing(objective), count);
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
        let order = self.evolution.ranked(k);
        let incumbent_error = objective
            .score(&[incumbent])
            .first()
            .copied()
            .map_or(f64::INFINITY, |e| if e.is_nan() { f64::INFINITY } else { e });
        let errors = self.evolution.rescore_members(objective, &order);
        let mut best = (incumbent.clone(), incumbent_error);
        for (&i, &e) in order.iter().zip(&errors) {
            if e < best.1 {
                best = (self.member(i).clone(), e);
            }
        }
        best
    }

    pub fn stats(&self) -> LearnerStats {
        let r = self.evolution.report();
        LearnerStats { best: r.best, mean: r.mean, quartiles: r.quartiles }
    }
}

/// The buffer objective as the engine must see it: non-stationary, so that every tournament
/// re-scores its competitors on the current buffer.
struct Changing<'a>(&'a dyn Objective);

impl Objective for Changing<'_> {
    fn score(&self, programs: &[&Program]) -> Vec<f64> {
        self.0.score(programs)
    }

    fn stationary(&self) -> bool {
        false
    }
}
