//! Differential checks of the tree backends: compiled expression trees against the tree
//! interpreter (predictions and fused fitness, bit for bit, NaN == NaN) and compiled control
//! programs against the control interpreter (the same actions, at the same nodes), over
//! random trees and their offspring, every primitive and edge values.

use evojit_engine::cases::Cases;
use evojit_engine::edge::f32_edges_and;
use evojit_engine::fitness::{FitnessSpec, Metric, TargetStats};
use evojit_engine::machine::Kind;
use evojit_engine::tree::control;
use evojit_engine::tree::create;
use evojit_engine::tree::expr::{Postfix, TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::{Limits, Node, Tree};
use evojit_engine::tree::primitives::PrimitiveSet;
use evojit_engine::tree::variation::{TreeOperators, TreeVariation};
use evojit_jit::JitEvaluator;
use evojit_jit::diff::same;
use evojit_jit::tree::diff::{HashedStream, mixed_control_set, same_score};
use evojit_jit::tree::expr::{machine_with_coefficients, translate_with};
use evojit_jit::tree::{ControlCompiler, TreeAuto, TreeJit};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::OnceLock;

const EDGE: [f32; 14] = f32_edges_and([-1e-40, f32::MIN_POSITIVE, 3.4e38, 0.5, -2.75, 100.0]);

fn expr_set(n_vars: usize) -> PrimitiveSet {
    let ops = Kind::F32.ops();
    let vars = (0..n_vars).map(|k| format!("x{k}")).collect();
    // Finite edge constants (set constants must be finite).
    let consts = EDGE.iter().copied().filter(|c| c.is_finite()).collect();
    PrimitiveSet::expression(&ops, vars, consts)
}

fn jit() -> &'static TreeJit {
    static JIT: OnceLock<TreeJit> = OnceLock::new();
    JIT.get_or_init(TreeJit::new)
}

fn cases(n: usize, vars: usize, seed: u64) -> Cases<f32> {
    let mut s = seed | 1;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let mut col = || -> Vec<f32> {
        (0..n)
            .map(|_| {
                let r = next();
                if r % 3 == 0 {
                    EDGE[(r >> 8) as usize % EDGE.len()]
                } else {
                    ((r >> 16) % 2000) as f32 / 250.0 - 4.0
                }
            })
            .collect()
    };
    let inputs = (0..vars).map(|_| col()).collect();
    let target = (0..n).map(|i| (i as f32 * 0.37).sin()).collect();
    Cases::new(inputs, target).unwrap()
}

/// `trees` and then the two offspring, bred by `ops`, of each pair `(k, n - 1 - k)` of its
/// first half.
fn with_offspring(
    mut trees: Vec<Tree>,
    ops: &TreeOperators,
    set: &PrimitiveSet,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<Tree> {
    let n = trees.len();
    for k in 0..n / 2 {
        let (a, b) = ops.vary(&trees[k], &trees[n - 1 - k], set, rng);
        trees.extend([a, b]);
    }
    trees
}

fn check_expr(set: &PrimitiveSet, trees: &[Tree], cases: &Cases<f32>) -> Result<(), TestCaseError> {
    let interp = TreeInterpreter::default();
    let refs: Vec<&Tree> = trees.iter().collect();
    let target = TargetStats::of(cases);
    for spec in [
        FitnessSpec::sae(),
        FitnessSpec { metric: Metric::Mse, linear_scaling: false },
        FitnessSpec::scaled_mse(),
    ] {
        let a = interp.score(set, &refs, cases, &target, &spec);
        let b = jit().score(set, &refs, cases, &target, &spec);
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            prop_assert!(same_score(x, y), "{spec:?} {}: {x:?} vs {y:?}", trees[k].to_sexpr(set));
        }
    }
    for t in trees.iter().take(6) {
        let want = Postfix::new(t, set).unwrap().predict_scalar(cases);
        let got = jit().predict(set, t, cases);
        for (c, (x, y)) in want.iter().zip(&got).enumerate() {
            prop_assert!(same(*x, *y), "{} case {c}: {x} vs {y}", t.to_sexpr(set));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Random trees and their offspring: the compiled trees score and predict exactly like
    /// the interpreter.
    #[test]
    fn expression_jit_matches_interpreter(seed in any::<u64>(), n in 1usize..300, vars in 1usize..4) {
        let set = expr_set(vars);
        let limits = Limits { max_size: 150, max_depth: 15 };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let trees = create::ramped_half_and_half(&set, &limits, 16, 1, 8, &mut rng);
        let ops = TreeOperators { limits, mutation_rate: 0.5, ..TreeOperators::default() };
        let trees = with_offspring(trees, &ops, &set, &mut rng);
        check_expr(&set, &trees, &cases(n, vars, seed))?;
    }

    /// The same with coefficient leaves (trees of a coefficient run, perturbed by point
    /// mutation, many distinct values per batch): compiled exactly like the interpreter.
    #[test]
    fn coefficient_trees_jit_matches_interpreter(seed in any::<u64>(), n in 1usize..300, vars in 1usize..4) {
        let set = expr_set(vars);
        let limits = Limits { max_size: 150, max_depth: 15 };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut trees = create::ramped_half_and_half(&set, &limits, 16, 1, 8, &mut rng);
        evojit_jit::tree::diff::lift_scaled(&set, &mut trees);
        let ops = TreeOperators {
            limits,
            mutation_rate: 1.0,
            point_rate: 1.0,
            coefficients: true,
            ..TreeOperators::default()
        };
        let trees = with_offspring(trees, &ops, &set, &mut rng);
        prop_assert!(trees.iter().all(|t| !t.nodes.iter().any(|n| matches!(n, Node::Const(_)))));
        check_expr(&set, &trees, &cases(n, vars, seed))?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// `--backend auto` decides per tree (node count × rows): whatever it compiles, it
    /// scores every tree exactly like the interpreter, like always compiling and like never
    /// compiling, on row counts on both sides of the model's crossover; and the trees
    /// interpreted are those the model declines.
    #[test]
    fn per_tree_auto_is_the_interpreter(seed in any::<u64>(), n in 1usize..1500, vars in 1usize..4) {
        let set = expr_set(vars);
        let limits = Limits { max_size: 60, max_depth: 10 };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let trees = create::ramped_half_and_half(&set, &limits, 24, 1, 6, &mut rng);
        let refs: Vec<&Tree> = trees.iter().collect();
        let cs = cases(n, vars, seed);
        let target = TargetStats::of(&cs);
        let spec = FitnessSpec::scaled_mse();
        let want = TreeInterpreter::default().score(&set, &refs, &cs, &target, &spec);
        let auto = TreeAuto::new();
        let all = TreeAuto::with_model(JitEvaluator::new(), 0, 0);
        let none = TreeAuto::with_model(JitEvaluator::new(), u64::MAX, 0);
        for (name, e) in [("auto", &auto), ("all", &all), ("none", &none)] {
            let got = e.score(&set, &refs, &cs, &target, &spec);
            for (k, (x, y)) in want.iter().zip(&got).enumerate() {
                prop_assert!(same_score(x, y), "{name} {}: {x:?} vs {y:?}", trees[k].to_sexpr(&set));
            }
        }
        // The JIT compiles each distinct translation once.
        let picked = trees.iter().filter(|t| auto.should_compile(t.len(), n)).count() as u64;
        let stats = auto.stats();
        prop_assert_eq!(stats.interpreted, trees.len() as u64 - picked);
        prop_assert!(stats.compiled <= picked && (stats.compiled > 0) == (picked > 0));
        prop_assert_eq!(none.stats().compiled, 0);
        prop_assert_eq!(all.stats().interpreted, 0);
    }

    /// Every instruction of a translation is effective: the evaluators hand translations to
    /// the JIT as effective code, skipping the linear analysis.
    #[test]
    fn translations_are_effective_code(seed in any::<u64>(), vars in 1usize..4) {
        let set = expr_set(vars);
        let limits = Limits { max_size: 150, max_depth: 15 };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut trees = create::ramped_half_and_half(&set, &limits, 32, 1, 8, &mut rng);
        evojit_jit::tree::diff::lift_scaled(&set, &mut trees[16..]);
        let refs: Vec<&Tree> = trees.iter().collect();
        let (machine, coefs) = machine_with_coefficients(&set, &refs).unwrap().unwrap();
        for t in &trees {
            let code = translate_with(t, &set, &machine, &coefs).unwrap();
            let live = evojit_engine::effective::mark(&code, &machine);
            prop_assert!(live.iter().all(|&l| l), "{}", t.to_sexpr(&set));
        }
    }
}

/// The default model interprets a one-node tree on a few hundred rows and compiles a
/// 41-node one there, and compiles both on 10 000 rows.
#[test]
fn per_tree_auto_splits_by_size_and_rows() {
    let auto = TreeAuto::new();
    assert!(!auto.should_compile(1, 400));
    assert!(auto.should_compile(41, 400));
    assert!(auto.should_compile(1, 10_000));
    assert!(!auto.should_compile(41, 100));
}

/// More distinct coefficients than one constant table holds: the JIT compiles the trees in
/// several tables and still scores them exactly like the interpreter.
#[test]
fn coefficients_beyond_one_table_split_the_batch() {
    let set = expr_set(1);
    let add = set.functions.iter().position(|f| f.name == "add").unwrap() as u16;
    let mul = set.functions.iter().position(|f| f.name == "mul").unwrap() as u16;
    // 700 trees of 16 distinct coefficients each: 11 200 values > 8192 table entries.
    let trees: Vec<Tree> = (0..700u32)
        .map(|j| {
            let mut nodes = Vec::new();
            for k in 0..16u32 {
                if k < 15 {
                    nodes.push(Node::Func(add));
                }
                nodes.extend([Node::Func(mul), Node::coef((j * 16 + k) as f32 * 0.001 - 3.0)]);
                nodes.push(Node::Term(0));
            }
            Tree::new(nodes)
        })
        .collect();
    assert!(trees.iter().all(|t| t.check(&set).is_ok()));
    let cs = cases(70, 1, 3);
    let refs: Vec<&Tree> = trees.iter().collect();
    let target = TargetStats::of(&cs);
    let spec = FitnessSpec { metric: Metric::Mse, linear_scaling: false };
    let a = TreeInterpreter::default().score(&set, &refs, &cs, &target, &spec);
    let own = TreeJit::new();
    let b = own.score(&set, &refs, &cs, &target, &spec);
    assert_eq!(own.stats().interpreted, 0, "every tree compiled");
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(same_score(x, y), "tree {k}: {x:?} vs {y:?}");
    }
}

#[test]
fn leaves_and_constants_keep_their_bits() {
    let set = expr_set(2);
    let mut trees: Vec<Tree> = vec![Tree::new(vec![Node::Term(0)]), Tree::new(vec![Node::Term(1)])];
    for c in 0..set.constants.len() as u16 {
        trees.push(Tree::new(vec![Node::Const(c)]));
        // A constant as the first operand of every binary and the argument of every unary.
        for f in 0..set.functions.len() as u16 {
            let mut nodes = vec![Node::Func(f), Node::Const(c)];
            if set.functions[f as usize].arity == 2 {
                nodes.push(Node::Term(0));
            }
            trees.push(Tree::new(nodes));
        }
    }
    // Every operation on every pair of edge values (inputs x0, x1 carry all pairs).
    let pairs: Vec<(f32, f32)> =
        EDGE.iter().flat_map(|&a| EDGE.iter().map(move |&b| (a, b))).collect();
    let cs = Cases::new(
        vec![pairs.iter().map(|p| p.0).collect(), pairs.iter().map(|p| p.1).collect()],
        vec![0.0; pairs.len()],
    )
    .unwrap();
    for f in 0..set.functions.len() as u16 {
        let mut nodes = vec![Node::Func(f), Node::Term(0)];
        if set.functions[f as usize].arity == 2 {
            nodes.push(Node::Term(1));
        }
        trees.push(Tree::new(nodes));
    }
    check_expr(&set, &trees, &cs).unwrap();
    // -0.0 as a whole tree stays -0.0.
    let negzero = set.constants.iter().position(|c| c.to_bits() == (-0.0f32).to_bits()).unwrap();
    let out = jit().predict(&set, &Tree::new(vec![Node::Const(negzero as u16)]), &cs);
    assert!(out.iter().all(|v| v.to_bits() == (-0.0f32).to_bits()));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Compiled control programs take exactly the interpreter's actions, at the same nodes.
    #[test]
    fn control_jit_matches_interpreter(seed in any::<u64>(), steps in 0usize..120, stop in proptest::option::of(0usize..60)) {
        let compiler = ControlCompiler::new().unwrap();
        for set in [PrimitiveSet::box_pushing(), mixed_control_set()] {
            let limits = Limits { max_size: 150, max_depth: 15 };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let trees = create::ramped_half_and_half(&set, &limits, 12, 1, 7, &mut rng);
            let ops = TreeOperators { limits, mutation_rate: 0.5, ..TreeOperators::default() };
            let trees = with_offspring(trees, &ops, &set, &mut rng);
            let refs: Vec<&Tree> = trees.iter().collect();
            let compiled = compiler.compile_batch(&set, &refs).unwrap();
            for (t, c) in trees.iter().zip(&compiled) {
                let stop = stop.unwrap_or(usize::MAX);
                let (mut w1, mut w2) = (HashedStream::new(seed, stop), HashedStream::new(seed, stop));
                let n1 = control::run_trial(t, &set, &mut w1, steps).unwrap();
                let n2 = c.run_trial(&mut w2, steps);
                prop_assert_eq!(n1, n2);
                prop_assert_eq!(&w1.log, &w2.log, "{}", t.to_sexpr(&set));
            }
        }
    }
}

#[test]
fn control_compile_rejects_non_control_trees() {
    let compiler = ControlCompiler::new().unwrap();
    let set = expr_set(1);
    let t = Tree::new(vec![Node::Term(0)]);
    assert!(compiler.compile(&set, &t).is_err());
    let set = PrimitiveSet::box_pushing();
    // Head rule broken: an action at the head.
    assert!(compiler.compile(&set, &t).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The fuzz targets' checks, on random bytes (so that they are built and run in CI).
    #[test]
    fn fuzz_checks_pass_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..1200)) {
        let e = evojit_jit::tree::diff::check_expr_bytes(&bytes);
        prop_assert!(e.is_ok(), "{:?}", e);
        let c = evojit_jit::tree::diff::check_control_bytes(&bytes);
        prop_assert!(c.is_ok(), "{:?}", c);
    }
}
