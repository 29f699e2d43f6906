//! Tree GP in the engine: primitive-set validation, creation and variation within limits
//! and head rules, the expression interpreter's two paths, control-program semantics, model
//! files, and thread-count independence of the generational algorithm.

use evojit_engine::cases::Cases;
use evojit_engine::edge::f32_edges_and;
use evojit_engine::fitness::FitnessSpec;
use evojit_engine::isa::Op;
use evojit_engine::machine::Kind;
use evojit_engine::tree::control::{self, World};
use evojit_engine::tree::create::{self, Method};
use evojit_engine::tree::genome::{Limits, Node, Tree, TreeError};
use evojit_engine::tree::primitives::{Function, FunctionKind, PrimitiveSet};
use evojit_engine::tree::variation::{
    PointMutation, SubtreeCrossover, SubtreeMutation, TreeOperators, TreeVariation,
};
use evojit_engine::tree::{
    ExprObjective, Postfix, TreeEvolution, TreeInterpreter, TreeModel, TreeParams,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn expr_set() -> PrimitiveSet {
    PrimitiveSet::expression(
        &Kind::F32.ops(),
        vec!["x".into(), "y".into()],
        vec![0.0, 1.0, -2.5, 0.5],
    )
}

fn sets() -> Vec<PrimitiveSet> {
    vec![expr_set(), PrimitiveSet::box_pushing()]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Creation and every operator keep trees well formed, within the limits and obeying the
    /// head rule, over generations of offspring of offspring.
    #[test]
    fn operators_keep_limits_and_head(seed in any::<u64>(), size in 7usize..160, depth in 1usize..16) {
        for set in sets() {
            let limits = Limits { max_size: size, max_depth: depth };
            prop_assert!(limits.validate(&set).is_ok());
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut pop = create::ramped_half_and_half(&set, &limits, 12, 1, 6, &mut rng);
            let ops = TreeOperators { limits, mutation_rate: 0.7, ..TreeOperators::default() };
            for _ in 0..6 {
                for t in &pop {
                    prop_assert_eq!(t.check_limits(&set, &limits), Ok(()), "{}", t.to_sexpr(&set));
                }
                let mut next = Vec::new();
                for k in 0..pop.len() / 2 {
                    let (a, b) = ops.vary(&pop[2 * k], &pop[2 * k + 1], &set, &mut rng);
                    next.push(SubtreeMutation { limits, max_depth: 4 }.mutate(&a, &set, &mut rng));
                    next.push(PointMutation.mutate(&b, &set, &mut rng));
                    let (c, d) = SubtreeCrossover { limits, function_rate: 0.9 }.vary(&a, &b, &set, &mut rng);
                    next.push(c);
                    next.push(d);
                }
                next.truncate(12);
                pop = next;
            }
        }
    }

    /// The scalar and batched interpreter paths agree bit for bit (NaN == NaN).
    #[test]
    fn interpreter_paths_agree(seed in any::<u64>(), n in 1usize..200) {
        let set = expr_set();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let edge: [f32; 10] = f32_edges_and([-1e-40, 3.5]);
        let xs: Vec<f32> = (0..n).map(|i| edge[i % edge.len()] * if i % 3 == 0 { 1.0 } else { 0.7 }).collect();
        let ys: Vec<f32> = (0..n).map(|i| edge[(i * 7 + 3) % edge.len()]).collect();
        let cases = Cases::new(vec![xs.clone(), ys], xs).unwrap();
        let limits = Limits::default();
        for t in create::ramped_half_and_half(&set, &limits, 20, 1, 7, &mut rng) {
            let p = Postfix::new(&t, &set).unwrap();
            let a = p.predict_scalar(&cases);
            let b = p.predict_batched(&cases);
            for (u, v) in a.iter().zip(&b) {
                prop_assert!(u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()));
            }
            let spec = FitnessSpec::scaled_mse();
            let (s1, s2) = (p.sums_scalar(&cases, &spec), p.sums_batched(&cases, &spec));
            for (l1, l2) in s1.lanes().iter().zip(s2.lanes()) {
                for (u, v) in l1.iter().zip(l2) {
                    prop_assert!(u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()));
                }
            }
        }
    }
}

#[test]
fn head_rule_holds_for_box_pushing() {
    let set = PrimitiveSet::box_pushing();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for t in create::ramped_half_and_half(&set, &Limits::default(), 200, 1, 6, &mut rng) {
        let head = t.token(0, &set);
        assert!(head == "box_where" || head == "goal_where", "head {head}");
        assert!(t.len() <= 150 && t.depth(&set) <= 15);
    }
    // Full trees of six-argument functions are cut at the size limit, never beyond.
    let t = Tree::new(create::generate(&set, Method::Full, 15, 150, true, &mut rng).unwrap());
    assert!(t.len() <= 150 && t.len() > 100, "{}", t.len());
}

#[test]
fn invalid_sets_and_limits_name_the_field() {
    let mut s = PrimitiveSet::box_pushing();
    s.head = vec!["jump".into()];
    let e = s.validate().unwrap_err();
    assert_eq!(e.field, "head[0]");
    assert!(e.to_string().contains("'jump' is not a primitive"), "{e}");

    let mut s = expr_set();
    s.functions[0].arity = 3;
    assert_eq!(s.validate().unwrap_err().field, "functions[0].arity");

    let mut s = expr_set();
    s.functions.push(Function { name: "prog2".into(), arity: 2, kind: FunctionKind::Seq });
    assert_eq!(s.validate().unwrap_err().field, "functions[11].kind");

    let mut s = expr_set();
    s.constants[2] = f32::NAN;
    assert_eq!(s.validate().unwrap_err().field, "constants[2]");

    let mut s = expr_set();
    s.terminals[1] = "add".into();
    assert!(s.validate().unwrap_err().rule.contains("used twice"));

    let e =
        Limits { max_size: 6, max_depth: 15 }.validate(&PrimitiveSet::box_pushing()).unwrap_err();
    assert_eq!(e.field, "max_size");
    assert!(Limits { max_size: 7, max_depth: 1 }.validate(&PrimitiveSet::box_pushing()).is_ok());
}

#[test]
fn interpreter_uses_the_machine_semantics() {
    let set = expr_set();
    let f =
        |name: &str| Node::Func(set.functions.iter().position(|f| f.name == name).unwrap() as u16);
    let x = Node::Term(0);
    // (div x #0): protected division by zero is 1.
    let t = Tree::new(vec![f("div"), x, Node::Const(0)]);
    let cases = Cases::new(vec![vec![5.0, f32::NAN], vec![0.0, 0.0]], vec![]).unwrap();
    let p = Postfix::new(&t, &set).unwrap();
    assert_eq!(p.predict_scalar(&cases)[0], 1.0);
    assert!(p.predict_scalar(&cases)[1] == 1.0);
    // (sub (log #0) (aq x #2)) = log-protected 0 - 5/sqrt(1 + 6.25).
    let t = Tree::new(vec![f("sub"), f("log"), Node::Const(0), f("aq"), x, Node::Const(2)]);
    let p = Postfix::new(&t, &set).unwrap();
    assert_eq!(p.predict_scalar(&cases)[0], 0.0 - 5.0 / (1.0f32 + 2.5 * 2.5).sqrt());
    assert_eq!(p.stack, 3);
    // Not a tree: a function missing an argument.
    assert!(Postfix::new(&Tree::new(vec![f("add"), x]), &set).is_err());
}

/// A world whose sensors are a function of the step count, logging its actions.
struct Log {
    steps: usize,
    acts: Vec<(usize, usize)>,
}

impl World for Log {
    fn sense(&self, sensor: usize) -> usize {
        (self.steps * 7 + sensor * 3) % 6
    }
    fn act(&mut self, action: usize, node: usize) {
        self.steps += 1;
        self.acts.push((action, node));
    }
}

#[test]
fn control_program_restarts_at_the_head() {
    let set = PrimitiveSet::box_pushing();
    // (goal_where mf tl tr (prog2 mf tl) (if_box_ahead tr mf) tl)
    let (ib, gw, p2) = (Node::Func(0), Node::Func(2), Node::Func(3));
    let (mf, tl, tr) = (Node::Term(0), Node::Term(1), Node::Term(2));
    let t = Tree::new(vec![gw, mf, tl, tr, p2, mf, tl, ib, tr, mf, tl]);
    let mut w = Log { steps: 0, acts: vec![] };
    assert_eq!(control::run_trial(&t, &set, &mut w, 10).unwrap(), 10);
    // Sensor 2 (goal_where) at step s reads (7s + 6) % 6 = s % 6... computed by hand:
    let mut expect = Vec::new();
    let mut s = 0;
    while expect.len() < 10 {
        match (s * 7 + 6) % 6 {
            0 => expect.push((0, 1)),
            1 => expect.push((1, 2)),
            2 => expect.push((2, 3)),
            3 => {
                expect.push((0, 5));
                if expect.len() < 10 {
                    expect.push((1, 6));
                }
            }
            4 => expect.push(if (s * 7) % 6 == 0 { (2, 8) } else { (0, 9) }),
            _ => expect.push((1, 10)),
        }
        s = expect.len();
    }
    assert_eq!(w.acts, expect);
    // Not a control set.
    assert!(control::run_trial(&t, &expr_set(), &mut w, 10).is_err());
}

#[test]
fn model_files_round_trip_and_reject_bad_input() {
    let set = expr_set();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let t = create::ramped_half_and_half(&set, &Limits::default(), 4, 3, 5, &mut rng).remove(3);
    let text = TreeModel::new(&set, &t, Some((0.5, 2.0))).to_json();
    let (m, back) = TreeModel::from_json(&text, "m.json").unwrap();
    assert_eq!(back, t);
    assert_eq!(m.scale, Some((0.5, 2.0)));
    let bad = |from: &str, to: &str, field: &str| {
        let e = TreeModel::from_json(&text.replacen(from, to, 1), "m.json").unwrap_err();
        assert!(e.to_string().starts_with(&format!("m.json: {field}")), "{e}");
    };
    bad("\"version\": 1", "\"version\": 7", "version");
    bad("\"representation\": \"expression\"", "\"representation\": \"control\"", "representation");
    bad("\"nodes\": [", "\"nodes\": [\"zz\", ", "nodes[0]");
    bad("\"nodes\": [", "\"nodes\": [\"#99\", ", "nodes[0]");
    bad("\"nodes\": [", "\"nodes\": [\"x\", ", "nodes");
    bad("\"format\"", "\"formt\"", "(json)");
    bad("\"terminals\": [", "\"terminals\": [\"add\", ", "primitive_set.terminals[0]");
    let e = TreeModel::from_json("{", "m.json").unwrap_err();
    assert_eq!(e.field, "(json)");
}

#[test]
fn coefficients_are_kept_by_variation_and_model_files() {
    let set = expr_set();
    let limits = Limits::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let mut pop = create::ramped_half_and_half(&set, &limits, 16, 2, 6, &mut rng);
    for t in &mut pop {
        t.lift_constants(&set);
    }
    let with_coefs = pop.iter().filter(|t| !t.coefficients().is_empty()).count();
    assert!(with_coefs > 4, "{with_coefs} trees with coefficients");
    let ops = TreeOperators {
        limits,
        mutation_rate: 1.0,
        point_rate: 1.0,
        coefficients: true,
        ..TreeOperators::default()
    };
    let mut perturbed = 0;
    for _ in 0..10 {
        let mut next = Vec::new();
        for k in 0..pop.len() / 2 {
            let (a, b) = ops.vary(&pop[2 * k], &pop[2 * k + 1], &set, &mut rng);
            next.extend([a, b]);
        }
        for t in &next {
            assert!(t.check_limits(&set, &limits).is_ok());
            assert!(!t.nodes.iter().any(|n| matches!(n, Node::Const(_))), "{}", t.to_sexpr(&set));
            perturbed += t.coefficients().iter().filter(|c| !set.constants.contains(c)).count();
        }
        pop = next;
    }
    assert!(perturbed > 0, "point mutation perturbs coefficients");
    // The model file keeps every coefficient's bits; the s-expression prints the values.
    let mut t = pop.into_iter().find(|t| !t.coefficients().is_empty()).unwrap();
    let mut values = t.coefficients();
    values[0] = 0.1f32 + 1e-7;
    t.set_coefficients(&values);
    assert!(t.to_sexpr(&set).contains(&format!("{:?}", values[0])));
    let text = TreeModel::new(&set, &t, None).to_json();
    let (_, back) = TreeModel::from_json(&text, "m.json").unwrap();
    assert_eq!(back, t);
    let token = format!("\"#={:?}\"", values[0]);
    assert!(text.contains(&token), "{text}");
    for bad in ["\"#=inf\"", "\"#=x\"", "\"#=\""] {
        let e = TreeModel::from_json(&text.replacen(&token, bad, 1), "m.json").unwrap_err();
        assert!(e.to_string().contains("a coefficient is #= and a finite number"), "{e}");
    }
    // Interpreter: a coefficient is its value, exactly like a table constant of that value.
    let xs: Vec<f32> = (0..100).map(|i| i as f32 * 0.37 - 9.0).collect();
    let cases = Cases::new(vec![xs.clone(), xs.clone()], xs).unwrap();
    let p = Postfix::new(&t, &set).unwrap();
    let (a, b) = (p.predict_scalar(&cases), p.predict_batched(&cases));
    assert!(a.iter().zip(&b).all(|(u, v)| u.to_bits() == v.to_bits() || u.is_nan() && v.is_nan()));
    // Coefficients have no place in control trees.
    let bp = PrimitiveSet::box_pushing();
    let mut ctl = create::ramped_half_and_half(&bp, &limits, 1, 2, 3, &mut rng).remove(0);
    assert!(ctl.check(&bp).is_ok());
    let last = ctl.len() - 1;
    ctl.nodes[last] = Node::coef(1.0);
    assert_eq!(ctl.check(&bp), Err(TreeError::ConstInControl { index: last }));
}

fn run(threads: usize) -> (Vec<Tree>, Vec<u64>) {
    let set = PrimitiveSet::expression(
        &[Op::Add, Op::Sub, Op::Mul, Op::Div],
        vec!["x".into()],
        vec![1.0, 2.0],
    );
    let xs: Vec<f32> = (0..64).map(|i| i as f32 / 16.0 - 2.0).collect();
    let ys: Vec<f32> = xs.iter().map(|x| x * x * x + x * x + x).collect();
    let cases = Cases::new(vec![xs], ys).unwrap();
    let interp = TreeInterpreter::default();
    let obj = ExprObjective::new(&interp, &cases, FitnessSpec::scaled_mse());
    let params = TreeParams { population: 200, ..TreeParams::default() };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut evo = TreeEvolution::new(params, set, 42, &obj).unwrap();
        let first = evo.best().1;
        for _ in 0..15 {
            evo.step(&obj);
        }
        assert!(evo.best().1 <= first);
        assert!(
            evo.best().1 < 1e-3 * first.max(1e-9) || evo.best().1 < 1e-6,
            "{} from {first}",
            evo.best().1
        );
        (evo.population.clone(), evo.errors.iter().map(|e| e.to_bits()).collect())
    })
}

#[test]
fn generational_run_is_the_same_whatever_the_thread_count() {
    assert_eq!(run(1), run(3));
}
