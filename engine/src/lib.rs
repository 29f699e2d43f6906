//! evojit's engine: linear register-machine genetic programming.
//!
//! Programs are variable-length strings of 32-bit instruction words ([`isa`]) for a register
//! machine ([`machine`]); the interpreter ([`interp`]) defines their exact semantics, and any
//! backend behind the [`evaluator::Evaluator`] trait must match it bit for bit. This crate
//! knows nothing of robots or of code generation.

pub mod cases;
pub mod data;
pub mod effective;
pub mod evaluator;
pub mod fitness;
pub mod interp;
pub mod isa;
pub mod machine;
pub mod program;

pub use cases::Cases;
pub use evaluator::{BackendKind, EvalStats, Evaluator, InterpPath, Interpreter};
pub use fitness::{FitnessSpec, Metric, Score, TargetStats};
pub use isa::{Instr, Op, Operand};
pub use machine::{Kind, MachineSpec, Value};
pub use program::Program;
