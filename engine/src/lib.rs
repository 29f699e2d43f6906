//! evojit's engine: linear register-machine genetic programming.
//!
//! Programs are variable-length strings of 32-bit instruction words ([`isa`]) for a register
//! machine ([`machine`]); the interpreter ([`interp`]) defines their exact semantics, and any
//! backend behind the [`evaluator::Evaluator`] trait must match it bit for bit. This crate
//! knows nothing of robots or of code generation. [`regress`] is symbolic regression as a
//! library: problem loading, configuration, the run loop and its result.

#![forbid(unsafe_code)]

pub mod approx;
pub mod cases;
pub mod data;
pub mod disasm;
pub mod edge;
pub mod effective;
pub mod evaluator;
pub mod evolve;
pub mod exact;
pub mod fitness;
pub mod ga;
pub mod init;
pub mod interp;
pub mod isa;
pub mod machine;
pub mod model;
pub mod neural;
pub mod objective;
pub mod optimize;
pub mod program;
pub mod regress;
pub mod rl;
pub mod selection;
pub mod simplify;
pub mod tree;
pub mod variation;

pub use cases::Cases;
pub use evaluator::{BackendKind, EvalStats, Evaluator, InterpPath, Interpreter};
pub use evolve::{Evolution, EvolutionError, GpParams, ParamError, SelectionKind, StepReport};
pub use fitness::{FitnessSpec, Metric, Score, TargetStats};
pub use isa::{Instr, Op, Operand};
pub use machine::{Kind, MachineSpec, Value};
pub use model::{Model, ModelError};
pub use objective::{Objective, Regression};
pub use program::Program;
pub use selection::{GenerationalTournament, Mating, Selection, SteadyStateTournament};
pub use variation::{
    BitFlipMutation, ImmediateMutation, LinearVariation, TwoPointCrossover, Variation,
};
