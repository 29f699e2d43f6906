//! Compiling networks into loaded step functions, and calling them.

use std::sync::Arc;

use cranelift_codegen::Context;
use cranelift_codegen::control::ControlPlane;
use cranelift_codegen::ir::Signature;
use cranelift_frontend::FunctionBuilderContext;
use evojit_engine::neural::{NetParams, NetSpec, NetSpecError};
use rayon::prelude::*;

use super::batch::CtrnnBatch;
use super::codegen;
use crate::arena::{self, CodeBatch, CodeBytes};
use crate::settings::{Isa, IsaError, JitSettings};

/// Why a network could not be compiled.
#[derive(Debug, thiserror::Error)]
pub enum CtrnnJitError {
    #[error(transparent)]
    Isa(#[from] IsaError),
    #[error(transparent)]
    Spec(#[from] NetSpecError),
    #[error("network parameters do not match their shape: {0}")]
    Params(String),
    #[error("code generation failed: {0}")]
    Codegen(String),
    #[error("generated code needs relocations")]
    Relocations,
    /// Boxed: Cranelift's error is large, and every `Result` of the compile path carries it.
    #[error(transparent)]
    Module(Box<cranelift_module::ModuleError>),
}

impl From<cranelift_module::ModuleError> for CtrnnJitError {
    fn from(e: cranelift_module::ModuleError) -> CtrnnJitError {
        CtrnnJitError::Module(Box::new(e))
    }
}

/// Compiles networks for the host. Cheap to share across threads.
pub struct CtrnnCompiler {
    isa: Isa,
    sig: Signature,
    interleave: usize,
}

/// Groups of four trials stepped side by side by default: 16 trials per loop iteration, the
/// thesis' light-finding evaluation count (Table 3), and enough independent sums to hide
/// the latency of each fold.
pub const DEFAULT_INTERLEAVE: usize = 4;

impl CtrnnCompiler {
    /// A compiler with the default code-generation settings (backtracking register
    /// allocation: a network is compiled once and stepped thousands of times).
    pub fn new() -> Result<CtrnnCompiler, CtrnnJitError> {
        let settings = JitSettings { single_pass: false, ..JitSettings::default() };
        CtrnnCompiler::with(&settings, DEFAULT_INTERLEAVE)
    }

    /// A compiler with explicit settings and `interleave` (1..=8) groups per iteration.
    pub fn with(settings: &JitSettings, interleave: usize) -> Result<CtrnnCompiler, CtrnnJitError> {
        assert!((1..=8).contains(&interleave), "interleave {interleave} not in 1..=8");
        let isa: Isa = settings.isa()?;
        let sig = codegen::signature(isa.default_call_conv());
        Ok(CtrnnCompiler { isa, sig, interleave })
    }

    pub fn interleave(&self) -> usize {
        self.interleave
    }

    pub fn compile(&self, net: &NetParams) -> Result<CompiledNet, CtrnnJitError> {
        Ok(self.compile_batch(std::slice::from_ref(net))?.pop().expect("one network"))
    }

    /// Compiles several networks in parallel into one code module (freed with the last).
    pub fn compile_batch(&self, nets: &[NetParams]) -> Result<Vec<CompiledNet>, CtrnnJitError> {
        for p in nets {
            check(p)?;
        }
        let cc = self.isa.default_call_conv();
        let code: Vec<CodeBytes> = nets
            .par_iter()
            .map_init(
                || (Context::new(), FunctionBuilderContext::new()),
                |(ctx, fctx), p| {
                    ctx.clear();
                    codegen::build(
                        &mut ctx.func,
                        fctx,
                        p,
                        self.interleave,
                        cc,
                        self.isa.frontend_config(),
                    );
                    let compiled = ctx
                        .compile(&*self.isa, &mut ControlPlane::default())
                        .map_err(|e| CtrnnJitError::Codegen(format!("{:?}", e.inner)))?;
                    if !compiled.buffer.relocs().is_empty() {
                        return Err(CtrnnJitError::Relocations);
                    }
                    Ok(CodeBytes {
                        bytes: compiled.code_buffer().to_vec(),
                        alignment: compiled.buffer.alignment as u64,
                    })
                },
            )
            .collect::<Result<_, _>>()?;
        let (batch, addrs) = arena::load_batch(&self.isa, &self.sig, &code)?;
        let batch = Arc::new(batch);
        Ok(addrs
            .into_iter()
            .zip(nets)
            .map(|(addr, p)| CompiledNet {
                addr,
                _batch: batch.clone(),
                spec: p.spec,
                interleave: self.interleave,
            })
            .collect())
    }
}

/// Rejects parameters whose vectors do not have the lengths their shape implies (the JIT
/// indexes them without further checks).
fn check(p: &NetParams) -> Result<(), CtrnnJitError> {
    let s = &p.spec;
    s.validate()?;
    let blocks = s.blocks();
    let bad = |what: &str| Err(CtrnnJitError::Params(what.to_string()));
    if p.weights.len() != blocks.len() {
        return bad("number of weight blocks");
    }
    for (b, w) in blocks.iter().zip(&p.weights) {
        if w.len() != s.layer_size(b.target) * s.source_size(b.source) {
            return bad("weight block size");
        }
    }
    let n = s.num_neurons();
    if p.bias.len() != n || p.gain.len() != n || p.rate.len() != n {
        return bad("bias, gain or rate length");
    }
    Ok(())
}

/// A network's step function, loaded and callable.
pub struct CompiledNet {
    addr: usize,
    // Keeps the code mapped; the last `CompiledNet` of a batch frees it.
    _batch: Arc<CodeBatch>,
    spec: NetSpec,
    interleave: usize,
}

impl CompiledNet {
    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }

    /// A zero-state batch of `trials` trials laid out for this function.
    pub fn batch(&self, trials: usize) -> CtrnnBatch {
        CtrnnBatch::new(&self.spec, trials, self.interleave)
    }

    /// Steps every trial of `batch` once: reads its inputs, updates its states, writes its
    /// outputs.
    pub fn step(&self, batch: &mut CtrnnBatch) {
        assert_eq!(batch.spec(), &self.spec, "batch of another network shape");
        assert_eq!(batch.groups() % self.interleave, 0, "batch not laid out for this function");
        let blocks = (batch.groups() / self.interleave) as u64;
        // SAFETY: `addr` is the entry of a finalised function with `codegen::signature`,
        // mapped while `_batch` lives. It reads `blocks × interleave` groups of
        // `num_inputs` vectors and writes as many groups of state and output vectors: the
        // batch's buffers have exactly `groups()` groups of each (checked above).
        let f: extern "C" fn(*mut f32, *const f32, *mut f32, u64) =
            unsafe { std::mem::transmute(self.addr) };
        f(batch.state.as_mut_ptr(), batch.inputs.as_ptr(), batch.outputs.as_mut_ptr(), blocks);
    }
}
