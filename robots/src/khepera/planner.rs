//! The planning process's search (seed §8.1): evaluate the world model on all 256 actions in
//! one batch and pick the best.
//!
//! Tie-breaking (a young model often predicts the same fitness for many actions), `[memory]
//! ties`: `random` (default) picks uniformly among the best-predicted actions with the
//! planner's RNG, so a model that is indifferent to the action explores instead of repeating
//! one action (a robot pressed against a wall by a model that ignores m1, m2 would stay there
//! for ever); `pleasure` prefers the higher known pleasure term min(m1, m2) of eq. (3), then
//! the smaller |m1 − m2|, then the lower action index; `first` keeps the first best action in
//! action-index order (left level −7 first, then right level −7 first), as a plain
//! `if f > best` scan over the 256 actions does.

use std::sync::Arc;

use evojit_engine::{Cases, Evaluator, MachineSpec, Program};
use evojit_sim::khepera;
use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::Controller;
use super::buffer::motor_input;
use super::config::Ties;

/// How [`Planner::choose`] breaks a tie, with the RNG that `random` draws from.
pub enum TieBreak<'a> {
    Random(&'a mut Xoshiro256PlusPlus),
    Pleasure,
    First,
}

impl<'a> TieBreak<'a> {
    /// The rule `ties` names, drawing from `rng` if it is `random`.
    pub fn new(ties: Ties, rng: &'a mut Xoshiro256PlusPlus) -> TieBreak<'a> {
        match ties {
            Ties::Random => TieBreak::Random(rng),
            Ties::Pleasure => TieBreak::Pleasure,
            Ties::First => TieBreak::First,
        }
    }
}

/// The 256 actions as (m1, m2) signed levels, in action-index order.
pub fn actions() -> Vec<(i8, i8)> {
    (0..khepera::NUM_ACTIONS).map(|a| khepera::action_to_levels(a).expect("in range")).collect()
}

/// A world model and the evaluator it runs on.
pub struct Planner {
    pub machine: MachineSpec,
    pub evaluator: Arc<dyn Evaluator<i32>>,
}

/// The chosen action, its predicted fitness and the model's next state for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Choice {
    pub action: usize,
    pub m: (i8, i8),
    pub predicted: i32,
    pub next_state: i32,
    /// Actions sharing the best prediction: 256 when the model ignores the motors.
    pub tied: u16,
}

impl Planner {
    /// Model outputs for every action: (predicted fitness, next state), one per action.
    pub fn predict_all(&self, model: &Program, s: &[u16; 8], state: i32) -> (Vec<i32>, Vec<i32>) {
        let acts = actions();
        let n = acts.len();
        let mut inputs: Vec<Vec<i32>> = s.iter().map(|&v| vec![v as i32; n]).collect();
        inputs.push(acts.iter().map(|a| motor_input(a.0)).collect());
        inputs.push(acts.iter().map(|a| motor_input(a.1)).collect());
        inputs.push(vec![state; n]);
        let cases = Cases::new(inputs, Vec::new()).expect("equal columns");
        let mut out = self.evaluator.predict(&self.machine, model, &cases);
        let next = out.pop().unwrap_or_else(|| vec![0; n]);
        let pred = out.pop().unwrap_or_else(|| vec![0; n]);
        (pred, next)
    }

    /// The best action under `model` (tie-breaking in the module doc).
    pub fn choose(&self, model: &Program, s: &[u16; 8], state: i32, ties: TieBreak<'_>) -> Choice {
        let (pred, next) = self.predict_all(model, s, state);
        let acts = actions();
        let top = pred.iter().copied().max().unwrap_or(0);
        let tied = pred.iter().filter(|&&p| p == top).count() as u16;
        let best = match ties {
            TieBreak::Random(rng) => {
                let tied: Vec<usize> = (0..acts.len()).filter(|&a| pred[a] == top).collect();
                tied[rng.random_range(0..tied.len())]
            }
            TieBreak::First => pred.iter().position(|&p| p == top).unwrap_or(0),
            TieBreak::Pleasure => {
                let key = |a: usize| {
                    let (l, r) = acts[a];
                    (pred[a], l.min(r), -((l as i32 - r as i32).abs()))
                };
                let mut best = 0;
                for a in 1..acts.len() {
                    if key(a) > key(best) {
                        best = a;
                    }
                }
                best
            }
        };
        Choice { action: best, m: acts[best], predicted: pred[best], next_state: next[best], tied }
    }

    /// The model's outputs for a given action (childhood's random actions still move the state).
    pub fn outputs_for(
        &self,
        model: &Program,
        s: &[u16; 8],
        state: i32,
        action: usize,
    ) -> (i32, i32) {
        let (pred, next) = self.predict_all(model, s, state);
        (pred[action], next[action])
    }
}

/// A fixed model driving the robot (for `evojit view`): plans each period, carries the state.
pub struct ModelController {
    pub planner: Planner,
    pub model: Program,
    pub state: i32,
    pub ties: Ties,
    /// Draws for random tie-breaking.
    pub rng: Xoshiro256PlusPlus,
}

impl Controller for ModelController {
    fn act(&mut self, sensors: &[u16; 8]) -> (i8, i8) {
        let ties = TieBreak::new(self.ties, &mut self.rng);
        let c = self.planner.choose(&self.model, sensors, self.state, ties);
        self.state = c.next_state;
        c.m
    }
}
