//! evojit's experiments and command-line tool.
//!
//! This crate composes the others: the GP engine (`evojit-engine`), the native-code backends
//! (`evojit-jit`) and the robot simulator (`evojit-sim`), and owns the `evojit` binary.

pub mod backend;
pub mod bench;
pub mod cli;
pub mod error;
pub mod khepera;
pub mod output;
pub mod regress;
