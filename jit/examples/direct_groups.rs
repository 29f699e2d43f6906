//! Direct-tier throughput with 1-4 interleaved groups of 4 cases (256 instructions, fused
//! scaled MSE, one thread): the measurement behind `JitSettings::wide` and
//! `DEFAULT_WIDE_MIN_CASES`. `cargo run --release -p evojit-jit --example direct_groups`
use evojit_engine::fitness::FitnessSpec;
use evojit_engine::machine::Kind;
use evojit_jit::bench::{Xoshiro256PlusPlus, bench_machine, effective_program, random_cases};
use evojit_jit::{Entry, JitEvaluator, JitSettings};
use rand::SeedableRng;
use std::time::Instant;
fn run<T: evojit_jit::JitValue>(kind: Kind) {
    let m = bench_machine(kind);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let codes: Vec<_> = (0..8).map(|_| effective_program(&m, 256, &mut rng)).collect();
    let slices: Vec<&[_]> = codes.iter().map(|c| c.as_slice()).collect();
    let entry = Entry::Fused(FitnessSpec::scaled_mse().terms());
    for n in [100usize, 1000, 10000] {
        let cases = random_cases::<T>(&m, n, &mut rng);
        let mut line = format!("{kind:?} n={n}:");
        for g in [1, 2, 3, 4] {
            let jit = JitEvaluator::with_settings(JitSettings {
                direct_groups: g,
                ..JitSettings::default()
            })
            .unwrap();
            let p = jit.compile::<T>(&m, &slices, entry).unwrap();
            let t = Instant::now();
            let mut reps = 0;
            while t.elapsed().as_millis() < 300 {
                for q in &p {
                    std::hint::black_box(q.sums(&cases));
                }
                reps += 1;
            }
            let gops = (256 * n * 8 * reps) as f64 / t.elapsed().as_secs_f64() / 1e9;
            line += &format!("  G{g} {gops:.2}");
        }
        println!("{line}");
    }
}
fn main() {
    run::<f32>(Kind::F32);
    run::<i32>(Kind::I32);
}
