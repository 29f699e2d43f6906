//! Criterion bench `tree_generation`: scoring one generation of expression trees at the row
//! counts of a subsampled search, per backend: the batched tree interpreter, the tree JIT
//! (`TreeJit::score`, translation and compilation included) and `--backend auto`
//! (`TreeAuto::score`, which interprets a tree when its node count × rows is below its
//! break-even model). The trees: 256 ramped half-and-half trees of at most 50 nodes over
//! `+ − × ÷ sin cos exp log sqrt` and five variables (the shape of a Feynman run's
//! generation; the split by size and part on a real generation:
//! `cargo run --release -p evojit-jit --example tree_generation`, `docs/tree-jit.md`).
//! Throughput: trees.
//!
//! `cargo bench -p evojit-benches --bench tree_generation -- --warm-up-time 1
//! --measurement-time 3`. One rayon thread.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use evojit_engine::cases::Cases;
use evojit_engine::fitness::{FitnessSpec, TargetStats};
use evojit_engine::isa::Op;
use evojit_engine::tree::create;
use evojit_engine::tree::expr::{TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::{Limits, Tree};
use evojit_engine::tree::primitives::PrimitiveSet;
use evojit_jit::tree::{TreeAuto, TreeJit};
use evojit_jit::workload::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

const TREES: usize = 256;
const ROWS: [usize; 5] = [250, 500, 1000, 2000, 10_000];

fn generation(c: &mut Criterion) {
    let ops = [Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Sin, Op::Cos, Op::Exp, Op::Log, Op::Sqrt];
    let vars: Vec<String> = (0..5).map(|k| format!("x{k}")).collect();
    let set = PrimitiveSet::expression(&ops, vars, vec![0.5, 1.0, 2.0, -1.0]);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let limits = Limits { max_size: 50, max_depth: 10 };
    let trees = create::ramped_half_and_half(&set, &limits, TREES, 2, 5, &mut rng);
    let refs: Vec<&Tree> = trees.iter().collect();
    let spec = FitnessSpec::scaled_mse();
    let interp = TreeInterpreter::default();
    let (jit, auto) = (TreeJit::new(), TreeAuto::new());
    let backends: [(&str, &dyn TreeEvaluator); 3] =
        [("interp", &interp), ("jit", &jit), ("auto", &auto)];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut g = c.benchmark_group("tree-generation");
    g.sample_size(10).throughput(Throughput::Elements(TREES as u64));
    for rows in ROWS {
        let mut col = || (0..rows).map(|_| rng.random_range(0.5f32..4.0)).collect::<Vec<f32>>();
        let cases = Cases::new((0..5).map(|_| col()).collect(), col()).unwrap();
        let target = TargetStats::of(&cases);
        for (name, e) in backends {
            g.bench_with_input(BenchmarkId::new(name, rows), &rows, |b, _| {
                b.iter(|| pool.install(|| black_box(e.score(&set, &refs, &cases, &target, &spec))))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, generation);
criterion_main!(benches);
