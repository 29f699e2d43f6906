//! Batch compilation and the [`Evaluator`] implementations of the linear backend.
//!
//! A batch (a generation's new programs) is compiled in parallel: each rayon worker builds IR
//! and runs `Context::compile` into a byte buffer with its own `Context`; the bytes (which have
//! no relocations, see `codegen`) are then copied into one `JITModule`, finalised once.

use std::collections::HashMap;
use std::mem::MaybeUninit;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use cranelift_codegen::Context;
use cranelift_codegen::ir::Signature;
use cranelift_frontend::FunctionBuilderContext;
use evojit_engine::cases::Cases;
use evojit_engine::evaluator::{EvalStats, Evaluator};
use evojit_engine::fitness::{self, FitnessSpec, LANES, LaneSums, Score, TargetStats, Terms};
use evojit_engine::interp::Prepared;
use evojit_engine::isa::{Instr, MAX_REGISTERS};
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_engine::program::Program;
use rayon::prelude::*;

use super::codegen::{self, Args, Entry, JitValue, WIDTH};
use super::validate::{self, InvalidCode};
use crate::arena::{self, CodeBatch, CodeBytes};
use crate::settings::{Isa, IsaError, JitSettings};

/// Why a batch could not be compiled. For valid programs only the first three, which are
/// never expected (evaluators fall back to the interpreter); [`JitError::Invalid`] when the
/// input fails validation.
#[derive(Debug, thiserror::Error)]
pub enum JitError {
    #[error("code generation failed: {0}")]
    Codegen(String),
    #[error("generated code needs relocations")]
    Relocations,
    /// Boxed: Cranelift's error is large, and every `Result` of the batch path carries it.
    #[error(transparent)]
    Module(Box<cranelift_module::ModuleError>),
    #[error(transparent)]
    Invalid(#[from] InvalidCode),
}

impl From<arena::CompileFailure> for JitError {
    fn from(e: arena::CompileFailure) -> JitError {
        match e {
            arena::CompileFailure::Codegen(s) => JitError::Codegen(s),
            arena::CompileFailure::Relocations => JitError::Relocations,
        }
    }
}

impl From<cranelift_module::ModuleError> for JitError {
    fn from(e: cranelift_module::ModuleError) -> JitError {
        JitError::Module(Box::new(e))
    }
}

/// Compiles linear programs for the host.
pub struct Compiler {
    isa: Isa,
    settings: JitSettings,
    sig: Signature,
}

impl Compiler {
    pub fn new(settings: JitSettings) -> Result<Compiler, IsaError> {
        let isa = settings.isa()?;
        let sig = codegen::signature(isa.default_call_conv());
        Ok(Compiler { isa, settings, sig })
    }

    pub fn settings(&self) -> &JitSettings {
        &self.settings
    }

    /// Compiles effective instruction sequences into one batch. The machine, every
    /// instruction (against the machine) and the settings are validated first
    /// ([`super::validate`]), so that no code is generated that would access memory outside
    /// its frame or the caller's columns: invalid input is [`JitError::Invalid`].
    pub fn compile_batch<T: JitValue>(
        &self,
        machine: &MachineSpec,
        codes: &[&[Instr]],
        entry: Entry,
    ) -> Result<Vec<CompiledProgram<T>>, JitError> {
        validate::check_settings(&self.settings)?;
        validate::check_codes(codes, machine, T::KIND)?;
        let cc = self.isa.default_call_conv();
        let x86 = self.settings.x86 && super::x86::host_supported();
        let bytes: Vec<(CodeBytes, (usize, bool))> = codes
            .par_iter()
            .map_init(
                // Cranelift contexts are only built by workers that meet a program the x86
                // tier does not take.
                || None,
                |contexts: &mut Option<(Context, FunctionBuilderContext)>, code| {
                    if x86
                        && let Some(b) = super::x86::compile_unchecked::<T>(
                            code,
                            machine,
                            entry,
                            self.settings.x86_groups,
                            self.settings.x86_wide,
                            self.settings.x86_evex,
                        )
                    {
                        let s = &self.settings;
                        let (g, w) = (s.x86_groups, s.x86_wide);
                        let masked =
                            super::x86::masked_tail(g, w) && matches!(entry, Entry::Fused(_));
                        return Ok((b, (super::x86::block(g, w), masked)));
                    }
                    let (ctx, fctx) = contexts
                        .get_or_insert_with(|| (Context::new(), FunctionBuilderContext::new()));
                    ctx.clear();
                    codegen::build_unchecked::<T>(
                        &mut ctx.func,
                        fctx,
                        code,
                        machine,
                        entry,
                        &self.settings,
                        cc,
                        self.isa.frontend_config(),
                    );
                    let block = (WIDTH * self.settings.groups, false);
                    arena::compile(ctx, &*self.isa).map(|b| (b, block)).map_err(JitError::from)
                },
            )
            .collect::<Result<_, _>>()?;
        let (bytes, blocks): (Vec<CodeBytes>, Vec<(usize, bool)>) = bytes.into_iter().unzip();
        let (batch, addrs) = arena::load_batch(&self.isa, &self.sig, &bytes)?;
        let batch = Arc::new(batch);
        Ok(addrs
            .into_iter()
            .zip(codes)
            .zip(blocks)
            .map(|((addr, code), (block, masked_tail))| CompiledProgram {
                addr,
                _batch: batch.clone(),
                block,
                masked_tail,
                n_inputs: machine.inputs.len(),
                n_outputs: machine.outputs.len(),
                entry,
                eff_len: code.len(),
                _t: std::marker::PhantomData,
            })
            .collect())
    }
}

/// One compiled program. Keeps its batch's code memory alive.
pub struct CompiledProgram<T> {
    addr: usize,
    _batch: Arc<CodeBatch>,
    /// Cases per loop iteration (see `x86::block`): at most 16 (the reduction lanes) unless
    /// `masked_tail`, at most [`TAIL`].
    block: usize,
    /// The code takes any case count and masks a partial last block (`x86::masked_tail`).
    masked_tail: bool,
    n_inputs: usize,
    n_outputs: usize,
    entry: Entry,
    eff_len: usize,
    _t: std::marker::PhantomData<fn() -> T>,
}

impl<T: JitValue> CompiledProgram<T> {
    pub fn entry(&self) -> Entry {
        self.entry
    }

    /// Number of effective instructions compiled.
    pub fn effective_len(&self) -> usize {
        self.eff_len
    }

    fn block(&self) -> usize {
        self.block
    }

    /// # Safety
    /// `args` must describe columns of at least `args.n` values for every input (and output
    /// or target, per entry kind) of the machine the program was compiled for.
    unsafe fn call(&self, args: &Args) {
        // SAFETY: `addr` is the entry of a finalised function with this signature, alive
        // while `_batch` is.
        let f: extern "C" fn(*const Args) = unsafe { std::mem::transmute(self.addr) };
        f(args);
    }

    fn check(&self, cases: &Cases<T>) {
        assert!(
            cases.inputs.len() >= self.n_inputs
                && cases.inputs.iter().all(|c| c.len() == cases.len()),
            "cases have {} input columns, the machine reads {}",
            cases.inputs.len(),
            self.n_inputs
        );
    }

    /// Pointers to the first `n_inputs` columns, on the stack.
    fn column_ptrs(&self, cols: &[Vec<T>]) -> [*const u8; MAX_REGISTERS] {
        let mut ptrs = [std::ptr::null(); MAX_REGISTERS];
        for (p, c) in ptrs.iter_mut().zip(&cols[..self.n_inputs]) {
            *p = c.as_ptr().cast();
        }
        ptrs
    }

    /// The fused reduction of output 0 against the target (a `Fused` program).
    pub fn sums(&self, cases: &Cases<T>) -> LaneSums {
        let Entry::Fused(terms) = self.entry else {
            panic!("sums() needs a program compiled with Entry::Fused");
        };
        self.check(cases);
        assert_eq!(cases.target.len(), cases.len(), "fitness needs a target column");
        let n = cases.len();
        let main = n - n % self.block();
        let fns = codegen::fn_table();
        // The code accumulates straight into the result (`[term][lane]`, contiguous).
        let mut sums = LaneSums::new(terms);
        let acc: *mut f64 = sums.sums.as_mut_ptr().cast();
        if main > 0 {
            let cols = self.column_ptrs(&cases.inputs);
            let args = Args {
                inputs: cols.as_ptr(),
                outputs: std::ptr::null(),
                target: cases.target.as_ptr().cast(),
                sums: acc,
                n: main,
                lane_base: 0,
                fns: fns.as_ptr(),
            };
            // SAFETY: every column has `n >= main` values (checked above).
            unsafe { self.call(&args) };
        }
        if main < n && self.masked_tail {
            // The tail as one partial block, zero-padded to a whole one, on the real sums: the
            // code adds +0.0 for the padding (see `x86::masked_tail`).
            let mut slot = MaybeUninit::uninit();
            let tail =
                Tail::fill(&mut slot, &cases.inputs[..self.n_inputs], Some(&cases.target), main);
            let cols = tail.ptrs();
            let args = Args {
                inputs: cols.as_ptr(),
                outputs: std::ptr::null(),
                target: tail.target.as_ptr().cast(),
                sums: acc,
                n: n - main,
                lane_base: main % LANES,
                fns: fns.as_ptr(),
            };
            // SAFETY: padded columns hold a whole block.
            unsafe { self.call(&args) };
        }
        if main < n && !self.masked_tail {
            // The tail runs through the same code on a zero-padded block; each padded case
            // lands in its own lane of a scratch buffer (a block is at most 16 cases), and only
            // the real cases' lanes are added, in case order. A lane that received one term
            // from zero holds `0.0 + t`, which adds exactly like `t` because lane sums are
            // never -0.0.
            debug_assert!(self.block() <= LANES, "the padded tail needs a lane per case");
            let mut slot = MaybeUninit::uninit();
            let tail =
                Tail::fill(&mut slot, &cases.inputs[..self.n_inputs], Some(&cases.target), main);
            let cols = tail.ptrs();
            let mut scratch = [0.0f64; 3 * LANES];
            let args = Args {
                inputs: cols.as_ptr(),
                outputs: std::ptr::null(),
                target: tail.target.as_ptr().cast(),
                sums: scratch.as_mut_ptr(),
                n: self.block(),
                lane_base: main % LANES,
                fns: fns.as_ptr(),
            };
            // SAFETY: padded columns hold exactly one block.
            unsafe { self.call(&args) };
            for case in main..n {
                let lane = case % LANES;
                for (t, lanes) in sums.lanes_mut().iter_mut().enumerate() {
                    lanes[lane] += scratch[t * LANES + lane];
                }
            }
        }
        sums
    }

    /// Every output on every case, `result[output][case]` (a `Predict` program).
    pub fn predict(&self, cases: &Cases<T>) -> Vec<Vec<T>> {
        assert_eq!(
            self.entry,
            Entry::Predict,
            "predict() needs a program compiled with Entry::Predict"
        );
        self.check(cases);
        let n = cases.len();
        let main = n - n % self.block();
        let fns = codegen::fn_table();
        let mut out = vec![vec![T::default(); n]; self.n_outputs];
        if main > 0 {
            let cols = self.column_ptrs(&cases.inputs);
            let outs: Vec<*mut u8> = out.iter_mut().map(|c| c.as_mut_ptr().cast()).collect();
            let args = Args {
                inputs: cols.as_ptr(),
                outputs: outs.as_ptr(),
                target: std::ptr::null(),
                sums: std::ptr::null_mut(),
                n: main,
                lane_base: 0,
                fns: fns.as_ptr(),
            };
            // SAFETY: all columns have `n >= main` values.
            unsafe { self.call(&args) };
        }
        if main < n {
            let mut slot = MaybeUninit::uninit();
            let padded = Tail::fill(&mut slot, &cases.inputs[..self.n_inputs], None, main);
            let cols = padded.ptrs();
            let mut tail = vec![vec![T::default(); self.block()]; self.n_outputs];
            let outs: Vec<*mut u8> = tail.iter_mut().map(|c| c.as_mut_ptr().cast()).collect();
            let args = Args {
                inputs: cols.as_ptr(),
                outputs: outs.as_ptr(),
                target: std::ptr::null(),
                sums: std::ptr::null_mut(),
                n: self.block(),
                lane_base: 0,
                fns: fns.as_ptr(),
            };
            // SAFETY: padded columns hold exactly one block.
            unsafe { self.call(&args) };
            for (o, t) in out.iter_mut().zip(&tail) {
                o[main..].copy_from_slice(&t[..n - main]);
            }
        }
        out
    }
}

/// The largest block (`x86::block`: 4 groups of 8 cases).
const TAIL: usize = 32;

/// The cases from `start` on (fewer than one block) copied into zero-padded blocks on the
/// stack: a block is at most [`TAIL`] cases and a machine has at most [`MAX_REGISTERS`]
/// columns. Scoring a small case set calls the code once or twice, so the tail must not cost
/// an allocation per column.
#[repr(C, align(32))]
struct Tail<T> {
    /// Only the first `n_cols` rows are written: zeroing all 32 (4 KiB) cost about as much
    /// as a small case set's whole call.
    cols: [MaybeUninit<[T; TAIL]>; MAX_REGISTERS],
    target: [T; TAIL],
    n_cols: usize,
}

impl<T: JitValue> Tail<T> {
    /// Fills `slot` in place and returns it: returned by value, this 4 KiB struct was copied
    /// on every call (a third of a small case set's call time).
    #[inline(always)]
    fn fill<'s>(
        slot: &'s mut MaybeUninit<Tail<T>>,
        cols: &[Vec<T>],
        target: Option<&Vec<T>>,
        start: usize,
    ) -> &'s Tail<T> {
        let p = slot.as_mut_ptr();
        // SAFETY: `p` points to writable memory for a `Tail`; every field is written before
        // the reference is made (the rows are `MaybeUninit` and need nothing).
        unsafe {
            std::ptr::addr_of_mut!((*p).n_cols).write(cols.len());
            let rows = &mut *std::ptr::addr_of_mut!((*p).cols);
            for (dst, c) in rows.iter_mut().zip(cols) {
                let row = dst.write([T::default(); TAIL]);
                row[..c.len() - start].copy_from_slice(&c[start..]);
            }
            let t = &mut *std::ptr::addr_of_mut!((*p).target).cast::<MaybeUninit<[T; TAIL]>>();
            let t = t.write([T::default(); TAIL]);
            if let Some(y) = target {
                t[..y.len() - start].copy_from_slice(&y[start..]);
            }
            slot.assume_init_ref()
        }
    }

    /// Pointers to the written rows (the code reads only those: the machine's inputs).
    fn ptrs(&self) -> [*const u8; MAX_REGISTERS] {
        let mut ptrs = [std::ptr::null(); MAX_REGISTERS];
        for (p, c) in ptrs.iter_mut().zip(&self.cols[..self.n_cols]) {
            *p = c.as_ptr().cast();
        }
        ptrs
    }
}

#[derive(Default)]
struct Counters {
    interpreted: AtomicU64,
    compiled: AtomicU64,
    compile_ns: AtomicU64,
}

impl Counters {
    fn get(&self) -> EvalStats {
        EvalStats {
            interpreted: self.interpreted.load(Ordering::Relaxed),
            compiled: self.compiled.load(Ordering::Relaxed),
            compile_ns: self.compile_ns.load(Ordering::Relaxed),
        }
    }
}

/// Case count from which [`JitEvaluator::new`] compiles with [`JitSettings::tuned`]: there
/// the faster Cranelift code repays its longer compilation (measured crossover and data:
/// `docs/performance.md`, "The group ladder").
pub const DEFAULT_TUNED_MIN_CASES: usize = 200_000;

/// Case counts from which [`JitEvaluator::new`] compiles with 2 interleaved groups
/// ([`JitSettings::interleaved`]), per machine (f32, i32): where the faster code repays the
/// longer compilation, measured at 256 instructions on ymm with `cargo run --release -p
/// evojit-jit --example x86_groups` (the measurements: `docs/performance.md`, "The group
/// ladder").
pub const DEFAULT_TWO_GROUPS_MIN_CASES: (usize, usize) = (420, 1_500);

/// The same for 3 groups. Like 4 groups these need registers 16..31 (AVX-512VL,
/// `x86::evex_supported`); hosts without them skip this rung.
pub const DEFAULT_THREE_GROUPS_MIN_CASES: (usize, usize) = (1_100, 5_000);

/// The same for 4 groups. These need registers 16..31, which give 3 and 4 groups of the
/// default machines a register per value.
pub const DEFAULT_FOUR_GROUPS_MIN_CASES: (usize, usize) = (3_000, 13_000);

/// [`DEFAULT_FOUR_GROUPS_MIN_CASES`] on hosts with AVX2 only, where 4 groups are register
/// allocated and spill (i32 never gains from them there).
pub const DEFAULT_FOUR_GROUPS_MIN_CASES_AVX2: (usize, usize) = (7_500, usize::MAX);

/// Minimum case counts of one compiler setting, per machine kind.
#[derive(Clone, Copy)]
struct MinCases {
    f32: usize,
    i32: usize,
}

impl MinCases {
    fn of(self, kind: Kind) -> usize {
        match kind {
            Kind::F32 => self.f32,
            Kind::I32 => self.i32,
        }
    }
}

/// The two code generators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tier {
    /// [`super::x86`]: one-pass x86-64 emission (vector operations only).
    X86,
    /// Cranelift: every operation, every host Cranelift supports.
    Cranelift,
}

/// Always compiles (falls back to the interpreter only if code generation fails).
///
/// Identical effective programs within one `score` batch are compiled and run once.
pub struct JitEvaluator {
    compiler: Compiler,
    /// Compilers for larger case counts: `(min_cases, compiler)`; the last one whose minimum
    /// the case count reaches is used.
    by_cases: Vec<(MinCases, Compiler)>,
    counters: Counters,
}

impl JitEvaluator {
    /// The default settings on the host, switching to the tuned settings for very large
    /// case counts (a deterministic choice; results are identical either way).
    pub fn new() -> JitEvaluator {
        let mut jit = JitEvaluator::with_settings(JitSettings::default())
            .expect("cranelift supports the host");
        let tuned = DEFAULT_TUNED_MIN_CASES;
        let four = if super::x86::evex_supported() {
            DEFAULT_FOUR_GROUPS_MIN_CASES
        } else {
            DEFAULT_FOUR_GROUPS_MIN_CASES_AVX2
        };
        let two = DEFAULT_TWO_GROUPS_MIN_CASES;
        // Without registers 16..31, 3 groups are allocated and spill like 4: no rung.
        let three = if super::x86::evex_supported() {
            DEFAULT_THREE_GROUPS_MIN_CASES
        } else {
            (usize::MAX, usize::MAX)
        };
        for (min, settings) in [
            (MinCases { f32: two.0, i32: two.1 }, JitSettings::interleaved(2)),
            (MinCases { f32: three.0, i32: three.1 }, JitSettings::interleaved(3)),
            (MinCases { f32: four.0, i32: four.1 }, JitSettings::interleaved(4)),
            (MinCases { f32: tuned, i32: tuned }, JitSettings::tuned()),
        ] {
            if min.f32 == usize::MAX && min.i32 == usize::MAX {
                continue;
            }
            if let Ok(c) = Compiler::new(settings) {
                jit.by_cases.push((min, c));
            }
        }
        jit
    }

    /// Exactly these settings for every compilation.
    pub fn with_settings(settings: JitSettings) -> Result<JitEvaluator, IsaError> {
        Ok(JitEvaluator {
            compiler: Compiler::new(settings)?,
            by_cases: Vec::new(),
            counters: Counters::default(),
        })
    }

    pub fn compiler(&self) -> &Compiler {
        &self.compiler
    }

    /// The tier that compiles `code` (with the default settings).
    pub fn tier<T: JitValue>(&self, machine: &MachineSpec, code: &[Instr], entry: Entry) -> Tier {
        if self.compiler.settings.x86
            && super::x86::host_supported()
            && super::x86::supports::<T>(code, machine, entry)
        {
            Tier::X86
        } else {
            Tier::Cranelift
        }
    }

    /// Compiles a batch with the default settings, timing it into the stats. `None` if code
    /// generation failed.
    pub fn compile<T: JitValue>(
        &self,
        machine: &MachineSpec,
        codes: &[&[Instr]],
        entry: Entry,
    ) -> Option<Vec<CompiledProgram<T>>> {
        self.compile_with(&self.compiler, machine, codes, entry)
    }

    /// Compiles a batch with the settings chosen for one call on `cases` fitness cases (a
    /// GP evaluation: each program compiled is run once).
    pub fn compile_for_cases<T: JitValue>(
        &self,
        machine: &MachineSpec,
        codes: &[&[Instr]],
        entry: Entry,
        cases: usize,
    ) -> Option<Vec<CompiledProgram<T>>> {
        self.compile_with(self.compiler_for(T::KIND, cases, 1), machine, codes, entry)
    }

    /// Compiles a batch for code that will be called `calls` times on `cases` cases each (a
    /// model applied again and again, or a benchmark's kernel).
    pub fn compile_for_calls<T: JitValue>(
        &self,
        machine: &MachineSpec,
        codes: &[&[Instr]],
        entry: Entry,
        cases: usize,
        calls: usize,
    ) -> Option<Vec<CompiledProgram<T>>> {
        self.compile_with(self.compiler_for(T::KIND, cases, calls), machine, codes, entry)
    }

    /// The compiler for `calls` calls on `cases` cases. The rungs trade compile time against
    /// time per case, so what counts is the cases evaluated over the code's life; but a rung
    /// whose x86-tier block holds more cases than one call has never pays, since a call
    /// runs at least one whole (masked or padded) block.
    pub fn compiler_for(&self, kind: Kind, cases: usize, calls: usize) -> &Compiler {
        let total = cases.saturating_mul(calls.max(1));
        self.by_cases
            .iter()
            .rev()
            .find(|(min, c)| {
                let s = c.settings();
                // `usize::MAX` is "never", which a saturated total must not reach.
                let min = min.of(kind);
                min != usize::MAX
                    && total >= min
                    && super::x86::block(s.x86_groups, s.x86_wide) <= cases
            })
            .map_or(&self.compiler, |(_, c)| c)
    }

    fn compile_with<T: JitValue>(
        &self,
        compiler: &Compiler,
        machine: &MachineSpec,
        codes: &[&[Instr]],
        entry: Entry,
    ) -> Option<Vec<CompiledProgram<T>>> {
        if codes.is_empty() {
            return Some(Vec::new());
        }
        let t = Instant::now();
        let result = compiler.compile_batch::<T>(machine, codes, entry);
        self.counters.compile_ns.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
        match result {
            Ok(c) => {
                self.counters.compiled.fetch_add(c.len() as u64, Ordering::Relaxed);
                Some(c)
            }
            // Invalid code is the caller's to report (the interpreter validates and refuses
            // it); any other failure on code that validated is a defect of ours.
            Err(JitError::Invalid(_)) => None,
            Err(e) => {
                debug_assert!(false, "JIT failed on valid programs: {e}");
                None
            }
        }
    }

    /// Scores programs whose effective code is given (`None` = invalid); `compile[k]` says
    /// whether program `k` is compiled or interpreted. Crate-visible for the tree backend,
    /// whose translations are effective code already (no encoding and decoding on the way).
    pub(crate) fn score_codes<T: JitValue>(
        &self,
        machine: &MachineSpec,
        codes: &[Option<Vec<Instr>>],
        compile: &[bool],
        cases: &Cases<T>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        // Distinct (code, decision) pairs: GP populations hold many copies of one program.
        let mut index: HashMap<(&[Instr], bool), usize> = HashMap::new();
        let mut unique: Vec<(&[Instr], bool)> = Vec::new();
        let slot: Vec<Option<usize>> = codes
            .iter()
            .zip(compile)
            .map(|(c, &jit)| {
                c.as_deref().map(|c| {
                    *index.entry((c, jit)).or_insert_with(|| {
                        unique.push((c, jit));
                        unique.len() - 1
                    })
                })
            })
            .collect();
        let picked: Vec<usize> = (0..unique.len()).filter(|&u| unique[u].1).collect();
        let slices: Vec<&[Instr]> = picked.iter().map(|&u| unique[u].0).collect();
        let mut compiled: Vec<Option<CompiledProgram<T>>> =
            (0..unique.len()).map(|_| None).collect();
        if let Some(progs) =
            self.compile_for_cases::<T>(machine, &slices, Entry::Fused(spec.terms()), cases.len())
        {
            for (u, p) in picked.into_iter().zip(progs) {
                compiled[u] = Some(p);
            }
        }
        let interpreted = compiled.iter().filter(|p| p.is_none()).count();
        self.counters.interpreted.fetch_add(interpreted as u64, Ordering::Relaxed);
        let scores: Vec<Score> = unique
            .par_iter()
            .zip(compiled.par_iter())
            .map(|(&(code, _), prog)| match prog {
                Some(p) => fitness::finish(spec, &p.sums(cases), target),
                None => {
                    let sums = Prepared::<T>::new(code, machine).sums_batched(cases, spec);
                    fitness::finish(spec, &sums, target)
                }
            })
            .collect();
        slot.iter().map(|s| s.map_or(Score::WORST, |u| scores[u])).collect()
    }

    fn predict_code<T: JitValue>(
        &self,
        machine: &MachineSpec,
        code: &[Instr],
        compile: bool,
        cases: &Cases<T>,
    ) -> Vec<Vec<T>> {
        if compile
            && let Some(mut p) =
                self.compile_for_cases::<T>(machine, &[code], Entry::Predict, cases.len())
        {
            return p.pop().expect("one program").predict(cases);
        }
        self.counters.interpreted.fetch_add(1, Ordering::Relaxed);
        let mut out = vec![vec![T::default(); cases.len()]; machine.outputs.len()];
        Prepared::<T>::new(code, machine).predict_batched(cases, &mut out);
        out
    }
}

impl Default for JitEvaluator {
    fn default() -> Self {
        JitEvaluator::new()
    }
}

fn effective_codes(machine: &MachineSpec, programs: &[&Program]) -> Vec<Option<Vec<Instr>>> {
    programs.par_iter().map(|p| p.effective(machine).ok()).collect()
}

impl<T: JitValue> Evaluator<T> for JitEvaluator {
    fn name(&self) -> &'static str {
        "jit"
    }

    fn score(
        &self,
        machine: &MachineSpec,
        programs: &[&Program],
        cases: &Cases<T>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        let codes = effective_codes(machine, programs);
        let compile = vec![true; codes.len()];
        self.score_codes(machine, &codes, &compile, cases, target, spec)
    }

    fn predict(&self, machine: &MachineSpec, program: &Program, cases: &Cases<T>) -> Vec<Vec<T>> {
        match program.effective(machine) {
            Ok(code) => self.predict_code(machine, &code, true, cases),
            Err(_) => vec![vec![T::default(); cases.len()]; machine.outputs.len()],
        }
    }

    fn stats(&self) -> EvalStats {
        self.counters.get()
    }
}

/// Break-even model of [`AutoEvaluator`] for Cranelift-compiled programs, fitted to
/// `evojit bench` measurements (the data and the machine: `docs/performance.md`,
/// "Break-even").
///
/// Compiling a program of `L` effective instructions costs about `a + b·L`, and the JIT saves
/// `g` per instruction × case over the batched interpreter, so compiling pays when
/// `g·L·n ≥ a + b·L`, i.e. `L·(n − b/g) ≥ a/g`. A program is compiled iff
/// `eff_len × (cases − min_cases) ≥ min_work`, with `(min_cases, min_work) = (b/g, a/g)`
/// fitted to measured break-even case counts.
pub const DEFAULT_MODEL_F32: (u64, u64) = (5_000, 270_000);
/// See [`DEFAULT_MODEL_F32`].
pub const DEFAULT_MODEL_I32: (u64, u64) = (12_000, 200_000);
/// The same model for programs the x86 tier compiles, fitted to `evojit bench`'s measured
/// break-even against the batched interpreter (`docs/performance.md`, "Break-even"). Most
/// crossings sit at 65 cases because the batched interpreter works in blocks of 64: its cost
/// is flat up to 64 and steps up at 65, so compiling below 65 only pays where it already paid
/// at a dozen cases. The model compiles from 65 cases on.
pub const X86_MODEL_F32: (u64, u64) = (64, 160);
/// See [`X86_MODEL_F32`].
pub const X86_MODEL_I32: (u64, u64) = (64, 16);

/// Per program: compiles when `effective_len × (cases − min_cases) ≥ min_work` (model per
/// machine kind and tier), interprets (batched) otherwise. The decision depends only on the
/// program, the machine kind and the case count (never on timing), so results and statistics
/// are reproducible on any machine.
pub struct AutoEvaluator {
    jit: JitEvaluator,
    f32_model: (u64, u64),
    i32_model: (u64, u64),
    x86_f32_model: (u64, u64),
    x86_i32_model: (u64, u64),
}

impl AutoEvaluator {
    pub fn new() -> AutoEvaluator {
        AutoEvaluator {
            jit: JitEvaluator::new(),
            f32_model: DEFAULT_MODEL_F32,
            i32_model: DEFAULT_MODEL_I32,
            x86_f32_model: X86_MODEL_F32,
            x86_i32_model: X86_MODEL_I32,
        }
    }

    /// One custom model `(min_cases, min_work)` for both machines and tiers (`min_cases = 0`
    /// gives the plain rule `eff_len × cases ≥ min_work`).
    pub fn with_model(jit: JitEvaluator, min_cases: u64, min_work: u64) -> AutoEvaluator {
        let m = (min_cases, min_work);
        AutoEvaluator { jit, f32_model: m, i32_model: m, x86_f32_model: m, x86_i32_model: m }
    }

    /// The model `(min_cases, min_work)` of a machine kind and tier.
    pub fn model(&self, kind: Kind, tier: Tier) -> (u64, u64) {
        match (kind, tier) {
            (Kind::F32, Tier::Cranelift) => self.f32_model,
            (Kind::I32, Tier::Cranelift) => self.i32_model,
            (Kind::F32, Tier::X86) => self.x86_f32_model,
            (Kind::I32, Tier::X86) => self.x86_i32_model,
        }
    }

    /// The decision for one program.
    pub fn should_compile(
        &self,
        kind: Kind,
        tier: Tier,
        effective_len: usize,
        cases: usize,
    ) -> bool {
        let (min_cases, min_work) = self.model(kind, tier);
        let extra = (cases as u64).saturating_sub(min_cases);
        effective_len > 0 && extra > 0 && (effective_len as u64).saturating_mul(extra) >= min_work
    }

    fn decide<T: JitValue>(
        &self,
        machine: &MachineSpec,
        code: &[Instr],
        cases: usize,
        entry: Entry,
    ) -> bool {
        let tier = self.jit.tier::<T>(machine, code, entry);
        self.should_compile(T::KIND, tier, code.len(), cases)
    }
}

impl Default for AutoEvaluator {
    fn default() -> Self {
        AutoEvaluator::new()
    }
}

impl<T: JitValue> Evaluator<T> for AutoEvaluator {
    fn name(&self) -> &'static str {
        "auto"
    }

    fn score(
        &self,
        machine: &MachineSpec,
        programs: &[&Program],
        cases: &Cases<T>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        let codes = effective_codes(machine, programs);
        let compile: Vec<bool> = codes
            .iter()
            .map(|c| {
                c.as_ref().is_some_and(|c| {
                    self.decide::<T>(machine, c, cases.len(), Entry::Fused(spec.terms()))
                })
            })
            .collect();
        self.jit.score_codes(machine, &codes, &compile, cases, target, spec)
    }

    fn predict(&self, machine: &MachineSpec, program: &Program, cases: &Cases<T>) -> Vec<Vec<T>> {
        match program.effective(machine) {
            Ok(code) => {
                let compile = self.decide::<T>(machine, &code, cases.len(), Entry::Predict);
                self.jit.predict_code(machine, &code, compile, cases)
            }
            Err(_) => vec![vec![T::default(); cases.len()]; machine.outputs.len()],
        }
    }

    fn stats(&self) -> EvalStats {
        self.jit.counters.get()
    }
}

/// Keeps `Terms` reachable for callers building `Entry::Fused` by hand.
pub fn fused_entry(spec: &FitnessSpec) -> Entry {
    let terms: Terms = spec.terms();
    Entry::Fused(terms)
}
