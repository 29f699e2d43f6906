//! evojit's native-code backends, built on Cranelift.
//!
//! * [`linear`]: linear register-machine programs → one SIMD loop per program over all
//!   fitness cases, with the fitness reduction fused in, bit-identical to the interpreter.
//! * [`arena`]: code memory shared by all backends (one module per batch, freed when the
//!   last function compiled into it is dropped).
//! * [`settings`]: Cranelift flags and the host ISA.
//! * [`bench`]: throughput / compile-time / break-even measurements for `evojit bench`.
//!
//! Later backends (tree GP, CTRNN step functions) sit beside `linear` as their own modules.

use std::sync::Arc;

use evojit_engine::evaluator::{BackendKind, Evaluator, Interpreter};

pub mod arena;
pub mod bench;
pub mod diff;
pub mod linear;
pub mod settings;

pub use linear::{AutoEvaluator, CompiledProgram, Compiler, Entry, JitEvaluator, JitValue};
pub use settings::JitSettings;

/// The evaluator for a configured backend (`--backend interp|jit|auto`), for `T = i32` or `f32`.
pub fn evaluator<T: JitValue>(kind: BackendKind) -> Arc<dyn Evaluator<T>> {
    match kind {
        BackendKind::Interp => Arc::new(Interpreter::default()),
        BackendKind::Jit => Arc::new(JitEvaluator::new()),
        BackendKind::Auto => Arc::new(AutoEvaluator::new()),
    }
}
