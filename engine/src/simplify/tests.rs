//! The simplifier's rules on hand-made expressions, and the property that matters: the printed
//! formula, parsed back by [`crate::data::Expr`], predicts what the exact program or tree
//! predicts, over random programs and trees.

use proptest::prelude::*;

use super::build::apply;
use super::*;
use crate::cases::Cases;
use crate::data::Expr;
use crate::isa::Op;
use crate::model::Model;
use crate::tree::Postfix;
use crate::tree::create::{Method, generate};

fn names(n: usize) -> Vec<String> {
    ["x", "y", "z", "w"].iter().take(n).map(|s| s.to_string()).collect()
}

fn v(k: usize) -> Sym {
    Sym::Var(k)
}

fn n(c: f64) -> Sym {
    Sym::Num(c)
}

fn show(e: Sym) -> String {
    to_formula(&simplify(&e), &names(3))
}

#[test]
fn like_terms_collect_and_identities_go() {
    assert_eq!(show(Sym::Add(vec![v(0), v(0)])), "2*x");
    assert_eq!(show(Sym::Mul(vec![n(2.0), Sym::Mul(vec![n(3.0), v(0)])])), "6*x");
    assert_eq!(show(Sym::Mul(vec![v(0), n(1.0)])), "x");
    assert_eq!(show(Sym::Add(vec![v(0), n(0.0)])), "x");
    let neg = |e| Sym::Mul(vec![n(-1.0), e]);
    assert_eq!(show(neg(neg(v(1)))), "y");
    assert_eq!(show(Sym::Mul(vec![v(0), v(0), v(1)])), "x^2*y");
    assert_eq!(show(Sym::Mul(vec![v(0), Sym::Pow(Box::new(v(0)), -1.0)])), "1");
    assert_eq!(show(Sym::Add(vec![v(0), neg(v(0))])), "0");
    // Coefficients within f32 precision of ±1 print as none.
    assert_eq!(show(Sym::Mul(vec![n(1.0 + 1e-9), v(0)])), "x");
    assert_eq!(show(Sym::Add(vec![v(1), Sym::Mul(vec![n(-1.0 - 1e-9), v(0)])])), "-x + y");
}

#[test]
fn constant_chains_fold() {
    // ((x + 1) - 1.5) + 2, then * 2 * 0.5: the `+ c` chain a linear program leaves behind.
    let mut e = v(0);
    for c in [1.0, -1.5, 2.0] {
        e = apply(Op::Add, e, n(c));
    }
    e = apply(Op::Mul, apply(Op::Mul, e, n(2.0)), n(0.5));
    assert_eq!(show(e), "x + 1.5");
    // 2*(x - y) + 3*y: distribution lets like terms meet.
    let e = Sym::Add(vec![
        Sym::Mul(vec![n(2.0), apply(Op::Sub, v(0), v(1))]),
        Sym::Mul(vec![n(3.0), v(1)]),
    ]);
    assert_eq!(show(e), "2*x + y");
}

#[test]
fn protected_operations_read_as_algebra() {
    // sqrt|(x - y)² + z²| is a plain square root: its argument cannot be negative.
    let d = apply(Op::Sub, v(0), v(1));
    let e = apply(
        Op::Sqrt,
        apply(Op::Add, apply(Op::Mul, d.clone(), d), apply(Op::Mul, v(2), v(2))),
        n(0.0),
    );
    let s = show(e);
    assert!(s.starts_with("sqrt(") && !s.contains("abs"), "{s}");
    assert_eq!(show(apply(Op::Aq, v(0), v(1))), "x/sqrt(y^2 + 1)");
    assert_eq!(show(apply(Op::Div, v(0), apply(Op::Mul, v(1), v(2)))), "x/(y*z)");
    assert_eq!(show(apply(Op::Log, apply(Op::Exp, v(0), n(0.0)), n(0.0))), "x");
    // Constant subterms fold with the machine's own protected arithmetic: 1/0 = 1.
    assert_eq!(show(apply(Op::Add, v(0), apply(Op::Div, n(1.0), n(0.0)))), "x + 1");
}

#[test]
fn printed_formula_parses_to_the_same_values() {
    let e = Sym::Add(vec![
        Sym::Mul(vec![n(-2.5), Sym::Pow(Box::new(v(0)), 3.0), Sym::Pow(Box::new(v(1)), -2.0)]),
        Sym::Call(Fun::Cos, Box::new(Sym::Add(vec![v(2), n(-1.0)]))),
        Sym::Pow(Box::new(Sym::Add(vec![v(0), v(2)])), -0.5),
        n(1e-9),
    ]);
    let s = simplify(&e);
    let text = to_formula(&s, &names(3));
    let parsed = Expr::parse(&text, &names(3)).unwrap();
    for p in [[1.5, -0.7, 2.0], [0.3, 2.0, 0.9]] {
        let (a, b) = (e.eval(&p), parsed.eval(&p));
        assert!((a - b).abs() <= 1e-6 * a.abs().max(1.0), "{text}: {a} vs {b}");
    }
}

/// Inputs in [-2, 2], away from the guard points of protected division and log.
fn columns(inputs: usize, rows: usize, seed: u64) -> Vec<Vec<f64>> {
    use rand::RngExt;
    let mut rng = crate::init::rng(seed);
    (0..inputs).map(|_| (0..rows).map(|_| rng.random_range(-2.0..2.0)).collect()).collect()
}

/// Does the stored formula predict what the model predicts? The program runs in f32 (with
/// the machine's transcendental approximations) and the formula in f64, so they differ by
/// rounding amplified through the program: near a pole or under a large sine argument without
/// bound. Such cases are recognised by the exact, unsimplified translation (`exact`, also in
/// f64) disagreeing with the program, and left out; on every other case the simplified
/// formula must agree with the program to the same relative 1e-3 (of the larger magnitude,
/// or of 1), far above f32 rounding of these small programs and far below the size of a
/// wrong rewrite. Returns how many cases were compared and on how many the exact
/// translation is finite.
fn agree(
    formula: &str,
    exact: &Sym,
    vars: &[String],
    predictions: &[f64],
    cols: &[Vec<f64>],
) -> Result<(usize, usize), TestCaseError> {
    let parsed = Expr::parse(formula, vars)
        .map_err(|e| TestCaseError::fail(format!("'{formula}' does not parse: {e}")))?;
    // NaN agrees with NaN and an infinity with itself: a program that is NaN everywhere has
    // the formula `0/0`.
    let close = |a: f64, b: f64| {
        (a.is_nan() && b.is_nan())
            || a == b
            || (a - b).abs() <= 1e-3 * a.abs().max(b.abs()).max(1.0)
    };
    let (mut compared, mut finite) = (0, 0);
    let mut row = vec![0.0; vars.len()];
    for (case, &p) in predictions.iter().enumerate() {
        for (slot, col) in row.iter_mut().zip(cols) {
            *slot = col[case];
        }
        let e = exact.eval(&row);
        finite += e.is_finite() as usize;
        if !close(e, p) {
            continue;
        }
        let f = parsed.eval(&row);
        prop_assert!(close(f, p), "case {case} {row:?}: formula {f}, program {p}\n{formula}");
        compared += 1;
    }
    Ok((compared, finite))
}

const OPS: [Op; 7] = [Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Aq, Op::Sin, Op::Cos];

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn simplified_program_predicts_like_the_program(
        seed in any::<u64>(),
        len in 1usize..24,
        a in -3.0f64..3.0,
        b in -3.0f64..3.0,
    ) {
        let vars = names(3);
        let constants: Vec<f32> = (0..16).map(|k| k as f32 * 0.5 - 4.0).collect();
        let mut machine = MachineSpec::float(vars.clone(), vec!["out".into()], constants);
        machine.ops = OPS.to_vec();
        let mut rng = crate::init::rng(seed);
        let program = crate::init::random_program(&machine, len, len, &mut rng);
        let model = Model::new(machine, &program, Some((a, b)), serde_json::Value::Null);
        let cols = columns(3, 64, seed ^ 1);
        let predictions = model.predict_f64(&cols).unwrap();
        let formula = model.simplified.clone().expect("small programs have a formula");
        let exact = scaled(program_sym(&program, &model.machine, 0).unwrap(), Some((a, b)));
        let (compared, finite) = agree(&formula, &exact, &vars, &predictions, &cols)?;
        // A program that its own exact f64 translation does not follow on most cases is
        // ill-conditioned (e.g. `sin` of 1e14): nothing to learn about simplification there.
        // Rejected, not passed: proptest fails the test if rejections pile up.
        prop_assume!(2 * compared >= finite);
    }

    #[test]
    fn simplified_tree_predicts_like_the_tree(seed in any::<u64>(), depth in 1usize..7) {
        let vars = names(3);
        let constants: Vec<f32> = (0..8).map(|k| k as f32 - 3.5).collect();
        let mut ops = OPS.to_vec();
        ops.extend([Op::Sqrt, Op::Exp, Op::Log, Op::Abs]);
        let set = PrimitiveSet::expression(&ops, vars.clone(), constants);
        let mut rng = crate::init::rng(seed);
        let nodes = generate(&set, Method::Grow, depth, 200, false, &mut rng).unwrap();
        let tree = Tree::new(nodes);
        let cols = columns(3, 64, seed ^ 2);
        let cases = Cases::<f32>::from_f64(&cols, &[]).unwrap();
        let raw = Postfix::new(&tree, &set).unwrap().predict_scalar(&cases);
        let predictions: Vec<f64> = raw.iter().map(|&y| y as f64).collect();
        let formula = tree_formula(&tree, &set, None).expect("small trees have a formula");
        let exact = tree_sym(&tree, &set).unwrap();
        let (compared, finite) = agree(&formula, &exact, &vars, &predictions, &cols)?;
        // A program that its own exact f64 translation does not follow on most cases is
        // ill-conditioned (e.g. `sin` of 1e14): nothing to learn about simplification there.
        // Rejected, not passed: proptest fails the test if rejections pile up.
        prop_assume!(2 * compared >= finite);
    }
}

#[test]
fn small_integer_programs_simplify_exactly() {
    // + - * on small integers is exact in f32 and f64 alike, so every case must agree to the
    // last bit: this catches a wrong rewrite that a tolerance could hide.
    let vars = names(2);
    let constants: Vec<f32> = (0..8).map(|k| k as f32 - 3.0).collect();
    let mut machine = MachineSpec::float(vars.clone(), vec!["out".into()], constants);
    machine.ops = vec![Op::Add, Op::Sub, Op::Mul];
    let cols: Vec<Vec<f64>> =
        vec![vec![-2.0, -1.0, 0.0, 1.0, 2.0, 3.0], vec![3.0, -2.0, 1.0, 0.0, -1.0, 2.0]];
    let mut rng = crate::init::rng(7);
    for _ in 0..300 {
        let program = crate::init::random_program(&machine, 1, 10, &mut rng);
        let model = Model::new(machine.clone(), &program, None, serde_json::Value::Null);
        let predictions = model.predict_f64(&cols).unwrap();
        if predictions.iter().any(|p| p.abs() > 1e6) {
            continue; // beyond f32's exact integers
        }
        let formula = model.simplified.clone().unwrap();
        let parsed = Expr::parse(&formula, &vars).unwrap();
        for (case, p) in predictions.iter().enumerate() {
            let f = parsed.eval(&[cols[0][case], cols[1][case]]);
            assert_eq!(f, *p, "{formula} at case {case}");
        }
    }
}
