//! Compiling networks into loaded step functions, and calling them.

use std::sync::Arc;

use cranelift_codegen::Context;
use cranelift_codegen::ir::Signature;
use cranelift_frontend::FunctionBuilderContext;
use evojit_engine::neural::{NetParams, NetSpec, NetSpecError};
use rayon::prelude::*;

use super::batch::CtrnnBatch;
use super::x86::{self, Shape};
use super::{LANES, codegen};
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

impl From<arena::CompileFailure> for CtrnnJitError {
    fn from(e: arena::CompileFailure) -> CtrnnJitError {
        match e {
            arena::CompileFailure::Codegen(s) => CtrnnJitError::Codegen(s),
            arena::CompileFailure::Relocations => CtrnnJitError::Relocations,
        }
    }
}

impl From<cranelift_module::ModuleError> for CtrnnJitError {
    fn from(e: cranelift_module::ModuleError) -> CtrnnJitError {
        CtrnnJitError::Module(Box::new(e))
    }
}

/// Which code generator a [`CtrnnCompiler`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CtrnnBackend {
    /// Cranelift IR, f32x4 vectors: every host Cranelift supports.
    Cranelift,
    /// AVX2 code emitted directly ([`super::x86`]), 256-bit vectors: x86-64 hosts with
    /// AVX2, when [`JitSettings::x86`] allows it.
    Avx2,
}

/// Compiles networks for the host. Cheap to share across threads.
pub struct CtrnnCompiler {
    isa: Isa,
    sig: Signature,
    interleave: usize,
    backend: CtrnnBackend,
}

/// Groups of four trials stepped side by side by default: 16 trials per loop iteration, the
/// thesis' light-finding evaluation count (Table 3), and enough independent sums to hide
/// the latency of each fold.
pub const DEFAULT_INTERLEAVE: usize = 4;

/// Trial-steps from which compiling with the AVX2 backend pays: its compile time divided by
/// the time it saves per trial-step against the reference, measured for 3 to 30 neurons in
/// `benches/ctrnn.rs` (`docs/ctrnn.md` has the figures), rounded up with a margin. Compiling
/// costs as much as some tens to hundreds of reference trial-steps, whatever the size (both
/// grow with the number of weights).
pub const BREAK_EVEN_AVX2: u64 = 1_000;

/// The same for Cranelift code, whose compile time (backtracking register allocation) is
/// hundreds of times the AVX2 emitter's: tens of thousands of trial-steps and more.
pub const BREAK_EVEN_CRANELIFT: u64 = 200_000;

impl CtrnnCompiler {
    /// A compiler with the default code-generation settings (backtracking register
    /// allocation: a network is compiled once and stepped thousands of times).
    pub fn new() -> Result<CtrnnCompiler, CtrnnJitError> {
        let settings = JitSettings { single_pass: false, ..JitSettings::default() };
        CtrnnCompiler::with(&settings, DEFAULT_INTERLEAVE)
    }

    /// A compiler with explicit settings and `interleave` (1..=8) groups of four trials per
    /// iteration. With [`JitSettings::x86`] on an AVX2 host it emits AVX2 code, whose
    /// iteration is 8 trials (one ymm vector per value) for `interleave` ≤ 2 and 16 (two)
    /// otherwise; else Cranelift code.
    pub fn with(settings: &JitSettings, interleave: usize) -> Result<CtrnnCompiler, CtrnnJitError> {
        assert!((1..=8).contains(&interleave), "interleave {interleave} not in 1..=8");
        let isa: Isa = settings.isa()?;
        let sig = codegen::signature(isa.default_call_conv());
        let backend = if settings.x86 && x86::host_supported() {
            CtrnnBackend::Avx2
        } else {
            CtrnnBackend::Cranelift
        };
        Ok(CtrnnCompiler { isa, sig, interleave, backend })
    }

    pub fn interleave(&self) -> usize {
        self.interleave
    }

    pub fn backend(&self) -> CtrnnBackend {
        self.backend
    }

    /// Whether compiling a network pays for `trial_steps` steps of its trials (trials ×
    /// steps) compared with the nalgebra reference: whether they reach the backend's
    /// break-even ([`BREAK_EVEN_AVX2`], [`BREAK_EVEN_CRANELIFT`]). `auto` backends use this to
    /// run short or few trials on the reference.
    pub fn pays(&self, trial_steps: u64) -> bool {
        trial_steps
            >= match self.backend {
                CtrnnBackend::Avx2 => BREAK_EVEN_AVX2,
                CtrnnBackend::Cranelift => BREAK_EVEN_CRANELIFT,
            }
    }

    fn shape(&self) -> Shape {
        Shape { g: if self.interleave <= 2 { 1 } else { 2 } }
    }

    pub fn compile(&self, net: &NetParams) -> Result<CompiledNet, CtrnnJitError> {
        Ok(self.compile_batch(std::slice::from_ref(net))?.pop().expect("one network"))
    }

    /// Compiles several networks in parallel into one code module (freed with the last).
    pub fn compile_batch(&self, nets: &[NetParams]) -> Result<Vec<CompiledNet>, CtrnnJitError> {
        for p in nets {
            check(p)?;
        }
        let code = match self.backend {
            CtrnnBackend::Cranelift => self.cranelift(nets)?,
            CtrnnBackend::Avx2 => nets.par_iter().map(|p| x86::emit(p, self.shape())).collect(),
        };
        let (batch, addrs) = arena::load_batch(&self.isa, &self.sig, &code)?;
        let batch = Arc::new(batch);
        let (lanes, interleave) = match self.backend {
            CtrnnBackend::Cranelift => (LANES, self.interleave),
            CtrnnBackend::Avx2 => (self.shape().lanes(), 1),
        };
        Ok(addrs
            .into_iter()
            .zip(nets)
            .map(|(addr, p)| CompiledNet {
                addr,
                _batch: batch.clone(),
                spec: p.spec,
                backend: self.backend,
                lanes,
                interleave,
            })
            .collect())
    }

    fn cranelift(&self, nets: &[NetParams]) -> Result<Vec<CodeBytes>, CtrnnJitError> {
        let cc = self.isa.default_call_conv();
        nets.par_iter()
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
                    arena::compile(ctx, &*self.isa).map_err(CtrnnJitError::from)
                },
            )
            .collect()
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
    backend: CtrnnBackend,
    /// The batch layout the code reads: trials per group, groups per iteration.
    lanes: usize,
    interleave: usize,
}

impl CompiledNet {
    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }

    pub fn backend(&self) -> CtrnnBackend {
        self.backend
    }

    /// A zero-state batch of `trials` trials laid out for this function.
    pub fn batch(&self, trials: usize) -> CtrnnBatch {
        let scratch = self.backend == CtrnnBackend::Avx2;
        CtrnnBatch::with_lanes(&self.spec, trials, self.lanes, self.interleave, scratch)
    }

    /// Steps every trial of `batch` once: reads its inputs, updates its states, writes its
    /// outputs.
    pub fn step(&self, batch: &mut CtrnnBatch) {
        assert_eq!(batch.spec(), &self.spec, "batch of another network shape");
        assert_eq!(batch.lanes(), self.lanes, "batch not laid out for this function");
        assert_eq!(batch.groups() % self.interleave, 0, "batch not laid out for this function");
        let blocks = (batch.groups() / self.interleave) as u64;
        let (state, inputs, outputs) =
            (batch.state.as_mut_ptr(), batch.inputs.as_ptr(), batch.outputs.as_mut_ptr());
        match self.backend {
            CtrnnBackend::Cranelift => {
                // SAFETY: `addr` is the entry of a finalised function with
                // `codegen::signature`, mapped while `_batch` lives. It reads `blocks ×
                // interleave` groups of `num_inputs` vectors and writes as many groups of
                // state and output vectors: the batch's buffers have exactly `groups()` groups
                // of each (checked above).
                let f: extern "C" fn(*mut f32, *const f32, *mut f32, u64) =
                    unsafe { std::mem::transmute(self.addr) };
                f(state, inputs, outputs, blocks);
            }
            CtrnnBackend::Avx2 => {
                let sources = self.spec.num_inputs + self.spec.num_neurons();
                assert_eq!(batch.scratch.len(), self.lanes * sources, "scratch size");
                // SAFETY: `addr` is the entry of `x86::emit`'s code (the host has AVX2: the
                // compiler checked), mapped while `_batch` lives, with the System V signature
                // below. It reads and writes `blocks` groups of `lanes` trials of the three
                // buffers (which have exactly `groups()` of them) and one group's source
                // values in `scratch` (its size checked above).
                let f: extern "C" fn(*mut f32, *const f32, *mut f32, u64, *mut f32) =
                    unsafe { std::mem::transmute(self.addr) };
                f(state, inputs, outputs, blocks, batch.scratch.as_mut_ptr());
            }
        }
    }
}
