//! evojit's experiments, as a library under the `evojit` binary.
//!
//! This crate composes the others: the GP engine (`evojit-engine`), the native-code backends
//! (`evojit-jit`) and the robot simulator (`evojit-sim`). The binary (`src/bin/evojit/`:
//! argument parsing, printing, progress bars, Ctrl-C) is a thin layer over it; nothing here
//! prints, exits or installs signal handlers: runs take an interrupt flag and return
//! [`error::Error`].
//!
//! * [`lifecycle`]: run, checkpoint, resume, view, plot and batch for every experiment
//!   family, dispatched on the experiment file's `experiment` key.
//! * [`khepera`]: Nordin & Banzhaf's two Khepera experiments, as two such families;
//!   [`boxpush`]: Kamio & Iba's GP + RL box pushing (the GP stage, AIBO, HOAP-1);
//!   [`subsumption`]: Liu & Iba's eye-hand evolutionary subsumption and its direct-GP
//!   baseline; [`sbot`]: Van Lierde's s-bot experiments (CTRNN / perceptron controllers
//!   evolved by Tuci's GA); [`families`]: the registry of the shipped families.
//! * [`regress`]: symbolic-regression runs into a results folder (the driver itself is
//!   `evojit_engine::regress`).
//! * [`backend`]: the one place where a configured backend name becomes an evaluator.

#![forbid(unsafe_code)]

pub mod backend;
pub mod boxpush;
pub mod config_check;
pub mod error;
pub mod families;
pub mod khepera;
pub mod lifecycle;
pub mod output;
pub mod regress;
pub mod sbot;
pub mod subsumption;
