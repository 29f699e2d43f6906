//! Criterion bench `tree`: tree GP through the JIT against the tree interpreter.
//!
//! * `tree-expr/<backend>`: fused scaled-MSE fitness of 32 random expression trees (ramped
//!   half-and-half, at most 150 nodes, `+ − × ÷ sin cos exp log sqrt abs aq`) over 10 000
//!   cases: the batched interpreter, the JIT including translation and compilation
//!   (`TreeJit::score`), and the same compiled code alone (what `TreeJit::score` compiles:
//!   the settings for one call on 10 000 cases). Throughput: tree nodes × cases. The same
//!   workload against Operon: `scripts/operon/eval_rate.sh`.
//! * `tree-control/step`: 100 steps of a 150-node box-pushing control program through its
//!   compiled step function, sensor outcomes varying per step. Throughput: steps.
//!
//! `cargo bench -p evojit-benches --bench tree` (about half a minute). One rayon thread, so
//! that both backends are timed on the same single core.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use evojit_engine::fitness::{FitnessSpec, TargetStats};
use evojit_engine::tree::create::{self, Method};
use evojit_engine::tree::expr::{TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::Tree;
use evojit_engine::tree::primitives::PrimitiveSet;
use evojit_jit::linear::evaluator::fused_entry;
use evojit_jit::tree::expr::{machine_for, translate_instrs};
use evojit_jit::tree::{ControlCompiler, TreeJit};
use evojit_jit::workload::{self, Xoshiro256PlusPlus};
use rand::{RngExt, SeedableRng};

const CASES: usize = 10_000;

fn expr(c: &mut Criterion) {
    let (set, trees, cases) = workload::expression_trees(32, CASES, 11);
    let refs: Vec<&Tree> = trees.iter().collect();
    let nodes: usize = trees.iter().map(Tree::len).sum();
    let target = TargetStats::of(&cases);
    let spec = FitnessSpec::scaled_mse();
    let interp = TreeInterpreter::default();
    let jit = TreeJit::new();
    let machine = machine_for(&set).unwrap();
    let codes: Vec<_> =
        trees.iter().map(|t| translate_instrs(t, &set, &machine).unwrap()).collect();
    let code_refs: Vec<&[_]> = codes.iter().map(Vec::as_slice).collect();
    let compiled =
        jit.jit.compile_for_cases::<f32>(&machine, &code_refs, fused_entry(&spec), CASES).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut g = c.benchmark_group("tree-expr");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements((nodes * CASES) as u64));
    g.bench_function("interp", |b| {
        b.iter(|| pool.install(|| black_box(interp.score(&set, &refs, &cases, &target, &spec))))
    });
    g.bench_function("jit-with-compile", |b| {
        b.iter(|| pool.install(|| black_box(jit.score(&set, &refs, &cases, &target, &spec))))
    });
    g.bench_function("jit-run", |b| {
        b.iter(|| {
            for p in &compiled {
                black_box(p.sums(&cases));
            }
        })
    });
    g.finish();
}

fn control(c: &mut Criterion) {
    let set = PrimitiveSet::box_pushing();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let tree = Tree::new(create::generate(&set, Method::Full, 15, 150, true, &mut rng).unwrap());
    assert!(tree.len() > 140, "a program of about 150 nodes ({})", tree.len());
    let prog = ControlCompiler::new().unwrap().compile(&set, &tree).unwrap();
    let sensors: Vec<[u32; 3]> = (0..100)
        .map(|_| [rng.random_range(0..2), rng.random_range(0..6), rng.random_range(0..6)])
        .collect();
    let mut g = c.benchmark_group("tree-control");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements(100));
    g.bench_function(format!("step-{}-nodes", tree.len()), |b| {
        b.iter(|| {
            let mut state = 0;
            for s in &sensors {
                state = prog.step(black_box(state), black_box(s));
            }
            state
        })
    });
    g.finish();
}

criterion_group!(benches, expr, control);
criterion_main!(benches);
