//! The rewriter: one bottom-up pass to a normal form of sums of products.
//!
//! * Sums are flat, their numbers added into one constant (last), other terms split into a
//!   numeric coefficient and a rest, and terms with the same rest merged (`x + 2x → 3x`);
//!   zero terms dropped.
//! * Products are flat, their numbers multiplied into one coefficient (first), factors with
//!   the same base merged by adding exponents (`x·x → x²`, `x·x⁻¹ → 1`); a number times one
//!   sum is distributed (`2·(x + 1) → 2x + 2`), so chains of `+ c` and `·c` fold.
//! * Integer powers of products distribute, powers of powers multiply their exponents when
//!   the outer one is an integer, `|e|` is dropped when `e` is never negative, `log(exp x)
//!   → x`, and calls on numbers are folded.
//!
//! Terms are ordered by a canonical key (their printed form), so equal terms meet and the
//! result does not depend on the order of the input. Where a rule is exact only away from a
//! measure-zero set (`x·x⁻¹ = 1` but not at 0, `x·0 = 0` but not at ±inf), it is applied:
//! the formula is for reading, the program stays the authority.

use std::collections::BTreeMap;

use super::{Fun, Sym, pow_f64};

/// The normal form of `e`.
pub fn simplify(e: &Sym) -> Sym {
    match e {
        Sym::Num(_) | Sym::Var(_) => e.clone(),
        Sym::Add(ts) => add(ts.iter().map(simplify).collect()),
        Sym::Mul(fs) => mul(fs.iter().map(simplify).collect()),
        Sym::Pow(b, k) => pow(simplify(b), *k),
        Sym::Call(f, a) => call(*f, simplify(a)),
    }
}

/// Canonical ordering key: a compact prefix print.
fn key(e: &Sym) -> String {
    fn go(e: &Sym, s: &mut String) {
        use std::fmt::Write as _;
        match e {
            Sym::Num(c) => {
                let _ = write!(s, "#{c:e}");
            }
            Sym::Var(k) => {
                let _ = write!(s, "v{k:04}");
            }
            Sym::Add(xs) | Sym::Mul(xs) => {
                s.push_str(if matches!(e, Sym::Add(_)) { "+(" } else { "*(" });
                for x in xs {
                    go(x, s);
                    s.push(',');
                }
                s.push(')');
            }
            Sym::Pow(b, k) => {
                s.push_str("^(");
                go(b, s);
                let _ = write!(s, ",{k:e})");
            }
            Sym::Call(f, a) => {
                s.push_str(f.name());
                s.push('(');
                go(a, s);
                s.push(')');
            }
        }
    }
    let mut s = String::new();
    go(e, &mut s);
    s
}

/// `(coefficient, rest)` of a simplified term.
fn split(t: Sym) -> (f64, Sym) {
    match t {
        Sym::Num(c) => (c, Sym::Num(1.0)),
        Sym::Mul(mut fs) if matches!(fs.first(), Some(Sym::Num(_))) => {
            let Sym::Num(c) = fs.remove(0) else { unreachable!("matched above") };
            let rest = if fs.len() == 1 { fs.pop().expect("one factor") } else { Sym::Mul(fs) };
            (c, rest)
        }
        t => (1.0, t),
    }
}

/// `c·rest` for a simplified `rest` that has no numeric factor.
fn times(c: f64, rest: Sym) -> Sym {
    if c == 1.0 {
        return rest;
    }
    match rest {
        Sym::Num(r) => Sym::Num(c * r),
        Sym::Mul(mut fs) => {
            fs.insert(0, Sym::Num(c));
            Sym::Mul(fs)
        }
        r => Sym::Mul(vec![Sym::Num(c), r]),
    }
}

/// A sum of simplified terms.
fn add(terms: Vec<Sym>) -> Sym {
    let mut flat = Vec::with_capacity(terms.len());
    for t in terms {
        match t {
            Sym::Add(inner) => flat.extend(inner),
            t => flat.push(t),
        }
    }
    let mut constant = 0.0;
    let mut groups: BTreeMap<String, (Sym, f64)> = BTreeMap::new();
    for t in flat {
        if let Sym::Num(c) = t {
            constant += c;
            continue;
        }
        let (c, rest) = split(t);
        groups.entry(key(&rest)).or_insert_with(|| (rest, 0.0)).1 += c;
    }
    let mut out: Vec<Sym> =
        groups.into_values().filter(|(_, c)| *c != 0.0).map(|(rest, c)| times(c, rest)).collect();
    if constant != 0.0 {
        out.push(Sym::Num(constant));
    }
    match out.len() {
        0 => Sym::Num(0.0),
        1 => out.pop().expect("one term"),
        _ => Sym::Add(out),
    }
}

/// A product of simplified factors.
fn mul(factors: Vec<Sym>) -> Sym {
    let mut flat = Vec::with_capacity(factors.len());
    for f in factors {
        match f {
            Sym::Mul(inner) => flat.extend(inner),
            f => flat.push(f),
        }
    }
    let mut coefficient = 1.0;
    let mut groups: BTreeMap<String, (Sym, f64)> = BTreeMap::new();
    for f in flat {
        let (base, k) = match f {
            Sym::Num(c) => {
                coefficient *= c;
                continue;
            }
            Sym::Pow(b, k) => (*b, k),
            f => (f, 1.0),
        };
        groups.entry(key(&base)).or_insert_with(|| (base, 0.0)).1 += k;
    }
    if coefficient == 0.0 {
        return Sym::Num(0.0);
    }
    let mut out = Vec::with_capacity(groups.len());
    let mut again = false;
    for (base, k) in groups.into_values() {
        let merged = pow(base, k);
        again |= matches!(merged, Sym::Num(_) | Sym::Mul(_));
        out.push(merged);
    }
    if again {
        // A merged power folded to a number or a product: flatten once more.
        out.insert(0, Sym::Num(coefficient));
        return mul(out);
    }
    match (out.len(), coefficient) {
        (0, c) => Sym::Num(c),
        (1, c) => match out.pop().expect("one factor") {
            Sym::Add(ts) if c != 1.0 => {
                add(ts.into_iter().map(|t| mul(vec![Sym::Num(c), t])).collect())
            }
            f => times(c, f),
        },
        (_, c) => times(c, Sym::Mul(out)),
    }
}

/// Never negative (for finite inputs), by its form.
fn nonnegative(e: &Sym) -> bool {
    match e {
        Sym::Num(c) => *c >= 0.0,
        Sym::Var(_) => false,
        Sym::Add(xs) | Sym::Mul(xs) => xs.iter().all(nonnegative),
        Sym::Pow(b, k) => even(*k) || nonnegative(b),
        Sym::Call(f, _) => matches!(f, Fun::Abs | Fun::Exp),
    }
}

fn even(k: f64) -> bool {
    k.fract() == 0.0 && (k / 2.0).fract() == 0.0
}

fn integer(k: f64) -> bool {
    k.fract() == 0.0
}

/// `b^k` for a simplified `b`.
fn pow(b: Sym, k: f64) -> Sym {
    if k == 0.0 {
        return Sym::Num(1.0);
    }
    if k == 1.0 {
        return b;
    }
    match b {
        Sym::Num(c) => Sym::Num(pow_f64(c, k)),
        Sym::Pow(inner, k2) if integer(k) => pow(*inner, k2 * k),
        // (x^2)^½ = |x|: an even power forgets the sign.
        Sym::Pow(inner, k2) if even(k2) => pow(call(Fun::Abs, *inner), k2 * k),
        Sym::Mul(fs) if integer(k) => mul(fs.into_iter().map(|f| pow(f, k)).collect()),
        Sym::Call(Fun::Abs, a) if even(k) => pow(*a, k),
        b => Sym::Pow(Box::new(b), k),
    }
}

/// `f(a)` for a simplified `a`.
fn call(f: Fun, a: Sym) -> Sym {
    match (f, a) {
        (f, Sym::Num(c)) => Sym::Num(f.apply(c)),
        (Fun::Abs, a) if nonnegative(&a) => a,
        (Fun::Abs, Sym::Mul(fs)) if matches!(fs.first(), Some(Sym::Num(_))) => {
            let (c, rest) = split(Sym::Mul(fs));
            mul(vec![Sym::Num(c.abs()), call(Fun::Abs, rest)])
        }
        (Fun::Log, Sym::Call(Fun::Exp, x)) => *x,
        (Fun::Exp, Sym::Call(Fun::Log, x)) => *x,
        (f, a) => Sym::Call(f, Box::new(a)),
    }
}
