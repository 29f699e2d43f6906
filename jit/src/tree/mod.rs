//! The tree-GP backends: expression trees compiled through the linear backends ([`expr`]),
//! and control programs compiled to resumable native step functions ([`control`]). Both
//! agree bit for bit with the engine's reference interpreters (`evojit_engine::tree`).

pub mod control;
pub mod diff;
pub mod expr;

pub use control::{CompiledControl, ControlCompiler};
pub use expr::{TranslateError, TreeAuto, TreeJit, machine_for, translate};

use std::sync::Arc;

use evojit_engine::evaluator::BackendKind;
use evojit_engine::tree::{CountingInterpreter, TreeEvaluator};

/// The expression-tree evaluator for a configured backend (`--backend interp|jit|auto`):
/// the reference tree interpreter, [`TreeJit`] or [`TreeAuto`].
pub fn tree_evaluator(kind: BackendKind) -> Arc<dyn TreeEvaluator> {
    match kind {
        BackendKind::Interp => Arc::new(CountingInterpreter::default()),
        BackendKind::Jit => Arc::new(TreeJit::new()),
        BackendKind::Auto => Arc::new(TreeAuto::new()),
    }
}
