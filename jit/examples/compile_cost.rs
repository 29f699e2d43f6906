//! Where the x86 tier's compile time goes: `x86::compile` alone (bytes, no code
//! memory) against the evaluator's whole batch path (compile + load + free), per program,
//! for 16-1024 effective instructions on both machines, one thread. Modes for profilers:
//! `profile` (`x86::compile` only), `profile-batch` (the batch path) and `profile-call`
//! (one fused call on N cases), each documented at its code below.
//!
//! `cargo run --release -p evojit-jit --example compile_cost`

use std::time::Duration;

use evojit_engine::fitness::FitnessSpec;
use evojit_engine::isa::Instr;
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_jit::linear::x86;
use evojit_jit::workload::{Xoshiro256PlusPlus, bench_machine, effective_program, time_per_call};
use evojit_jit::{Entry, JitEvaluator, JitValue};
use rand::SeedableRng;

/// Programs per measured batch.
const BATCH: usize = 32;

/// [`BATCH`] effective programs of `len` instructions.
fn batch(m: &MachineSpec, len: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<Vec<Instr>> {
    (0..BATCH).map(|_| effective_program(m, len, rng)).collect()
}

/// The environment variable `key` parsed, or `default` when it is unset or does not parse.
fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn run<T: JitValue>(kind: Kind) {
    let m = bench_machine(kind);
    let entry = Entry::Fused(FitnessSpec::scaled_mse().terms());
    let jit = JitEvaluator::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let budget = Duration::from_millis(400);
    for len in [16usize, 64, 256, 1024] {
        let codes = batch(&m, len, &mut rng);
        let slices: Vec<&[_]> = codes.iter().map(|c| c.as_slice()).collect();
        let bytes = time_per_call(budget, || {
            for c in &slices {
                std::hint::black_box(
                    x86::compile::<T>(c, &m, entry, 1, true, true).expect("valid"),
                );
            }
        }) / BATCH as f64;
        // On one thread (as `evojit bench` measures), without the hand-off to a pool thread.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
        let whole = pool
            .install(|| time_per_call(budget, || drop(jit.compile::<T>(&m, &slices, entry))))
            / BATCH as f64;
        println!(
            "{kind:?} {len:>5} instr: x86::compile {:>7.2} us ({:>5.1} ns/instr), batch path {:>7.2} us",
            bytes * 1e6,
            bytes * 1e9 / len as f64,
            whole * 1e6
        );
    }
}

/// `-- profile`: only `x86::compile` at LEN (256) instructions and NGROUPS (1) groups (f32,
/// or i32 with `KIND=i32`)
/// for SECS (3) seconds, or exactly ROUNDS rounds untimed (for cachegrind's exact counts).
fn profile<T: JitValue>(kind: Kind) {
    let m = bench_machine(kind);
    let entry = Entry::Fused(FitnessSpec::scaled_mse().terms());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let len = env_or("LEN", 256);
    let groups = env_or("NGROUPS", 1);
    let codes = batch(&m, len, &mut rng);
    let round = || {
        for c in &codes {
            std::hint::black_box(
                x86::compile::<T>(c, &m, entry, groups, true, true).expect("valid"),
            );
        }
    };
    if let Some(n) = std::env::var("ROUNDS").ok().and_then(|s| s.parse::<usize>().ok()) {
        (0..n).for_each(|_| round());
        return;
    }
    let secs = env_or("SECS", 3.0);
    let t = time_per_call(Duration::from_secs_f64(secs), round);
    println!("{:.2} us per program", t / BATCH as f64 * 1e6);
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("profile") {
        match std::env::var("KIND").as_deref() {
            Ok("i32") => profile::<i32>(Kind::I32),
            _ => profile::<f32>(Kind::F32),
        }
        return;
    }
    // `-- profile-batch`: the whole batch path at LEN (256) f32 instructions for ~3 s.
    if std::env::args().nth(1).as_deref() == Some("profile-batch") {
        let m = bench_machine(Kind::F32);
        let entry = Entry::Fused(FitnessSpec::scaled_mse().terms());
        let jit = JitEvaluator::new();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let len = env_or("LEN", 256);
        let codes = batch(&m, len, &mut rng);
        let slices: Vec<&[_]> = codes.iter().map(|c| c.as_slice()).collect();
        let secs = env_or("SECS", 3.0);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
        let t = pool.install(|| {
            time_per_call(Duration::from_secs_f64(secs), || {
                drop(jit.compile::<f32>(&m, &slices, entry))
            })
        });
        println!("{:.2} us per program", t / BATCH as f64 * 1e6);
        return;
    }
    // `-- profile-call`: `sums` of 32 compiled LEN (16) instruction f32 programs on N (10)
    // cases, for SECS (3) seconds: the per-call cost at small case counts.
    if std::env::args().nth(1).as_deref() == Some("profile-call") {
        let m = bench_machine(Kind::F32);
        let entry = Entry::Fused(FitnessSpec::scaled_mse().terms());
        let jit = JitEvaluator::new();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let (len, n, secs) = (env_or("LEN", 16), env_or("N", 10), env_or("SECS", 3.0));
        let codes = batch(&m, len, &mut rng);
        let slices: Vec<&[_]> = codes.iter().map(|c| c.as_slice()).collect();
        let cases = evojit_jit::workload::random_cases::<f32>(&m, n, &mut rng);
        let progs = jit.compile_for_cases::<f32>(&m, &slices, entry, n).expect("compiles");
        let t = time_per_call(Duration::from_secs_f64(secs), || {
            for p in &progs {
                std::hint::black_box(p.sums(&cases));
            }
        });
        println!("{:.1} ns per call", t / BATCH as f64 * 1e9);
        return;
    }
    run::<f32>(Kind::F32);
    run::<i32>(Kind::I32);
}
