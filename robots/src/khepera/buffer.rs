//! The memory buffer of Experiment 2 (seed §8.1, §8.3): the last events the robot lived
//! through, each one (8 sensors, 2 motor levels, resulting fitness, state input).
//!
//! Replacement once full ([`Policy`]): `fifo` shifts out the oldest event (the paper's first
//! attempt, which forgot early mistakes); `protect-childhood` keeps the first `protected`
//! events (recorded during childhood, the noisy period before the buffer first fills) fixed
//! forever and shifts out the oldest of the others. Which childhood events are protected:
//! `protect = "first"` (the first k) or `"painful"` (the k with the most sensor activity,
//! i.e. the early encounters with obstacles). Unprotected events stay in arrival order.

use evojit_engine::Cases;
use serde::{Deserialize, Serialize};

use super::config::{Policy, Protect};

/// One experience: what the robot sensed, did, felt, and the state it acted in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Event {
    pub s: [u16; 8],
    pub m: [i8; 2],
    pub fitness: i32,
    pub state: i32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Buffer {
    pub capacity: usize,
    pub policy: Policy,
    pub protected: usize,
    pub protect: Protect,
    pub events: Vec<Event>,
    /// The buffer has been full once: childhood is over.
    pub filled: bool,
}

/// Input register names of the world model g (eq. 5), in register order.
pub fn model_inputs() -> Vec<String> {
    let mut v: Vec<String> = (0..8).map(|i| format!("s{i}")).collect();
    v.extend(["m1", "m2", "state"].map(String::from));
    v
}

/// A motor level as the model sees it: the paper's 0..=15 (level + 7; 0 = full reverse,
/// 7 = stop, 15 = full forward). Non-negative inputs keep the bitwise operations and
/// products monotone in speed, which signed levels would not be.
pub fn motor_input(level: i8) -> i32 {
    level as i32 - evojit_sim::khepera::MIN_LEVEL as i32
}

/// Output register names of g: predicted fitness, next state.
pub fn model_outputs() -> Vec<String> {
    vec!["fitness".into(), "next_state".into()]
}

impl Buffer {
    pub fn new(capacity: usize, policy: Policy, protected: usize, protect: Protect) -> Buffer {
        Buffer {
            capacity,
            policy,
            protected,
            protect,
            events: Vec::with_capacity(capacity),
            filled: false,
        }
    }

    pub fn in_childhood(&self) -> bool {
        !self.filled
    }

    pub fn push(&mut self, e: Event) {
        if self.events.len() >= self.capacity {
            let oldest = match self.policy {
                Policy::Fifo => 0,
                Policy::ProtectChildhood => self.protected.min(self.capacity - 1),
            };
            self.events.remove(oldest);
        }
        self.events.push(e);
        if self.events.len() >= self.capacity && !self.filled {
            self.filled = true;
            if self.policy == Policy::ProtectChildhood && self.protect == Protect::Painful {
                // Move the most stimulating childhood events to the protected front (stable).
                let mut order: Vec<usize> = (0..self.events.len()).collect();
                let pain = |e: &Event| e.s.iter().map(|&v| v as u32).sum::<u32>();
                order.sort_by(|&a, &b| {
                    pain(&self.events[b]).cmp(&pain(&self.events[a])).then(a.cmp(&b))
                });
                let mut keep = vec![false; self.events.len()];
                for &i in &order[..self.protected.min(order.len())] {
                    keep[i] = true;
                }
                let front = self.events.iter().enumerate().filter(|(i, _)| keep[*i]);
                let back = self.events.iter().enumerate().filter(|(i, _)| !keep[*i]);
                self.events = front.chain(back).map(|(_, e)| *e).collect();
            }
        }
    }

    /// The events as regression cases: inputs s0..s7, m1, m2, state; target the fitness.
    pub fn cases(&self) -> Cases<i32> {
        let mut inputs: Vec<Vec<i32>> =
            (0..11).map(|_| Vec::with_capacity(self.events.len())).collect();
        for e in &self.events {
            for (col, &v) in inputs.iter_mut().zip(&e.s) {
                col.push(v as i32);
            }
            inputs[8].push(motor_input(e.m[0]));
            inputs[9].push(motor_input(e.m[1]));
            inputs[10].push(e.state);
        }
        let target = self.events.iter().map(|e| e.fitness).collect();
        Cases::new(inputs, target).expect("equal columns")
    }
}
