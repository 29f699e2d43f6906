//! Code memory: one `JITModule` per compiled batch, freed when the last function in it dies.
//!
//! A `JITModule` that is simply dropped leaks its executable memory (by design in Cranelift,
//! since function pointers may outlive it). GP compiles a new batch every generation, so we
//! reference-count each batch: every compiled function holds an `Arc<CodeBatch>`, and when
//! the last one goes the module's memory is returned with `free_memory` (on x86-64 into the
//! pool of [`crate::recycle`], so that the next batch reuses its pages). Backends for other
//! program representations (tree GP, CTRNN) use the same arena.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use cranelift_codegen::Context;
use cranelift_codegen::control::ControlPlane;
use cranelift_codegen::ir::Signature;
use cranelift_codegen::isa::TargetIsa;
use cranelift_jit::{ArenaMemoryProvider, JITBuilder, JITMemoryProvider, JITModule};
use cranelift_module::{Module, ModuleError};

use crate::recycle::RecyclingProvider;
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

/// Why [`compile`] produced no [`CodeBytes`]; each compiler maps it into its own error type.
#[derive(Debug)]
pub enum CompileFailure {
    /// Cranelift's error (its inner codegen error, `{:?}`-formatted).
    Codegen(String),
    /// The code needs relocations: [`CodeBytes`] must be position independent.
    Relocations,
}

/// Compiles the function in `ctx` for `isa` into position-independent bytes.
pub fn compile(ctx: &mut Context, isa: &dyn TargetIsa) -> Result<CodeBytes, CompileFailure> {
    let compiled = ctx
        .compile(isa, &mut ControlPlane::default())
        .map_err(|e| CompileFailure::Codegen(format!("{:?}", e.inner)))?;
    if !compiled.buffer.relocs().is_empty() {
        return Err(CompileFailure::Relocations);
    }
    Ok(CodeBytes {
        bytes: compiled.code_buffer().to_vec(),
        alignment: compiled.buffer.alignment as u64,
    })
}

/// Copies already-compiled functions into a fresh module and makes them executable.
/// Returns the batch and one entry address per function, in order.
///
/// The functions are laid out in one blob, defined as a single module function: one
/// allocation per batch, and no `mprotect` with [`crate::recycle`]'s dual views. (Defining
/// them one by one costs three system calls per function with cranelift-jit's default
/// provider: more than the x86 tier needs to compile a function.) This works
/// because the code is position independent, which also lets it run from another address
/// than the one the module wrote it at.
// Cranelift's `ModuleError` is large; boxing it here would change the signature every backend
// calls, for an error that only occurs when mapping code memory fails.
#[allow(clippy::result_large_err)]
pub fn load_batch(
    isa: &Isa,
    sig: &Signature,
    code: &[CodeBytes],
) -> Result<(CodeBatch, Vec<usize>), ModuleError> {
    thread_local! {
        // Reused from batch to batch: a fresh blob of a few hundred KiB is fresh pages (and page
        // faults) every time, since the allocator returns large blocks to the system.
        static BLOB: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    BLOB.with_borrow_mut(|blob| load_blob(isa, sig, code, blob))
}

#[allow(clippy::result_large_err)]
fn load_blob(
    isa: &Isa,
    sig: &Signature,
    code: &[CodeBytes],
    blob: &mut Vec<u8>,
) -> Result<(CodeBatch, Vec<usize>), ModuleError> {
    let align = code.iter().map(|c| c.alignment.max(1)).max().unwrap_or(16) as usize;
    blob.clear();
    blob.reserve(code.iter().map(|c| c.bytes.len() + align).sum());
    let mut offsets = Vec::with_capacity(code.len());
    for c in code {
        let a = c.alignment.max(1) as usize;
        // int3 between functions: never executed.
        blob.resize(blob.len().next_multiple_of(a), 0xCC);
        offsets.push(blob.len());
        blob.extend_from_slice(&c.bytes);
    }
    if blob.is_empty() {
        blob.push(0xCC);
    }
    let mut builder = JITBuilder::with_isa(isa.clone(), cranelift_module::default_libcall_names());
    let reserve = blob.len().next_multiple_of(4096) + 4096;
    let error = |e: &dyn std::fmt::Display| {
        ModuleError::Backend(anyhow::anyhow!("reserving {reserve} bytes of code memory: {e}"))
    };
    // Where the code runs relative to where the module wrote it (dual-view mappings).
    let mut exec_offset = 0;
    let provider: Box<dyn JITMemoryProvider + Send> = if cfg!(target_arch = "x86_64") {
        let p = RecyclingProvider::new(reserve).map_err(|e| error(&e))?;
        exec_offset = p.exec_offset();
        Box::new(p)
    } else {
        Box::new(ArenaMemoryProvider::new_with_size(reserve).map_err(|e| error(&e))?)
    };
    builder.memory_provider(provider);
    let mut module = JITModule::new(builder);
    LIVE_BATCHES.fetch_add(1, Ordering::Relaxed);
    let result = (|| {
        let id = module.declare_anonymous_function(sig)?;
        module.define_function_bytes(id, align as u64, blob, &[])?;
        module.finalize_definitions()?;
        Ok(module.get_finalized_function(id) as usize)
    })();
    let batch = CodeBatch { module: Mutex::new(Some(module)) };
    let base = |written: usize| written.wrapping_add_signed(exec_offset);
    result.map(|w| (batch, offsets.into_iter().map(|o| base(w) + o).collect()))
}
