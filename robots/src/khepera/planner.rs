//! The planning process's search (seed §8.1): evaluate the world model on all 256 actions in
//! one batch and pick the best.
//!
//! Tie-breaking (a young model often predicts the same fitness for many actions): among the
//! actions with the highest predicted fitness, prefer the higher known pleasure term
//! min(m1, m2) of eq. (3), then the smaller |m1 − m2|, then the lower action index
//! (`16·(m1+7) + (m2+7)`). So a constant model drives straight and fast — the seed's first
//! post-childhood strategy — rather than an arbitrary corner of the action table.

use std::sync::Arc;

use evojit_engine::{Cases, Evaluator, MachineSpec, Program};
use evojit_sim::khepera;

use super::Controller;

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
}

impl Planner {
    /// Model outputs for every action: (predicted fitness, next state), one per action.
    pub fn predict_all(&self, model: &Program, s: &[u16; 8], state: i32) -> (Vec<i32>, Vec<i32>) {
        let acts = actions();
        let n = acts.len();
        let mut inputs: Vec<Vec<i32>> = s.iter().map(|&v| vec![v as i32; n]).collect();
        inputs.push(acts.iter().map(|a| a.0 as i32).collect());
        inputs.push(acts.iter().map(|a| a.1 as i32).collect());
        inputs.push(vec![state; n]);
        let cases = Cases::new(inputs, Vec::new()).expect("equal columns");
        let mut out = self.evaluator.predict(&self.machine, model, &cases);
        let next = out.pop().unwrap_or_else(|| vec![0; n]);
        let pred = out.pop().unwrap_or_else(|| vec![0; n]);
        (pred, next)
    }

    /// The best action under `model` (tie-breaking in the module doc).
    pub fn choose(&self, model: &Program, s: &[u16; 8], state: i32) -> Choice {
        let (pred, next) = self.predict_all(model, s, state);
        let acts = actions();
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
        Choice { action: best, m: acts[best], predicted: pred[best], next_state: next[best] }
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
}

impl Controller for ModelController {
    fn act(&mut self, sensors: &[u16; 8]) -> (i8, i8) {
        let c = self.planner.choose(&self.model, sensors, self.state);
        self.state = c.next_state;
        c.m
    }
}
