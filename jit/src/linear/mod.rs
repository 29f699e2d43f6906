//! The linear-GP backend: register-machine programs compiled to SIMD loops over all cases.
//!
//! [`codegen`] builds the Cranelift IR of one program, [`x86`] emits x86-64 code for it in
//! one pass (the fast-compiling tier), [`evaluator`] compiles batches in parallel and
//! implements [`evojit_engine::Evaluator`] for always-JIT and auto (break-even) evaluation.

pub mod analysis;
pub mod codegen;
pub mod evaluator;
pub mod validate;
pub mod x86;

pub use codegen::{Entry, JitValue};
pub use evaluator::{
    AutoEvaluator, CompiledProgram, Compiler, DEFAULT_FOUR_GROUPS_MIN_CASES, DEFAULT_MODEL_F32,
    DEFAULT_MODEL_I32, DEFAULT_TUNED_MIN_CASES, DEFAULT_TWO_GROUPS_MIN_CASES, JitError,
    JitEvaluator, Tier, X86_MODEL_F32, X86_MODEL_I32,
};
pub use validate::InvalidCode;
