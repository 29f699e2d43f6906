//! Code memory of compiled trees is returned when the last compiled tree of a batch goes
//! (a separate test binary: the live-batch counter is process-wide).

use evojit_engine::cases::Cases;
use evojit_engine::fitness::{FitnessSpec, TargetStats};
use evojit_engine::isa::Op;
use evojit_engine::tree::create;
use evojit_engine::tree::expr::TreeEvaluator;
use evojit_engine::tree::genome::{Limits, Tree};
use evojit_engine::tree::primitives::PrimitiveSet;
use evojit_jit::arena::live_batches;
use evojit_jit::tree::{ControlCompiler, TreeJit};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[test]
fn compiled_trees_free_their_code() {
    let before = live_batches();
    let set = PrimitiveSet::box_pushing();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let trees = create::ramped_half_and_half(&set, &Limits::default(), 50, 2, 6, &mut rng);
    let refs: Vec<&Tree> = trees.iter().collect();
    let compiler = ControlCompiler::new().unwrap();
    for _ in 0..20 {
        let batch = compiler.compile_batch(&set, &refs).unwrap();
        assert_eq!(live_batches(), before + 1);
        let first = batch.into_iter().next().unwrap();
        // One program keeps the batch alive.
        assert_eq!(live_batches(), before + 1);
        drop(first);
        assert_eq!(live_batches(), before);
    }
    // Expression trees: scoring compiles and frees within the call.
    let set = PrimitiveSet::expression(&[Op::Add, Op::Mul, Op::Sin], vec!["x".into()], vec![1.0]);
    let trees = create::ramped_half_and_half(&set, &Limits::default(), 40, 2, 6, &mut rng);
    let refs: Vec<&Tree> = trees.iter().collect();
    let cases = Cases::new(vec![(0..500).map(|i| i as f32).collect()], vec![0.0; 500]).unwrap();
    let jit = TreeJit::new();
    for _ in 0..5 {
        jit.score(&set, &refs, &cases, &TargetStats::of(&cases), &FitnessSpec::scaled_mse());
        assert_eq!(live_batches(), before);
    }
}
