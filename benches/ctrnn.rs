//! Criterion bench `ctrnn`: one step of 16 trials of a network on the nalgebra reference, the
//! Cranelift JIT and the AVX2 JIT (`x86`, where the host has AVX2), side by side, for 3 (the
//! compile-or-not case of `auto`), 10, 20 and 30 neurons of each CTRNN wiring and the
//! perceptron, plus the time to compile a network with each JIT.
//!
//! `cargo bench -p evojit-benches --bench ctrnn` (a filter selects a subset, e.g.
//! `-- 'CtrnnFR/30'`). Ids are `<type>/<neurons>/<backend>`; throughput is trial-steps
//! ("elements", 16 per iteration). Networks read 16 inputs (the s-bot's 15 IR sensors plus
//! one) and drive 2 motors; the rest of the neurons are hidden.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use evojit_engine::neural::{ControllerType, NetParams, NetSpec, Network};
use evojit_jit::ctrnn::{CtrnnBackend, CtrnnCompiler};
use evojit_jit::settings::JitSettings;

const TRIALS: usize = 16;
const INPUTS: usize = 16;
const OUTPUTS: usize = 2;

fn params(t: ControllerType, neurons: usize) -> NetParams {
    let spec = NetSpec::new(t, INPUTS, neurons - OUTPUTS, OUTPUTS);
    let genes: Vec<f64> = (0..spec.num_genes()).map(|i| (i as f64 * 0.618_034).fract()).collect();
    NetParams::from_genome(&spec, &genes).expect("valid genome")
}

fn inputs(trial: usize) -> Vec<f32> {
    (0..INPUTS).map(|k| ((trial * 5 + k * 3) % 17) as f32 / 16.0).collect()
}

fn step_benches(c: &mut Criterion) {
    let cranelift = JitSettings { single_pass: false, x86: false, ..JitSettings::default() };
    let mut compilers =
        vec![("cranelift", CtrnnCompiler::with(&cranelift, 4).expect("host supported"))];
    let x86 = CtrnnCompiler::new().expect("host supported");
    if x86.backend() == CtrnnBackend::Avx2 {
        compilers.push(("x86", x86));
    }
    let mut g = c.benchmark_group("ctrnn");
    g.warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(TRIALS as u64));
    for t in ControllerType::NETWORKS {
        for neurons in [3, 10, 20, 30] {
            let p = params(t, neurons);
            let id = |b: &str| BenchmarkId::new(format!("{}/{neurons}", t.name()), b);

            let net = Network::new(p.clone());
            let xs: Vec<Vec<f32>> = (0..TRIALS).map(inputs).collect();
            let mut states: Vec<_> = (0..TRIALS).map(|_| net.state()).collect();
            let mut out = vec![0.0; OUTPUTS];
            g.bench_function(id("nalgebra"), |b| {
                b.iter(|| {
                    for (s, x) in states.iter_mut().zip(&xs) {
                        net.step(s, x, &mut out);
                    }
                    black_box(&out);
                })
            });

            for (name, compiler) in &compilers {
                let jit = compiler.compile(&p).expect("compiles");
                let mut batch = jit.batch(TRIALS);
                for (t, x) in xs.iter().enumerate() {
                    batch.set_inputs(t, x);
                }
                g.bench_function(id(name), |b| b.iter(|| jit.step(black_box(&mut batch))));
            }
        }
    }
    g.finish();

    let mut g = c.benchmark_group("ctrnn_compile");
    g.warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    for neurons in [3, 10, 30] {
        let p = params(ControllerType::CtrnnFR, neurons);
        for (name, compiler) in &compilers {
            g.bench_function(format!("CtrnnFR/{neurons}/{name}"), |b| {
                b.iter(|| compiler.compile(black_box(&p)).expect("compiles"))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, step_benches);
criterion_main!(benches);
