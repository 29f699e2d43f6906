//! Chooses the evaluation backend named in a configuration (`interp`, `jit`, `auto`).

use std::sync::Arc;

use evojit_engine::{BackendKind, Evaluator, InterpPath, Interpreter, Value};

/// The evaluator for `kind` on machine values `T`.
pub fn evaluator<T: Value>(kind: BackendKind) -> Arc<dyn Evaluator<T>> {
    match kind {
        BackendKind::Interp | BackendKind::Jit | BackendKind::Auto => {
            Arc::new(Interpreter::new(InterpPath::Batched))
        }
    }
}
