//! Code memory: one `JITModule` per compiled batch, freed when the last function in it dies.
//!
//! A `JITModule` that is simply dropped leaks its executable memory (by design in Cranelift,
//! since function pointers may outlive it). GP compiles a new batch every generation, so we
//! reference-count each batch: every compiled function holds an `Arc<CodeBatch>`, and when
//! the last one goes the module's memory is returned with `free_memory`. Backends for other
//! program representations (tree GP, CTRNN) use the same arena.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use cranelift_codegen::ir::Signature;
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{Module, ModuleError};

use crate::settings::Isa;

static LIVE_BATCHES: AtomicUsize = AtomicUsize::new(0);

/// Number of batches whose code memory is currently mapped (for leak tests and statistics).
pub fn live_batches() -> usize {
    LIVE_BATCHES.load(Ordering::Relaxed)
}

/// The executable memory of one batch.
pub struct CodeBatch {
    // `JITModule` is `Send` but not `Sync`; the mutex makes the batch shareable. It is only
    // touched again on drop.
    module: Mutex<Option<JITModule>>,
}

impl Drop for CodeBatch {
    fn drop(&mut self) {
        if let Some(module) =
            self.module.get_mut().map(Option::take).unwrap_or_else(|e| e.into_inner().take())
        {
            // SAFETY: this runs when the last `Arc<CodeBatch>` is dropped, and every function
            // pointer into the module is stored next to such an `Arc`, so none can be called
            // any more.
            unsafe { module.free_memory() };
        }
        LIVE_BATCHES.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Machine code of one function, compiled without relocations (position independent).
pub struct CodeBytes {
    pub bytes: Vec<u8>,
    pub alignment: u64,
}

/// Copies already-compiled functions into a fresh module and makes them executable.
/// Returns the batch and one entry address per function, in order.
pub fn load_batch(
    isa: &Isa,
    sig: &Signature,
    code: &[CodeBytes],
) -> Result<(CodeBatch, Vec<usize>), ModuleError> {
    let builder = JITBuilder::with_isa(isa.clone(), cranelift_module::default_libcall_names());
    let mut module = JITModule::new(builder);
    LIVE_BATCHES.fetch_add(1, Ordering::Relaxed);
    let mut ids = Vec::with_capacity(code.len());
    let result = (|| {
        for c in code {
            let id = module.declare_anonymous_function(sig)?;
            module.define_function_bytes(id, c.alignment, &c.bytes, &[])?;
            ids.push(id);
        }
        module.finalize_definitions()
    })();
    let addrs = ids.iter().map(|&id| module.get_finalized_function(id) as usize).collect();
    let batch = CodeBatch { module: Mutex::new(Some(module)) };
    result.map(|()| (batch, addrs))
}
