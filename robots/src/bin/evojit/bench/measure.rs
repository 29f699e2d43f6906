//! The measurements behind `evojit bench`: interpreter against JIT throughput, compile
//! cost, break-even case counts and thread scaling, on the current machine.
//!
//! Throughput is counted in GPops/s: effective instructions × cases per second. Programs come
//! from `evojit_jit::workload` (every instruction effective, so the program length *is* the
//! effective length). All numbers are wall-clock timings on this machine; they inform
//! defaults (e.g. the evaluator's cost models) but never decisions at run time.

use std::fmt;
use std::time::{Duration, Instant};

use evojit_engine::cases::Cases;
use evojit_engine::fitness::{FitnessSpec, LaneSums};
use evojit_engine::interp::Prepared;
use evojit_engine::isa::Instr;
use evojit_engine::machine::Kind;
use evojit_jit::workload::{
    Xoshiro256PlusPlus, bench_machine, effective_program, random_cases, time_per_call,
};
use evojit_jit::{CompiledProgram, Entry, JitEvaluator, JitSettings, JitValue};
use rand::SeedableRng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What to measure.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BenchConfig {
    pub machines: Vec<Kind>,
    pub lengths: Vec<usize>,
    pub cases: Vec<usize>,
    /// Threads for the scaling measurement (1 → `threads`).
    pub threads: usize,
    /// Programs per measurement (different random programs of the same length).
    pub programs: usize,
    /// Wall-clock budget per timed cell.
    pub budget_ms: u64,
    pub seed: u64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            machines: vec![Kind::F32, Kind::I32],
            lengths: vec![16, 64, 256, 1024],
            cases: vec![1, 10, 100, 1000, 10_000],
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            programs: 4,
            budget_ms: 25,
            seed: 42,
        }
    }
}

/// Throughput of each backend on one (machine, length, cases) cell, single thread.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Throughput {
    pub machine: Kind,
    pub length: usize,
    pub cases: usize,
    pub interp_scalar_gops: f64,
    pub interp_batched_gops: f64,
    /// Fused-fitness kernel, compile time excluded: code compiled for many calls
    /// ([`REUSE_CALLS`]; the compile time it costs is not counted, so the highest rung of the
    /// evaluator's ladder whose block fits the case count).
    pub jit_gops: f64,
    /// The code an evaluation compiles for one call (the ladder's choice at this case
    /// count), compile time excluded.
    pub jit_one_call_gops: f64,
    /// That code with its compile time (one compile per evaluation, as in a GP run).
    pub jit_with_compile_gops: f64,
    /// Kernel against each interpreter.
    pub speedup_vs_scalar: f64,
    pub speedup_vs_batched: f64,
}

/// The calls the kernel of [`Throughput::jit_gops`] is compiled for.
pub const REUSE_CALLS: usize = 1 << 20;

/// Compile cost per program of one length (batch compiled on one thread, and on all).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CompileCost {
    pub machine: Kind,
    pub length: usize,
    pub us_per_program_1_thread: f64,
    pub us_per_program_all_threads: f64,
    /// The same batch compiled by Cranelift only (the x86 tier off), one thread.
    pub us_per_program_cranelift: f64,
    /// Cases at which compile + JIT run equals batched interpretation (default settings).
    pub break_even_cases: f64,
    /// The same against the scalar interpreter.
    pub break_even_cases_vs_scalar: f64,
    /// The case count from which compiling and running (one compile per evaluation) was
    /// measured faster than the batched interpreter at every probe (see [`crossing`];
    /// `None` if not even at the largest). `break_even_cases` models the interpreter by its
    /// per-case cost at the largest count; this times both at each probed count, per-call
    /// costs included.
    pub crossing_cases: Option<usize>,
}

/// Parallel scoring throughput, 1 thread vs `threads`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Scaling {
    pub machine: Kind,
    pub length: usize,
    pub cases: usize,
    pub threads: usize,
    pub gops_1: f64,
    pub gops_n: f64,
    pub speedup: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BenchReport {
    pub config: BenchConfig,
    pub throughput: Vec<Throughput>,
    pub compile: Vec<CompileCost>,
    pub scaling: Vec<Scaling>,
    pub seconds: f64,
}

/// The case count from which compiling wins: the smallest `n` in `1..=max` such that `wins`
/// holds at `n` and at every probe above it (`None` if it fails at `max`). `wins` need not
/// be monotone (per-call costs dominate both sides at a handful of cases, and timings are
/// noisy): a scan over powers of two finds the last loss, then a bisection on a log scale
/// narrows the step above it to within 5 %.
pub fn crossing(max: usize, mut wins: impl FnMut(usize) -> bool) -> Option<usize> {
    if max == 0 || !wins(max) {
        return None;
    }
    let mut lo = None;
    let mut n = max / 2;
    while n >= 1 {
        if !wins(n) {
            lo = Some(n);
            break;
        }
        n /= 2;
    }
    let Some(mut lo) = lo else { return Some(1) };
    // wins(lo) is false, wins(hi) true.
    let mut hi = (2 * lo).min(max).max(lo + 1);
    while hi - lo > 1 && (hi - lo) * 20 > lo {
        let mid = (((lo * hi) as f64).sqrt() as usize).clamp(lo + 1, hi - 1);
        if wins(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

fn one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool").install(f)
}

/// Runs every measurement of `config`.
pub fn run(config: &BenchConfig) -> BenchReport {
    let start = Instant::now();
    let jit = JitEvaluator::new();
    let cranelift =
        JitEvaluator::with_settings(JitSettings { x86: false, ..JitSettings::default() })
            .expect("host ISA");
    let mut report = BenchReport {
        config: config.clone(),
        throughput: Vec::new(),
        compile: Vec::new(),
        scaling: Vec::new(),
        seconds: 0.0,
    };
    for &kind in &config.machines {
        match kind {
            Kind::F32 => run_machine::<f32>(config, &jit, &cranelift, &mut report),
            Kind::I32 => run_machine::<i32>(config, &jit, &cranelift, &mut report),
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    report
}

fn run_machine<T: JitValue>(
    config: &BenchConfig,
    jit: &JitEvaluator,
    cranelift: &JitEvaluator,
    report: &mut BenchReport,
) {
    let machine = bench_machine(T::KIND);
    let spec = FitnessSpec::scaled_mse();
    let entry = Entry::Fused(spec.terms());
    let budget = Duration::from_millis(config.budget_ms);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(config.seed);
    let max_cases = config.cases.iter().copied().max().unwrap_or(1);
    let all_cases: Cases<T> = random_cases(&machine, max_cases, &mut rng);
    let take = |n: usize| {
        Cases::new(
            all_cases.inputs.iter().map(|c| c[..n].to_vec()).collect(),
            all_cases.target[..n].to_vec(),
        )
        .expect("equal columns")
    };
    for &len in &config.lengths {
        let codes: Vec<Vec<Instr>> =
            (0..config.programs).map(|_| effective_program(&machine, len, &mut rng)).collect();
        let slices: Vec<&[Instr]> = codes.iter().map(Vec::as_slice).collect();
        let prepared: Vec<Prepared<T>> = codes.iter().map(|c| Prepared::new(c, &machine)).collect();
        // Compile cost: a batch of programs, on one thread and on all.
        let batch: Vec<Vec<Instr>> =
            (0..32).map(|_| effective_program(&machine, len, &mut rng)).collect();
        let batch: Vec<&[Instr]> = batch.iter().map(Vec::as_slice).collect();
        let c1 = one_thread(|| {
            time_per_call(budget, || drop(jit.compile::<T>(&machine, &batch, entry)))
        }) / batch.len() as f64;
        let cn = time_per_call(budget, || drop(jit.compile::<T>(&machine, &batch, entry)))
            / batch.len() as f64;
        let ccl = one_thread(|| {
            time_per_call(budget, || drop(cranelift.compile::<T>(&machine, &batch, entry)))
        }) / batch.len() as f64;
        // The code compiling is charged for: the default settings (small case counts).
        let base: Vec<CompiledProgram<T>> =
            jit.compile::<T>(&machine, &slices, entry).expect("compiles");
        // Compile seconds per program of each rung the ladder picks for one call, measured
        // once per rung on one thread (`c1` is the default rung's).
        let mut rung_cost: Vec<(JitSettings, f64)> = vec![(jit.compiler().settings().clone(), c1)];
        let mut compile_cost = |n: usize| {
            let compiler = jit.compiler_for(T::KIND, n, 1);
            if let Some(&(_, c)) = rung_cost.iter().find(|(s, _)| s == compiler.settings()) {
                return c;
            }
            let c = one_thread(|| {
                time_per_call(budget, || {
                    drop(compiler.compile_batch::<T>(&machine, &batch, entry).expect("compiles"))
                })
            }) / batch.len() as f64;
            rung_cost.push((compiler.settings().clone(), c));
            c
        };
        let work_per_case = (len * codes.len()) as f64;
        // Per-case seconds at the largest case count: (scalar, batched, JIT default settings).
        let mut per_case = (0.0, 0.0, 0.0);
        for &n in &config.cases {
            let cases = take(n);
            // What an evaluation runs at this case count, and the kernel for reuse.
            let compiled: Vec<CompiledProgram<T>> =
                jit.compile_for_cases::<T>(&machine, &slices, entry, n).expect("compiles");
            let kernel: Vec<CompiledProgram<T>> = jit
                .compile_for_calls::<T>(&machine, &slices, entry, n, REUSE_CALLS)
                .expect("compiles");
            let c_n = compile_cost(n);
            let work = work_per_case * n as f64 / 1e9;
            let s = one_thread(|| {
                time_per_call(budget, || {
                    sink(prepared.iter().map(|p| p.sums_scalar(&cases, &spec)))
                })
            });
            let b = one_thread(|| {
                time_per_call(budget, || {
                    sink(prepared.iter().map(|p| p.sums_batched(&cases, &spec)))
                })
            });
            let j = one_thread(|| {
                time_per_call(budget, || sink(kernel.iter().map(|p| p.sums(&cases))))
            });
            let j1 = one_thread(|| {
                time_per_call(budget, || sink(compiled.iter().map(|p| p.sums(&cases))))
            });
            let jc = j1 + c_n * codes.len() as f64;
            if n == max_cases {
                let jb = one_thread(|| {
                    time_per_call(budget, || sink(base.iter().map(|p| p.sums(&cases))))
                });
                per_case = (s / n as f64, b / n as f64, jb / n as f64);
            }
            report.throughput.push(Throughput {
                machine: T::KIND,
                length: len,
                cases: n,
                interp_scalar_gops: work / s,
                interp_batched_gops: work / b,
                jit_gops: work / j,
                jit_one_call_gops: work / j1,
                jit_with_compile_gops: work / jc,
                speedup_vs_scalar: s / j,
                speedup_vs_batched: b / j,
            });
        }
        // The measured crossing: bisection on n, both sides timed back to back at n in three
        // rounds; compiling wins at n if it wins two of them (a single noisy timing on this
        // shared machine must not move the crossing).
        let jit_wins = |n: usize| {
            let cases = take(n);
            let c_n = compile_cost(n);
            let compiled: Vec<CompiledProgram<T>> =
                jit.compile_for_cases::<T>(&machine, &slices, entry, n).expect("compiles");
            let probe = budget / 2;
            let wins = (0..3)
                .filter(|_| {
                    let b = one_thread(|| {
                        time_per_call(probe, || {
                            sink(prepared.iter().map(|p| p.sums_batched(&cases, &spec)))
                        })
                    });
                    let j = one_thread(|| {
                        time_per_call(probe, || sink(compiled.iter().map(|p| p.sums(&cases))))
                    });
                    j + c_n * codes.len() as f64 <= b
                })
                .count();
            wins >= 2
        };
        let crossing = crossing(max_cases, jit_wins);
        // Per-case cost from the largest case count, per program.
        let progs = codes.len() as f64;
        let gain = (per_case.1 - per_case.2) / progs;
        let gain_scalar = (per_case.0 - per_case.2) / progs;
        report.compile.push(CompileCost {
            machine: T::KIND,
            length: len,
            us_per_program_1_thread: c1 * 1e6,
            us_per_program_all_threads: cn * 1e6,
            us_per_program_cranelift: ccl * 1e6,
            break_even_cases: if gain > 0.0 { c1 / gain } else { f64::INFINITY },
            break_even_cases_vs_scalar: if gain_scalar > 0.0 {
                c1 / gain_scalar
            } else {
                f64::INFINITY
            },
            crossing_cases: crossing,
        });
    }
    // Thread scaling: a population of compiled programs at 256 instructions × 10k cases.
    let (len, n) =
        (256.min(config.lengths.iter().copied().max().unwrap_or(256)), 10_000.min(max_cases));
    let pop: Vec<Vec<Instr>> = (0..4 * config.threads.max(1) * 4)
        .map(|_| effective_program(&machine, len, &mut rng))
        .collect();
    let pop: Vec<&[Instr]> = pop.iter().map(Vec::as_slice).collect();
    let compiled = jit.compile_for_cases::<T>(&machine, &pop, entry, n).expect("compiles");
    let cases = take(n);
    let work = (len * n * pop.len()) as f64 / 1e9;
    let score = || sink(compiled.par_iter().map(|p| p.sums(&cases)).collect::<Vec<_>>());
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(config.threads.max(1)).build().expect("pool");
    // Best of three alternating rounds: on a shared 2-core machine a transient neighbour (or
    // a pool's idle threads still spinning) can take a core for part of one round.
    let (mut t1, mut tn) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        t1 = t1.min(one_thread(|| time_per_call(budget * 2, score)));
        tn = tn.min(pool.install(|| time_per_call(budget * 2, score)));
    }
    report.scaling.push(Scaling {
        machine: T::KIND,
        length: len,
        cases: n,
        threads: config.threads.max(1),
        gops_1: work / t1,
        gops_n: work / tn,
        speedup: t1 / tn,
    });
}

fn sink(sums: impl IntoIterator<Item = LaneSums>) {
    for s in sums {
        std::hint::black_box(s);
    }
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Throughput, GPops/s (effective instr × cases / s), 1 thread, fused scaled-MSE fitness"
        )?;
        writeln!(
            f,
            "(jit: the kernel, compiled for many calls; 1 call: the code a GP evaluation \
             compiles, without and with its compile time; × columns: the kernel)"
        )?;
        writeln!(
            f,
            "{:<4} {:>5} {:>7} | {:>8} {:>8} {:>8} {:>8} {:>9} | {:>8} {:>8}",
            "mach",
            "len",
            "cases",
            "scalar",
            "batched",
            "jit",
            "1 call",
            "+compile",
            "×scalar",
            "×batched"
        )?;
        for t in &self.throughput {
            writeln!(
                f,
                "{:<4} {:>5} {:>7} | {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>9.3} | {:>8.1} {:>8.1}",
                t.machine.name(),
                t.length,
                t.cases,
                t.interp_scalar_gops,
                t.interp_batched_gops,
                t.jit_gops,
                t.jit_one_call_gops,
                t.jit_with_compile_gops,
                t.speedup_vs_scalar,
                t.speedup_vs_batched
            )?;
        }
        writeln!(
            f,
            "\nCompile cost per program (batch of 32) and break-even cases: modelled from per-case \
             costs at the largest count (vs each interpreter), and measured (the count from \
             which compile + JIT beat the batched interpreter at every probe)"
        )?;
        writeln!(
            f,
            "{:<4} {:>5} | {:>10} {:>12} {:>14} | {:>10} {:>10} | {:>10}",
            "mach",
            "len",
            "µs 1 thr",
            "µs all thr",
            "µs cranelift",
            "batched",
            "scalar",
            "measured"
        )?;
        for c in &self.compile {
            let measured = c.crossing_cases.map_or("never".to_string(), |n| n.to_string());
            writeln!(
                f,
                "{:<4} {:>5} | {:>10.1} {:>12.1} {:>14.1} | {:>10.0} {:>10.0} | {:>10}",
                c.machine.name(),
                c.length,
                c.us_per_program_1_thread,
                c.us_per_program_all_threads,
                c.us_per_program_cranelift,
                c.break_even_cases,
                c.break_even_cases_vs_scalar,
                measured
            )?;
        }
        writeln!(f, "\nThread scaling (scoring a compiled population)")?;
        for s in &self.scaling {
            writeln!(
                f,
                "{:<4} len {} × {} cases: 1 thread {:.2} GPops/s, {} threads {:.2} GPops/s, ×{:.2}",
                s.machine.name(),
                s.length,
                s.cases,
                s.gops_1,
                s.threads,
                s.gops_n,
                s.speedup
            )?;
        }
        write!(f, "\n(total {:.1} s)", self.seconds)
    }
}

#[cfg(test)]
mod tests {
    use super::crossing;

    #[test]
    fn crossing_finds_a_monotone_threshold_within_five_percent() {
        for t in [2usize, 3, 17, 100, 137, 999, 4096, 9999] {
            let mut calls = 0;
            let n = crossing(10_000, |n| {
                calls += 1;
                n >= t
            })
            .expect("wins at the largest count");
            assert!(n >= t && n <= t + t / 20 + 1, "threshold {t}: found {n}");
            assert!(calls <= 25, "threshold {t}: {calls} probes");
        }
        assert_eq!(crossing(10_000, |_| true), Some(1));
        assert_eq!(crossing(10_000, |n| n > 10_000), None);
        assert_eq!(crossing(0, |_| true), None);
        // Not monotone: a win at very few cases does not count.
        let n = crossing(10_000, |n| n == 1 || n >= 300).expect("wins at the largest");
        assert!((300..=315).contains(&n), "found {n}");
    }
}
