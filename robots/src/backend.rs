//! Chooses the evaluation backend named in a configuration (`interp`, `jit`, `auto`).
//!
//! The one place where experiments meet the native-code backends: everything else talks to
//! the engine's `Evaluator` trait.

use std::sync::Arc;

use evojit_engine::tree::TreeEvaluator;
use evojit_engine::{BackendKind, Evaluator};

/// Machine values every backend supports (i32 and f32).
pub use evojit_jit::JitValue as MachineValue;

/// The evaluator for `kind` on machine values `T`.
pub fn evaluator<T: MachineValue>(kind: BackendKind) -> Arc<dyn Evaluator<T>> {
    evojit_jit::evaluator::<T>(kind)
}

/// The expression-tree evaluator for `kind` (tree symbolic regression).
pub fn tree_evaluator(kind: BackendKind) -> Arc<dyn TreeEvaluator> {
    evojit_jit::tree::tree_evaluator(kind)
}
