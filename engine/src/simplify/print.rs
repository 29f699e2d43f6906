//! A [`Sym`] as text in the formula language of [`crate::data::Expr`].
//!
//! Sums print their terms in normal-form order with `- t` for negative coefficients, products
//! their coefficient first and negative powers as a denominator (`2*x/(y*z)`), `^½` as
//! `sqrt`. Constants print with the shortest digits that give back their `f32` value (the
//! precision of the programs they come from); non-finite constants as `0/0` and `1/0`, which
//! both this crate's parser and sympy read.

use std::fmt::Write as _;

use super::Sym;

/// The formula of `e`, `names[k]` for `Var(k)`.
pub fn to_formula(e: &Sym, names: &[String]) -> String {
    let mut s = String::new();
    write_sym(e, names, &mut s);
    s
}

fn number(v: f64) -> String {
    if v.is_nan() {
        return "(0/0)".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "(1/0)".into() } else { "(-1/0)".into() };
    }
    let f = v as f32;
    if !f.is_finite() || (f == 0.0 && v != 0.0) {
        return format!("{v:e}");
    }
    let a = f.abs();
    if a != 0.0 && !(1e-4..1e7).contains(&a) { format!("{f:e}") } else { format!("{f}") }
}

/// 1 sums, 2 products and quotients, 3 powers and atoms.
fn prec(e: &Sym) -> u8 {
    match e {
        Sym::Add(_) => 1,
        Sym::Mul(_) => 2,
        Sym::Pow(_, k) if *k < 0.0 => 2,
        Sym::Num(c) if *c < 0.0 => 2,
        _ => 3,
    }
}

fn wrapped(e: &Sym, paren: bool, names: &[String], out: &mut String) {
    if paren {
        out.push('(');
    }
    write_sym(e, names, out);
    if paren {
        out.push(')');
    }
}

/// Negative coefficient of a term, if it has one, and the term with it negated.
fn negated(t: &Sym) -> Option<Sym> {
    match t {
        Sym::Num(c) if *c < 0.0 => Some(Sym::Num(-c)),
        Sym::Mul(fs) => match fs.first() {
            Some(Sym::Num(c)) if *c < 0.0 => {
                let mut rest = fs[1..].to_vec();
                if *c != -1.0 {
                    rest.insert(0, Sym::Num(-c));
                }
                Some(if rest.len() == 1 { rest.pop().expect("one") } else { Sym::Mul(rest) })
            }
            _ => None,
        },
        _ => None,
    }
}

fn write_sym(e: &Sym, names: &[String], out: &mut String) {
    match e {
        Sym::Num(c) => out.push_str(&number(*c)),
        Sym::Var(k) => out.push_str(names.get(*k).map_or("?", String::as_str)),
        Sym::Add(ts) => {
            for (i, t) in ts.iter().enumerate() {
                match (i, negated(t)) {
                    (0, _) => wrapped(t, false, names, out),
                    (_, Some(n)) => {
                        out.push_str(" - ");
                        wrapped(&n, prec(&n) < 2, names, out);
                    }
                    (_, None) => {
                        out.push_str(" + ");
                        wrapped(t, false, names, out);
                    }
                }
            }
        }
        Sym::Mul(_) | Sym::Pow(_, _) => product(e, names, out),
        Sym::Call(f, a) => {
            let _ = write!(out, "{}(", f.name());
            write_sym(a, names, out);
            out.push(')');
        }
    }
}

/// A power with a positive exponent: `sqrt(b)` or `b^k`.
fn power(b: &Sym, k: f64, names: &[String], out: &mut String) {
    if k == 1.0 {
        wrapped(b, prec(b) < 3, names, out);
    } else if k == 0.5 {
        out.push_str("sqrt(");
        write_sym(b, names, out);
        out.push(')');
    } else {
        wrapped(b, !matches!(b, Sym::Var(_) | Sym::Call(..)), names, out);
        let _ = write!(out, "^{}", number(k));
    }
}

/// Powers with positive exponents joined by `*`.
fn factors_of(list: &[(&Sym, f64)], names: &[String], out: &mut String) {
    for (i, (b, k)) in list.iter().enumerate() {
        if i > 0 {
            out.push('*');
        }
        // A sum to the first power needs parentheses inside a product.
        if *k == 1.0 && prec(b) < 3 {
            wrapped(b, true, names, out);
        } else {
            power(b, *k, names, out);
        }
    }
}

fn product(e: &Sym, names: &[String], out: &mut String) {
    let single = [e.clone()];
    let factors: &[Sym] = match e {
        Sym::Mul(fs) => fs,
        _ => &single,
    };
    let (mut c, mut num, mut den) = (1.0, Vec::new(), Vec::new());
    for f in factors {
        match f {
            Sym::Num(v) => c *= v,
            Sym::Pow(b, k) if *k < 0.0 => den.push((&**b, -k)),
            Sym::Pow(b, k) => num.push((&**b, *k)),
            f => num.push((f, 1.0)),
        }
    }
    if num.is_empty() {
        out.push_str(&number(c));
    } else {
        // A coefficient that prints as ±1 (within f32 precision of it) is left out.
        match number(c).as_str() {
            "1" => {}
            "-1" => out.push('-'),
            text => {
                out.push_str(text);
                out.push('*');
            }
        }
        factors_of(&num, names, out);
    }
    if den.is_empty() {
        return;
    }
    out.push('/');
    let paren = den.len() > 1;
    if paren {
        out.push('(');
    }
    factors_of(&den, names, out);
    if paren {
        out.push(')');
    }
}
