//! evojit's native-code backends: Cranelift, plus a x86 tier for the common case.
//!
//! * [`linear`]: linear register-machine programs → one SIMD loop per program over all
//!   fitness cases, with the fitness reduction fused in, bit-identical to the interpreter.
//!   Two code generators produce the same function: [`linear::x86`] (one pass, x86-64
//!   AVX2, the vector operations) and [`linear::codegen`] (Cranelift IR, every operation).
//! * [`arena`]: code memory shared by all backends (one module per batch, freed when the
//!   last function compiled into it is dropped); [`recycle`]: the pool of code mappings
//!   that freed batches hand on to new ones.
//! * [`settings`]: code-generation settings and the host ISA.
//! * [`workload`]: synthetic workloads (effective programs, random cases) for the
//!   benches, tests and `evojit bench`, whose measurements live with the command.
//!
//! Later backends (tree GP, CTRNN step functions) sit beside `linear` as their own modules.
//!
//! ## Design in brief
//!
//! * Only effective instructions are compiled; registers that do not depend on an input are
//!   constant-folded with the engine's own `Value::apply` (bit-exact by construction).
//! * One function per program loops over all cases, `groups` vectors of cases per iteration:
//!   i32x4 / f32x4 in Cranelift code, 8-lane ymm in the x86 tier (Cranelift's x86 backend
//!   has no 256-bit vectors; the x86 tier is our own encoder, and on AVX-512VL hosts
//!   also uses ymm16..31). The remainder runs through the same code on a zero-padded block
//!   (so the tail is still JIT code).
//! * Two entries: predict (writes every output column) and fused fitness (adds |f−y|, (f−y)²
//!   or f, f², f·y in f64 into the 16 interleaved lanes of the engine's reduction order;
//!   `fitness::finish` then gives scores bit-identical to the interpreter's).
//! * A batch compiles in parallel (rayon) into relocation-free bytes (libm calls go through a
//!   pointer table in the argument block), laid out in one blob in one `JITModule` per
//!   batch, freed when its last program is dropped.
//!
//! ## Performance
//!
//! Measured figures (compile µs, GPops/s, break-even case counts, per machine and date) and
//! the commands that measure them are in `docs/performance.md`; the fitted break-even models
//! ([`linear::evaluator::X86_MODEL_F32`] and the others) point there for their data.

use std::sync::Arc;

use evojit_engine::evaluator::{BackendKind, Evaluator, Interpreter};

pub mod arena;
pub mod ctrnn;
pub mod diff;
pub mod linear;
pub mod recycle;
pub mod settings;
pub mod tree;
pub mod workload;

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
