//! Tabular reinforcement learning for the GP+RL experiments (seed 001 §2.2.3, seed 004 §3.3):
//! Q-learning and Watkins-style naive Q(λ) with replacing traces (Sutton & Barto §7.6), over
//! several Q-tables at once, since GP+RL gives every action node of a program its own table
//! and the bootstrap target of one table's pair is the next table's value.
//!
//! * [`QTable`]: states × actions of values;
//! * [`QLearner`]: the tables, α, γ, λ, the eligibility traces, the update;
//! * [`epsilon_greedy`]: the exploration policy (greedy ties go to the lowest action, so a
//!   biased initial value picks the preferred action);
//! * [`linear_epsilon`]: its schedule, ε decaying linearly over the learning steps.
//!
//! Nothing here draws random numbers except [`epsilon_greedy`], from the stream it is given.

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Values of `states × actions` pairs, row-major by state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QTable {
    pub states: usize,
    pub actions: usize,
    pub q: Vec<f64>,
}

impl QTable {
    /// All values `init(state, action)`.
    pub fn new(states: usize, actions: usize, init: impl Fn(usize, usize) -> f64) -> QTable {
        let q = (0..states * actions).map(|k| init(k / actions, k % actions)).collect();
        QTable { states, actions, q }
    }
    pub fn get(&self, s: usize, a: usize) -> f64 {
        self.q[s * self.actions + a]
    }
    /// The greedy action of `s` (ties: the lowest) and its value.
    pub fn best(&self, s: usize) -> (usize, f64) {
        let row = &self.q[s * self.actions..(s + 1) * self.actions];
        let mut best = 0;
        for (a, &v) in row.iter().enumerate() {
            if v > row[best] {
                best = a;
            }
        }
        (best, row[best])
    }
}

/// A state-action pair of one table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pair {
    pub table: usize,
    pub state: usize,
    pub action: usize,
}

/// Learning rates and the method.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RlParams {
    pub alpha: f64,
    pub gamma: f64,
    /// Trace decay: 0 is one-step Q-learning; above 0, naive Q(λ) with replacing traces.
    pub lambda: f64,
}

impl RlParams {
    /// `field.name = value: rule`.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, v) in [("alpha", self.alpha), ("gamma", self.gamma), ("lambda", self.lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{field}.{name} = {v}: must be in 0..=1"));
            }
        }
        Ok(())
    }
}

/// Traces below this are dropped (they could change no value measurably).
const TRACE_FLOOR: f64 = 1e-8;

/// Q-tables and their learning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QLearner {
    pub params: RlParams,
    pub tables: Vec<QTable>,
    /// Eligibility traces of Q(λ): pairs with their trace, most recent last.
    traces: Vec<(Pair, f64)>,
}

impl QLearner {
    pub fn new(params: RlParams, tables: Vec<QTable>) -> QLearner {
        QLearner { params, tables, traces: Vec::new() }
    }

    pub fn q(&self, p: Pair) -> f64 {
        self.tables[p.table].get(p.state, p.action)
    }

    fn q_mut(&mut self, p: Pair) -> &mut f64 {
        let t = &mut self.tables[p.table];
        &mut t.q[p.state * t.actions + p.action]
    }

    /// The greedy action of `state` in `table` and its value.
    pub fn best(&self, table: usize, state: usize) -> (usize, f64) {
        self.tables[table].best(state)
    }

    /// One backup for pair `from`, which earned reward `r` and led to `next` (a table and a
    /// state; `None`: the episode ended there). Returns the change of `Q(from)`.
    ///
    /// Q-learning: `Q(from) += α (r + γ max_a Q(next, a) − Q(from))`. Naive Q(λ): the TD
    /// error is the same, `from`'s trace is set to 1 (replacing), every traced pair moves by
    /// `α δ e`, and traces decay by `γλ` (never cut on exploratory actions: "naive").
    pub fn update(&mut self, from: Pair, r: f64, next: Option<(usize, usize)>) -> f64 {
        let target = r + next.map_or(0.0, |(t, s)| self.params.gamma * self.best(t, s).1);
        let delta = target - self.q(from);
        let step = self.params.alpha * delta;
        if self.params.lambda == 0.0 {
            *self.q_mut(from) += step;
            return step;
        }
        match self.traces.iter().position(|(p, _)| *p == from) {
            Some(k) => self.traces[k].1 = 1.0,
            None => self.traces.push((from, 1.0)),
        }
        let decay = self.params.gamma * self.params.lambda;
        let mut changed = 0.0;
        for k in 0..self.traces.len() {
            let (p, e) = self.traces[k];
            *self.q_mut(p) += step * e;
            if p == from {
                changed = step * e;
            }
            self.traces[k].1 = e * decay;
        }
        self.traces.retain(|(_, e)| *e >= TRACE_FLOOR);
        if next.is_none() {
            self.traces.clear();
        }
        changed
    }

    /// Forgets the traces (a new episode).
    pub fn end_episode(&mut self) {
        self.traces.clear();
    }
}

/// With probability `epsilon` a uniform action, else the greedy one.
pub fn epsilon_greedy(
    learner: &QLearner,
    table: usize,
    state: usize,
    epsilon: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> usize {
    if epsilon > 0.0 && rng.random::<f64>() < epsilon {
        rng.random_range(0..learner.tables[table].actions)
    } else {
        learner.best(table, state).0
    }
}

/// ε after `done` of `steps` learning steps, decaying linearly from `start` to `end` (and
/// `end` from then on): exploring much while the tables know little, little once they have
/// been learnt, so that the last episodes are spent on the policy the greedy tests will run.
/// A pure function of the step count, hence of the seed, whatever the thread count.
pub fn linear_epsilon(start: f64, end: f64, done: usize, steps: usize) -> f64 {
    if steps == 0 || done >= steps {
        return end;
    }
    start + (end - start) * (done as f64 / steps as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A corridor of `n` states, actions left (0) and right (1), reward 1 at the right end.
    fn corridor(lambda: f64, episodes: usize) -> QLearner {
        use rand::SeedableRng;
        let n = 6;
        let mut l = QLearner::new(
            RlParams { alpha: 0.3, gamma: 0.9, lambda },
            vec![QTable::new(n, 2, |_, _| 0.0)],
        );
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        for _ in 0..episodes {
            let mut s = 0usize;
            for _ in 0..200 {
                let a = epsilon_greedy(&l, 0, s, 0.3, &mut rng);
                let s2 = if a == 1 { s + 1 } else { s.saturating_sub(1) };
                let p = Pair { table: 0, state: s, action: a };
                if s2 == n - 1 {
                    l.update(p, 1.0, None);
                    break;
                }
                l.update(p, 0.0, Some((0, s2)));
                s = s2;
            }
            l.end_episode();
        }
        l
    }

    #[test]
    fn q_learning_and_q_lambda_learn_the_corridor() {
        for lambda in [0.0, 0.5] {
            let l = corridor(lambda, 200);
            for s in 0..5 {
                assert_eq!(l.best(0, s).0, 1, "λ {lambda}: go right in state {s}");
            }
            // Values approach γ^(steps to go): state 4 is one step from the goal.
            assert!((l.best(0, 4).1 - 1.0).abs() < 0.05, "{:?}", l.tables[0].q);
            assert!((l.best(0, 3).1 - 0.9).abs() < 0.05, "{:?}", l.tables[0].q);
        }
    }

    #[test]
    fn q_lambda_spreads_the_reward_back_along_the_trace() {
        let mut l = QLearner::new(
            RlParams { alpha: 0.5, gamma: 0.8, lambda: 0.5 },
            vec![QTable::new(3, 1, |_, _| 0.0)],
        );
        let p = |s| Pair { table: 0, state: s, action: 0 };
        l.update(p(0), 0.0, Some((0, 1)));
        l.update(p(1), 0.0, Some((0, 2)));
        let d = l.update(p(2), 1.0, None);
        assert_eq!(d, 0.5);
        // Pair 1's trace is γλ = 0.4 by then, pair 0's 0.16: α δ e.
        assert!((l.q(p(1)) - 0.5 * 0.4).abs() < 1e-12);
        assert!((l.q(p(0)) - 0.5 * 0.16).abs() < 1e-12);
        let mut one = QLearner::new(
            RlParams { alpha: 0.5, gamma: 0.8, lambda: 0.0 },
            vec![QTable::new(3, 1, |_, _| 0.0)],
        );
        one.update(p(0), 0.0, Some((0, 1)));
        one.update(p(1), 1.0, None);
        assert_eq!((one.q(p(0)), one.q(p(1))), (0.0, 0.5), "one-step: no trace");
    }

    #[test]
    fn linear_epsilon_decays_from_start_to_end() {
        assert_eq!(linear_epsilon(0.3, 0.0, 0, 4000), 0.3);
        assert!((linear_epsilon(0.3, 0.0, 1000, 4000) - 0.225).abs() < 1e-12);
        assert_eq!(linear_epsilon(0.3, 0.0, 4000, 4000), 0.0);
        assert_eq!(linear_epsilon(0.3, 0.05, 9000, 4000), 0.05, "the end value afterwards");
        assert_eq!(linear_epsilon(0.1, 0.1, 123, 4000), 0.1, "constant when start = end");
        let v: Vec<f64> = (0..=40).map(|k| linear_epsilon(0.2, 0.0, k * 100, 4000)).collect();
        assert!(v.windows(2).all(|w| w[1] < w[0]), "strictly decreasing: {v:?}");
    }

    #[test]
    fn biased_initial_value_picks_the_preferred_action() {
        let t = QTable::new(2, 3, |_, a| if a == 1 { 0.0001 } else { 0.0 });
        assert_eq!(t.best(0), (1, 0.0001));
        let z = QTable::new(1, 3, |_, _| 0.0);
        assert_eq!(z.best(0).0, 0, "ties go to the lowest");
    }
}
