//! Formula parser and evaluator.

use evojit_engine::data::Expr;
use evojit_engine::data::expr::sum_inv;
use proptest::prelude::*;

fn ev(src: &str, vars: &[&str], vals: &[f64]) -> f64 {
    Expr::parse(src, vars).unwrap_or_else(|e| panic!("{e}")).eval(vals)
}

#[test]
fn precedence_and_associativity() {
    assert_eq!(ev("2^3^2", &[], &[]), 512.0);
    assert_eq!(ev("(2^3)^2", &[], &[]), 64.0);
    assert_eq!(ev("-x^2", &["x"], &[3.0]), -9.0);
    assert_eq!(ev("(-x)^2", &["x"], &[3.0]), 9.0);
    assert_eq!(ev("x^-4", &["x"], &[2.0]), 1.0 / 16.0);
    assert_eq!(ev("2^-x^2", &["x"], &[1.0]), 0.5);
    assert_eq!(ev("10 - 4 - 3", &[], &[]), 3.0);
    assert_eq!(ev("64 / 4 / 2", &[], &[]), 8.0);
    assert_eq!(ev("1 + 2 * 3 ^ 2", &[], &[]), 19.0);
    assert_eq!(ev("2 * -3", &[], &[]), -6.0);
    assert_eq!(ev("y^2 / 2 - y", &["x", "y"], &[0.0, 4.0]), 4.0);
}

#[test]
fn literals() {
    assert_eq!(ev("3.141592653589793", &[], &[]), std::f64::consts::PI);
    assert_eq!(ev("0.3", &[], &[]), 0.3);
    assert_eq!(ev(".5 + 1e3 + 2.5E-1", &[], &[]), 1000.75);
}

#[test]
fn functions() {
    let x: f64 = 0.7;
    let cases: [(&str, f64); 7] = [
        ("sin(x)", x.sin()),
        ("cos(x)", x.cos()),
        ("tan(x)", x.tan()),
        ("exp(x)", x.exp()),
        ("log(x)", x.ln()),
        ("sqrt(x)", x.sqrt()),
        ("asinh(x)", x.asinh()),
    ];
    for (src, want) in cases {
        assert_eq!(ev(src, &["x"], &[x]), want, "{src}");
    }
    assert_eq!(ev("sum_inv(4)", &[], &[]), 1.0 + 1.0 / 2.0 + 1.0 / 3.0 + 1.0 / 4.0);
    assert_eq!(ev("sum_inv(x)", &["x"], &[3.6]), sum_inv(4.0));
    assert_eq!(sum_inv(1.0), 1.0);
    assert_eq!(sum_inv(0.0), 0.0);
    assert!(sum_inv(-2.0).is_nan());
    assert!((sum_inv(1e12) - (1e12f64.ln() + 0.5772156649015329)).abs() < 1e-9);
    assert_eq!(ev("sin(x)^2 * cos(x) - 1", &["x"], &[x]), x.sin().powf(2.0) * x.cos() - 1.0);
}

#[test]
fn variables_bind_by_position() {
    let e = Expr::parse("a - b", &["b", "a"]).unwrap();
    assert_eq!(e.eval(&[1.0, 10.0]), 9.0);
    assert_eq!(e.variables(), ["b".to_string(), "a".to_string()]);
}

fn parse_err(src: &str) -> (usize, String) {
    let e = Expr::parse(src, &["x", "y"]).expect_err(src);
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "multi-line: {msg}");
    assert!(msg.contains(&format!("position {}", e.position)), "{msg}");
    (e.position, msg)
}

#[test]
fn parse_errors_name_position() {
    assert_eq!(parse_err("x +").0, 4);
    assert_eq!(parse_err("x + * y").0, 5);
    let (p, m) = parse_err("x + z");
    assert_eq!(p, 5);
    assert!(m.contains("unknown variable 'z'") && m.contains("x, y"), "{m}");
    let (p, m) = parse_err("foo(x)");
    assert_eq!(p, 1);
    assert!(m.contains("unknown function 'foo'"), "{m}");
    let (p, m) = parse_err("sin(x");
    assert_eq!(p, 6);
    assert!(m.contains("')'"), "{m}");
    assert_eq!(parse_err("(x + y))").0, 8);
    assert_eq!(parse_err("x $ y").0, 3);
    assert_eq!(parse_err("x y").0, 3);
    assert!(parse_err("sin + 1").1.contains("needs an argument"));
    assert_eq!(parse_err("").0, 1);
    assert_eq!(parse_err("x^").0, 3);
}

/// Strategy for random formula strings over x and y.
fn formula() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("x".to_string()),
        Just("y".to_string()),
        (0u32..100).prop_map(|n| format!("{}", n as f64 / 10.0)),
    ];
    leaf.prop_recursive(4, 32, 2, |inner| {
        prop_oneof![
            (inner.clone(), prop::sample::select(vec!["+", "-", "*", "/", "^"]), inner.clone())
                .prop_map(|(a, op, b)| format!("({a}) {op} ({b})")),
            inner.clone().prop_map(|a| format!("-({a})")),
            (prop::sample::select(vec!["sin", "cos", "exp", "log", "sqrt", "asinh", "tan"]), inner)
                .prop_map(|(f, a)| format!("{f}({a})")),
        ]
    })
}

proptest! {
    /// Display gives a fully parenthesised form that parses back to the same tree and value.
    #[test]
    fn display_round_trip(src in formula(), x in -3.0f64..3.0, y in -3.0f64..3.0) {
        let e = Expr::parse(&src, &["x", "y"]).unwrap();
        let again = Expr::parse(&e.to_string(), &["x", "y"]).unwrap();
        prop_assert_eq!(e.root(), again.root());
        let (a, b) = (e.eval(&[x, y]), again.eval(&[x, y]));
        prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
    }

    /// The parser never panics on arbitrary input.
    #[test]
    fn parse_never_panics(src in "[-+*/^() xy0-9.e,a-z]{0,24}") {
        let _ = Expr::parse(&src, &["x", "y"]);
    }
}
