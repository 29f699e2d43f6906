//! Readable models: a small symbolic algebra that turns an evolved program or tree into a
//! short formula.
//!
//! * [`Sym`]: an expression over the input variables with `f64` constants, n-ary sums and
//!   products and constant powers, the form in which like terms are easy to collect.
//! * [`build`]: the exact translation of a linear program (forward substitution through its
//!   effective code) or an expression tree into a [`Sym`]; protected operations are written
//!   out as what they compute away from their guard points (`aq(a, b) = a·(1 + b²)^-½`,
//!   `sqrt → |x|^½`, `log → log|x|`, protected `a/b → a·b⁻¹`).
//! * [`normal`]: the rewriter: constants folded, sums and products flattened, like terms
//!   collected (`x + x → 2·x`, `c1·(c2·x) → (c1·c2)·x`, `x·x → x²`, `+ c` chains folded into
//!   one constant), identities removed (`x·1`, `x + 0`, `--x`, `|x²| → x²`).
//! * [`print`]: the formula in the syntax of [`crate::data::Expr`] (`+ - * / ^`, `sin cos exp
//!   log sqrt abs`), which `evojit` and sympy (with `^` read as `**`) both parse, so the text
//!   stored in a model file can be evaluated again and checked against the exact program.
//!
//! Why a rewriter of our own rather than an e-graph (`egg`): the rules needed here are a
//! normal form (sorted, flattened sums of products with numeric coefficients) that one
//! bottom-up pass reaches; an e-graph's saturation would buy little for them and adds a cost
//! model and an extraction step to keep deterministic.

pub mod build;
pub mod normal;
pub mod print;

pub use build::{program_sym, tree_sym};
pub use normal::simplify;
pub use print::to_formula;

use crate::machine::MachineSpec;
use crate::program::Program;
use crate::tree::{PrimitiveSet, Tree};

/// Largest [`Sym`] the builders produce; shared sub-results of a linear program are expanded
/// and can grow exponentially, beyond which there is no readable formula anyway.
pub const MAX_SYM_NODES: usize = 5000;

/// A function of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Fun {
    Sin,
    Cos,
    Exp,
    Log,
    Abs,
}

impl Fun {
    pub fn name(self) -> &'static str {
        match self {
            Fun::Sin => "sin",
            Fun::Cos => "cos",
            Fun::Exp => "exp",
            Fun::Log => "log",
            Fun::Abs => "abs",
        }
    }

    pub fn apply(self, x: f64) -> f64 {
        match self {
            Fun::Sin => x.sin(),
            Fun::Cos => x.cos(),
            Fun::Exp => x.exp(),
            Fun::Log => x.ln(),
            Fun::Abs => x.abs(),
        }
    }
}

/// A symbolic expression; `Var(k)` is input column `k`.
#[derive(Clone, Debug, PartialEq)]
pub enum Sym {
    Num(f64),
    Var(usize),
    Add(Vec<Sym>),
    Mul(Vec<Sym>),
    /// A constant power `base^exponent`.
    Pow(Box<Sym>, f64),
    Call(Fun, Box<Sym>),
}

impl Sym {
    /// The value at `inputs` (`inputs[k]` for `Var(k)`, NaN for a missing one), in `f64`.
    pub fn eval(&self, inputs: &[f64]) -> f64 {
        match self {
            Sym::Num(c) => *c,
            Sym::Var(k) => inputs.get(*k).copied().unwrap_or(f64::NAN),
            Sym::Add(ts) => ts.iter().map(|t| t.eval(inputs)).sum(),
            Sym::Mul(fs) => fs.iter().map(|f| f.eval(inputs)).product(),
            Sym::Pow(b, k) => pow_f64(b.eval(inputs), *k),
            Sym::Call(f, a) => f.apply(a.eval(inputs)),
        }
    }

    /// Tree nodes, counted as sympy counts them: one per operator (n-ary sums and products
    /// count once), leaf, function call, and a power's exponent.
    pub fn nodes(&self) -> usize {
        match self {
            Sym::Num(_) | Sym::Var(_) => 1,
            Sym::Add(xs) | Sym::Mul(xs) => 1 + xs.iter().map(Sym::nodes).sum::<usize>(),
            Sym::Pow(b, _) => 2 + b.nodes(),
            Sym::Call(_, a) => 1 + a.nodes(),
        }
    }
}

/// `b^k` with integer exponents by repeated multiplication semantics (`powi`), so that a
/// negative base to an integer power is defined as it is in the formula language.
pub(crate) fn pow_f64(b: f64, k: f64) -> f64 {
    if k.fract() == 0.0 && k.abs() <= 64.0 { b.powi(k as i32) } else { b.powf(k) }
}

/// The simplified formula of output `output` of a float-machine program, with linear scaling
/// `a + b·f` if given; `None` for an invalid program, another machine, or a formula beyond
/// [`MAX_SYM_NODES`].
pub fn program_formula(
    program: &Program,
    machine: &MachineSpec,
    output: usize,
    scale: Option<(f64, f64)>,
) -> Option<String> {
    let s = program_sym(program, machine, output)?;
    Some(to_formula(&simplify(&scaled(s, scale)), &machine.inputs))
}

/// The simplified formula of an expression tree under `set`, with linear scaling if given;
/// `None` for a tree that is not an expression of the set or beyond [`MAX_SYM_NODES`].
pub fn tree_formula(tree: &Tree, set: &PrimitiveSet, scale: Option<(f64, f64)>) -> Option<String> {
    let s = tree_sym(tree, set)?;
    Some(to_formula(&simplify(&scaled(s, scale)), &set.terminals))
}

/// `a + b·s` (the linear scaling of a fitted model).
pub fn scaled(s: Sym, scale: Option<(f64, f64)>) -> Sym {
    match scale {
        None => s,
        Some((a, b)) => Sym::Add(vec![Sym::Num(a), Sym::Mul(vec![Sym::Num(b), s])]),
    }
}

#[cfg(test)]
mod tests;
