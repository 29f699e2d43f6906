//! Cranelift settings and the host ISA, shared by every backend of this crate.
//!
//! The defaults are the measured best for GP workloads, where a generation compiles hundreds
//! of short-lived functions: compile time matters as much as code quality (see `bench`).

use std::sync::Arc;

use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};

/// Code-generation knobs. `Default` is what the evaluators use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JitSettings {
    /// Cranelift `opt_level = speed` (egraph optimisations) instead of `none`.
    pub opt_speed: bool,
    /// Cranelift `regalloc_algorithm = single_pass` instead of `backtracking`: much faster
    /// compilation, at the price of more spills.
    pub single_pass: bool,
    /// Run the IR verifier (on in debug builds, so tests catch malformed IR).
    pub verifier: bool,
    /// Independent groups of 4 cases interleaved per loop iteration in Cranelift code (1-4):
    /// hides the latency of dependent vector instructions.
    pub groups: usize,
    /// Load an input vector from memory at every use instead of keeping it in a register for
    /// the whole iteration: trades (cheap, L1-resident) loads for register pressure.
    pub reload_inputs: bool,
    /// Materialise splatted constants at every use instead of once per iteration (same trade).
    pub rematerialize_constants: bool,
    /// Compile with the x86 tier (`linear::x86`) whenever it supports the program
    /// and the host, and with Cranelift otherwise.
    pub x86: bool,
    /// Interleaved groups of vectors in x86-tier code (1-4). One group compiles fastest
    /// (small case counts); more hide latency (see [`JitSettings::interleaved`]).
    pub x86_groups: usize,
    /// 256-bit (ymm, 8 cases per vector) rather than 128-bit (xmm, 4 cases) vectors in
    /// x86-tier code: the same code size and compile time for twice the cases per
    /// instruction (`cargo run --release -p evojit-jit --example x86_groups`).
    pub x86_wide: bool,
    /// Let x86-tier code use vector registers 16..31 (EVEX encodings) where the host has
    /// AVX-512VL: then up to 29 writable registers across all groups get a register each
    /// (4 groups of the default machines) instead of being allocated and spilled.
    pub x86_evex: bool,
}

impl Default for JitSettings {
    fn default() -> Self {
        JitSettings {
            opt_speed: false,
            single_pass: true,
            verifier: cfg!(debug_assertions),
            groups: 2,
            reload_inputs: false,
            rematerialize_constants: false,
            x86: true,
            x86_groups: 1,
            x86_wide: true,
            x86_evex: true,
        }
    }
}

/// Why the host cannot be targeted.
#[derive(Debug, thiserror::Error)]
pub enum IsaError {
    #[error("cranelift does not support this host: {0}")]
    Host(String),
    #[error("cranelift setting rejected: {0}")]
    Setting(String),
}

impl JitSettings {
    /// The setting for very large case counts, where run time dominates compile time:
    /// backtracking register allocation and 4 interleaved groups (faster code, slower
    /// compilation; measurements in `docs/performance.md`).
    pub fn tuned() -> JitSettings {
        JitSettings { single_pass: false, groups: 4, x86_groups: 4, ..JitSettings::default() }
    }

    /// The settings for larger case counts: x86-tier code with `groups` interleaved
    /// groups of vectors, which run faster per case for a longer compile
    /// (`cargo run --release -p evojit-jit --example x86_groups`; figures in
    /// `docs/performance.md`).
    pub fn interleaved(groups: usize) -> JitSettings {
        JitSettings { x86_groups: groups, ..JitSettings::default() }
    }

    /// The host ISA with these settings (native CPU features: SSE4.1 is needed for `pmulld`).
    pub fn isa(&self) -> Result<OwnedTargetIsa, IsaError> {
        let mut flags = settings::builder();
        let set = |f: &mut settings::Builder, k: &str, v: &str| {
            f.set(k, v).map_err(|e| IsaError::Setting(format!("{k}={v}: {e}")))
        };
        set(&mut flags, "opt_level", if self.opt_speed { "speed" } else { "none" })?;
        set(
            &mut flags,
            "regalloc_algorithm",
            if self.single_pass { "single_pass" } else { "backtracking" },
        )?;
        set(&mut flags, "enable_verifier", if self.verifier { "true" } else { "false" })?;
        // Nothing unwinds through generated code (the only calls are to non-panicking
        // `extern "C"` functions), so skip building unwind tables.
        set(&mut flags, "unwind_info", "false")?;
        // Code is copied byte-for-byte into a JIT module: nothing may need relocation.
        set(&mut flags, "is_pic", "false")?;
        let builder = cranelift_native::builder().map_err(|e| IsaError::Host(e.to_string()))?;
        let isa = builder
            .finish(settings::Flags::new(flags))
            .map_err(|e| IsaError::Host(e.to_string()))?;
        Ok(isa)
    }
}

/// Shared handle type of an ISA.
pub type Isa = Arc<dyn cranelift_codegen::isa::TargetIsa>;
