//! The tree-GP backends: expression trees compiled through the linear backends ([`expr`]),
//! and control programs compiled to resumable native step functions ([`control`]). Both
//! agree bit for bit with the engine's reference interpreters (`evojit_engine::tree`).

pub mod control;
pub mod diff;
pub mod expr;

pub use control::{CompiledControl, ControlCompiler};
pub use expr::{TranslateError, TreeJit, machine_for, translate};
