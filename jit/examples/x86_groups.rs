//! x86-tier throughput with 1-4 interleaved groups of xmm (4-case) or ymm (8-case) vectors
//! (256 instructions, fused scaled MSE, one thread), and the compile time of each setting:
//! the measurements behind `JitSettings::x86_wide`, `JitSettings::interleaved`,
//! `DEFAULT_TWO_GROUPS_MIN_CASES` and `DEFAULT_FOUR_GROUPS_MIN_CASES`, on the bench's f32 set
//! (`+ − × ÷`), on f32 without division, and on i32. It ends with the divider's ceiling (128- and 256-bit vectors): on f32 with ÷, a
//! quarter of all instructions are divisions, so throughput cannot exceed 4× the
//! lane-divisions per second measured here.
//!
//! `cargo run --release -p evojit-jit --example x86_groups`

use std::time::Instant;

use evojit_engine::Op;
use evojit_engine::fitness::FitnessSpec;
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_jit::workload::{
    Xoshiro256PlusPlus, bench_machine, effective_program, random_cases, time_per_call,
};
use evojit_jit::{Entry, JitEvaluator, JitSettings, JitValue};
use rand::SeedableRng;

fn run<T: JitValue>(label: &str, m: &MachineSpec) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let codes: Vec<_> = (0..32).map(|_| effective_program(m, 256, &mut rng)).collect();
    let slices: Vec<&[_]> = codes.iter().map(|c| c.as_slice()).collect();
    let entry = Entry::Fused(FitnessSpec::scaled_mse().terms());
    for wide in [false, true] {
        let width = if wide { "ymm" } else { "xmm" };
        let mut line = format!("{label:<14} {width} compile µs/program: ");
        for g in 1..=4 {
            let settings = JitSettings { x86_groups: g, x86_wide: wide, ..JitSettings::default() };
            let jit = JitEvaluator::with_settings(settings).expect("host ISA");
            // On one thread, as `evojit bench` measures compile cost.
            let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
            let t = pool.install(|| {
                time_per_call(std::time::Duration::from_millis(300), || {
                    drop(jit.compile::<T>(m, &slices, entry))
                })
            });
            line += &format!("  {g} group(s) {:>5.1}", t / codes.len() as f64 * 1e6);
        }
        println!("{line}");
    }
    for (n, wide) in [100usize, 1000, 10000].into_iter().flat_map(|n| [(n, false), (n, true)]) {
        let cases = random_cases::<T>(m, n, &mut rng);
        let width = if wide { "ymm" } else { "xmm" };
        let mut line = format!("{label:<14} {width} {n:>6} cases, GPops/s:");
        for g in 1..=4 {
            let settings = JitSettings { x86_groups: g, x86_wide: wide, ..JitSettings::default() };
            let jit = JitEvaluator::with_settings(settings).expect("host ISA");
            let programs = jit.compile::<T>(m, &slices, entry).expect("compiles");
            let t = Instant::now();
            let mut reps = 0;
            while t.elapsed().as_millis() < 300 {
                for p in &programs {
                    std::hint::black_box(p.sums(&cases));
                }
                reps += 1;
            }
            let gops = (256 * n * codes.len() * reps) as f64 / t.elapsed().as_secs_f64() / 1e9;
            line += &format!("  {g} group(s) {gops:.2}");
        }
        println!("{line}");
    }
}

/// Lane-divisions per second of `vdivps` on 8 independent chains of 4-lane (xmm) and 8-lane
/// (ymm) vectors.
#[cfg(target_arch = "x86_64")]
fn divider_ceiling() -> (f64, f64) {
    use std::arch::x86_64::*;
    const N: usize = 10_000_000;
    #[target_feature(enable = "avx")]
    fn ymm() -> f64 {
        let mut a = [_mm256_set1_ps(1.1); 8];
        let b = _mm256_set1_ps(1.000_000_1);
        let t = Instant::now();
        for _ in 0..N {
            for x in &mut a {
                *x = _mm256_div_ps(*x, b);
            }
        }
        std::hint::black_box(a);
        (N * 8 * 8) as f64 / t.elapsed().as_secs_f64()
    }
    #[target_feature(enable = "sse")]
    fn xmm() -> f64 {
        let mut a = [_mm_set1_ps(1.1); 8];
        let b = _mm_set1_ps(1.000_000_1);
        let t = Instant::now();
        for _ in 0..N {
            for x in &mut a {
                *x = _mm_div_ps(*x, b);
            }
        }
        std::hint::black_box(a);
        (N * 8 * 4) as f64 / t.elapsed().as_secs_f64()
    }
    // SAFETY: SSE is part of x86-64.
    let xmm = unsafe { xmm() };
    let ymm = if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: AVX is present.
        unsafe { ymm() }
    } else {
        f64::NAN
    };
    (xmm, ymm)
}

fn main() {
    let f32_set = bench_machine(Kind::F32);
    let mut no_div = f32_set.clone();
    no_div.ops.retain(|&op| op != Op::Div);
    run::<f32>("f32 + − × ÷", &f32_set);
    run::<f32>("f32 + − ×", &no_div);
    run::<i32>("i32", &bench_machine(Kind::I32));
    #[cfg(target_arch = "x86_64")]
    {
        let (xmm, ymm) = divider_ceiling();
        println!(
            "divider: {:.2} G lane-divisions/s with 128-bit vectors, {:.2} with 256-bit, so \
             f32 + − × ÷ is bound at {:.1} GPops/s",
            xmm / 1e9,
            ymm / 1e9,
            4.0 * xmm.max(ymm) / 1e9
        );
    }
}
