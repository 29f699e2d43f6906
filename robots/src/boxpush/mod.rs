//! Kamio & Iba's box pushing by GP + RL (seed 001 §2, seed 004 §3): programs evolved in an
//! ideal simulator (the GP stage), then adapted on line to a "real" robot by Q-tables
//! attached to their action nodes (the RL stage), against Q-learning in a simulator and
//! re-learning on the robot (RL+RL).
//!
//! * [`config`]: the experiment files' GP part and `boxpush-gp`;
//! * [`gp`]: the ideal world as a control program's world, the fitness, the GP stage;
//! * [`gp_family`]: the GP stage as an experiment family;
//! * [`real_config`], [`learn`], [`real_family`]: the real robots' experiments (`aibo`,
//!   `hoap`): the RL stage, the RL+RL baseline, the tests;
//! * [`render`], [`stats`], [`tables`]: pictures, statistics, the papers' tables;
//! * [`trie`], [`memo`]: one start's trajectories shared by a generation's programs, a
//!   program's transitions memoised (the GP stage's two shortcuts, both exact).

pub mod config;
pub mod gp;
pub mod gp_family;
pub mod learn;
pub mod memo;
pub mod real_config;
pub mod real_family;
pub mod render;
pub mod stats;
pub mod tables;
pub mod trie;
