//! Shared decoding of fuzz input: a header picks the machine shape, case count and number of
//! programs, then input values, then genome words (each repaired for the machine), split into
//! that many programs, all checked as one batch per entry (`diff::check_batch`).

use evojit_engine::Cases;
use evojit_engine::edge::f32_edges_and;
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_jit::{JitEvaluator, JitValue, diff, workload};

/// The float machine's constant table.
const CONSTANTS: [f32; 12] = f32_edges_and([f32::MAX, 0.5, 2.0, 3.5]);

pub fn machine(kind: Kind, calc: usize, inputs: usize, outputs: usize) -> MachineSpec {
    workload::full_machine(kind, calc, inputs, outputs, &CONSTANTS)
}

/// Programs per input at most: enough that compiling and loading a batch, not the harness,
/// is what an input costs (each batch is loaded once for all of them).
const MAX_PROGRAMS: usize = 64;

/// How an input's bytes are read: a 5-byte header (machine shape, case count, program
/// count), then input values, then genome words split into the programs.
pub struct Input<'a> {
    pub flags: u8,
    pub calc: usize,
    pub inputs: usize,
    pub outputs: usize,
    pub n: usize,
    pub programs: usize,
    pub rest: &'a [u8],
}

impl Input<'_> {
    pub fn parse(data: &[u8]) -> Option<Input<'_>> {
        let [a, b, c, d, e, rest @ ..] = data else { return None };
        Some(Input {
            flags: *a,
            calc: 1 + (*a & 0x1F) as usize % 12,
            inputs: 1 + *b as usize % 4,
            outputs: 1 + *c as usize % 3,
            n: *d as usize % 48,
            programs: 1 + *e as usize % MAX_PROGRAMS,
            rest,
        })
    }
}

/// Checks every program of `data` on machine `m` (shape from the header) with `jit`.
pub fn check<T: JitValue>(
    jit: &JitEvaluator,
    input: &Input<'_>,
    m: &MachineSpec,
    from_bits: fn(u32) -> T,
) {
    let (inputs, n) = (input.inputs, input.n);
    let rest = input.rest;
    // Values: one 32-bit word per case per column (wrapping over the available bytes).
    let values_len = (4 * n * (inputs + 1)).min(rest.len() / 2 / 4 * 4);
    let (vals, genome) = rest.split_at(values_len);
    let word = |k: usize| -> T {
        if vals.len() < 4 {
            return from_bits(k as u32);
        }
        let i = (4 * k) % (vals.len() / 4 * 4);
        from_bits(u32::from_le_bytes([vals[i], vals[i + 1], vals[i + 2], vals[i + 3]]))
    };
    let cols = (0..inputs).map(|c| (0..n).map(|k| word(c * n + k)).collect()).collect();
    let target = (0..n).map(|k| word(inputs * n + k)).collect();
    let cases = Cases::new(cols, target).expect("equal columns");
    let programs = diff::programs_from_bytes(genome, m, input.programs);
    if let Err(e) = diff::check_batch(jit, m, &programs, &cases) {
        let codes: Vec<_> = programs.iter().map(|p| &p.code).collect();
        panic!("mismatch: {e}\nmachine {m:?}\nprograms {codes:?}");
    }
    count(programs.len());
}

/// With `EVOJIT_FUZZ_STATS` set, prints the running total of programs checked every 2^16
/// programs (libFuzzer counts inputs; a rate in programs per second needs this).
fn count(programs: usize) {
    use std::sync::OnceLock;
    use std::sync::atomic::{AtomicU64, Ordering};
    static ON: OnceLock<bool> = OnceLock::new();
    static TOTAL: AtomicU64 = AtomicU64::new(0);
    if !*ON.get_or_init(|| std::env::var_os("EVOJIT_FUZZ_STATS").is_some()) {
        return;
    }
    let before = TOTAL.fetch_add(programs as u64, Ordering::Relaxed);
    let after = before + programs as u64;
    if before >> 16 != after >> 16 {
        eprintln!("evojit-fuzz: {after} programs checked");
    }
}

/// The `linear_*` targets: every operation of the machine (so that Cranelift compiles most
/// programs), or with bit 7 of the first byte the x86 tier's operations only.
pub fn run<T: JitValue>(data: &[u8], kind: Kind, from_bits: fn(u32) -> T) {
    let Some(input) = Input::parse(data) else { return };
    let mut m = machine(kind, input.calc, input.inputs, input.outputs);
    if input.flags & 0x80 != 0 {
        m.ops = evojit_jit::linear::x86::ops(kind).to_vec();
    }
    thread_local! {
        static JIT: JitEvaluator = JitEvaluator::new();
    }
    JIT.with(|jit| check(jit, &input, &m, from_bits));
}
