//! Criterion bench `jit`: interpreter (scalar, batched) vs JIT (with and without compile time)
//! over program lengths 16/64/256/1024 × cases 1..100k, both machines.
//!
//! `cargo bench -p evojit-benches --bench jit` runs everything in a few minutes (small samples);
//! pass a filter to run a subset, e.g. `cargo bench -p evojit-benches --bench jit -- 'f32/256/'`.
//! Benchmark ids are `<machine>/<len>/<cases>/<backend>`; throughput is in effective
//! instructions × cases ("elements"). The scalar interpreter is skipped above 2·10^7
//! instruction-cases per iteration (it would take seconds per sample).

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use evojit_engine::Cases;
use evojit_engine::fitness::FitnessSpec;
use evojit_engine::interp::Prepared;
use evojit_engine::machine::Kind;
use evojit_jit::workload::{bench_machine, effective_program, random_cases};
use evojit_jit::{Entry, JitEvaluator, JitValue};
use rand::SeedableRng;

const LENGTHS: [usize; 4] = [16, 64, 256, 1024];
const CASES: [usize; 6] = [1, 10, 100, 1_000, 10_000, 100_000];

fn machine_benches<T: JitValue>(c: &mut Criterion, jit: &JitEvaluator) {
    let m = bench_machine(T::KIND);
    let spec = FitnessSpec::scaled_mse();
    let entry = Entry::Fused(spec.terms());
    let mut rng = evojit_jit::workload::Xoshiro256PlusPlus::seed_from_u64(7);
    let all: Cases<T> = random_cases(&m, *CASES.last().unwrap(), &mut rng);
    for len in LENGTHS {
        let code = effective_program(&m, len, &mut rng);
        let prepared = Prepared::<T>::new(&code, &m);
        let compiled = jit.compile::<T>(&m, &[&code], entry).expect("compiles").pop().unwrap();
        let mut group = c.benchmark_group(format!("{}/{len}", T::KIND.name()));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(100))
            .measurement_time(Duration::from_millis(300));
        for n in CASES {
            let cases = Cases::new(
                all.inputs.iter().map(|c| c[..n].to_vec()).collect(),
                all.target[..n].to_vec(),
            )
            .unwrap();
            let work = (len * n) as u64;
            group.throughput(Throughput::Elements(work));
            if work <= 20_000_000 {
                group.bench_function(BenchmarkId::new(format!("{n}/interp-scalar"), ""), |b| {
                    b.iter(|| black_box(prepared.sums_scalar(&cases, &spec)))
                });
            }
            group.bench_function(BenchmarkId::new(format!("{n}/interp-batched"), ""), |b| {
                b.iter(|| black_box(prepared.sums_batched(&cases, &spec)))
            });
            group.bench_function(BenchmarkId::new(format!("{n}/jit"), ""), |b| {
                b.iter(|| black_box(compiled.sums(&cases)))
            });
            group.bench_function(BenchmarkId::new(format!("{n}/jit+compile"), ""), |b| {
                b.iter(|| {
                    let p = jit.compile::<T>(&m, &[&code], entry).expect("compiles").pop().unwrap();
                    black_box(p.sums(&cases))
                })
            });
        }
        group.finish();
    }
}

/// `+ − × aq` against `+ − × aq sin cos` programs of 256 instructions over 10k cases, in the
/// x86 tier (sin/cos as vector approximations) and in Cranelift (sin/cos as calls, how such
/// programs ran before the x86 tier had them): ids `f32-ops/<ops>/<tier>`.
fn transcendental_benches(c: &mut Criterion) {
    use evojit_engine::isa::Op;
    let spec = FitnessSpec::scaled_mse();
    let entry = Entry::Fused(spec.terms());
    let x86 = JitEvaluator::new();
    let cranelift = JitEvaluator::with_settings(evojit_jit::JitSettings {
        x86: false,
        ..evojit_jit::JitSettings::default()
    })
    .expect("host ISA");
    let mut group = c.benchmark_group("f32-ops");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_millis(500));
    let (len, n) = (256, 10_000);
    let sets: [(&str, &[Op]); 2] = [
        ("add-sub-mul-aq", &[Op::Add, Op::Sub, Op::Mul, Op::Aq]),
        ("add-sub-mul-aq-sin-cos", &[Op::Add, Op::Sub, Op::Mul, Op::Aq, Op::Sin, Op::Cos]),
    ];
    for (name, ops) in sets {
        let mut m = bench_machine(Kind::F32);
        m.ops = ops.to_vec();
        let mut rng = evojit_jit::workload::Xoshiro256PlusPlus::seed_from_u64(7);
        let cases: Cases<f32> = random_cases(&m, n, &mut rng);
        let code = effective_program(&m, len, &mut rng);
        group.throughput(Throughput::Elements((len * n) as u64));
        for (tier, jit) in [("x86", &x86), ("cranelift", &cranelift)] {
            let compiled =
                jit.compile::<f32>(&m, &[&code], entry).expect("compiles").pop().unwrap();
            group.bench_function(BenchmarkId::new(format!("{name}/{tier}"), ""), |b| {
                b.iter(|| black_box(compiled.sums(&cases)))
            });
        }
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    transcendental_benches(c);
    let jit = JitEvaluator::new();
    for kind in [Kind::F32, Kind::I32] {
        match kind {
            Kind::F32 => machine_benches::<f32>(c, &jit),
            Kind::I32 => machine_benches::<i32>(c, &jit),
        }
    }
}

criterion_group!(jit_benches, benches);
criterion_main!(jit_benches);
