//! Levenberg-Marquardt on a tree's coefficients.
//!
//! The model is `p(x) = a + b·f(x; θ)` with linear scaling (`p = f` without), the loss the
//! sum of squared residuals over the optimiser's rows. Each iteration solves
//! `(JᵀJ + λ·diag(JᵀJ)) δ = Jᵀr` for the step (Marquardt's scaled damping), rounds the new
//! coefficients to f32, and keeps them only if the tree's exact f32 predictions (the
//! reference semantics: [`crate::machine::Value::apply`]) lower the loss; λ shrinks after a success and
//! grows after a failure (then the same Jacobian is reused). `a` and `b` start at their
//! least-squares values and are tuned with θ; only θ is written back (scoring refits the
//! scaling exactly).
//!
//! The Jacobian comes from reverse mode over blocks of [`BLOCK`] rows: the values of every
//! node in f32 (prefix order evaluated backwards: children sit after their parent), then
//! adjoints in f64 from the root down. Protected operations take the derivative of the
//! branch they took (zero on the protected side).

use nalgebra::{DMatrix, DVector};

use crate::cases::Cases;
use crate::interp::BLOCK;
use crate::isa::Op;
use crate::tree::expr::{binary_block, per_binary_op, per_unary_op, unary_block};
use crate::tree::genome::{Node, Tree};
use crate::tree::primitives::{FunctionKind, PrimitiveSet};

/// How hard to optimise.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LmOptions {
    /// Trial steps per tree (each needs one pass; a new Jacobian after each success).
    pub iterations: usize,
    /// Training rows the optimiser uses (an evenly spread subsample; 0: all).
    pub rows: usize,
}

/// The optimiser over fixed rows.
pub struct Optimizer {
    pub options: LmOptions,
    cases: Cases<f32>,
    scaling: bool,
}

/// One node as the optimiser runs it.
#[derive(Clone, Copy)]
enum Step {
    Var(usize),
    Fixed(f32),
    /// Coefficient `q` of θ.
    Coef(usize),
    Unary(Op, usize),
    Binary(Op, usize, usize),
}

/// A tree compiled for the optimiser.
struct Plan {
    steps: Vec<Step>,
    params: usize,
    /// The node of each coefficient, in θ order.
    coef_nodes: Vec<usize>,
}

impl Plan {
    fn new(tree: &Tree, set: &PrimitiveSet) -> Option<Plan> {
        tree.check(set).ok()?;
        let mut params = 0;
        let mut coef_nodes = Vec::new();
        let mut steps = Vec::with_capacity(tree.len());
        for (i, n) in tree.nodes.iter().enumerate() {
            steps.push(match *n {
                Node::Term(t) => Step::Var(t as usize),
                Node::Const(c) => Step::Fixed(set.constants[c as usize]),
                Node::Coef(_) => {
                    params += 1;
                    coef_nodes.push(i);
                    Step::Coef(params - 1)
                }
                Node::Func(f) => {
                    let FunctionKind::Op(op) = set.functions[f as usize].kind else {
                        return None;
                    };
                    if op.is_unary() {
                        Step::Unary(op, i + 1)
                    } else {
                        Step::Binary(op, i + 1, tree.subtree_end(i + 1, set))
                    }
                }
            });
        }
        Some(Plan { steps, params, coef_nodes })
    }

    /// Values of every node on rows `start..start + n` into `vals` (node `i`'s lanes at
    /// `i * BLOCK`).
    fn forward(&self, cases: &Cases<f32>, theta: &[f32], start: usize, n: usize, vals: &mut [f32]) {
        for i in (0..self.steps.len()).rev() {
            let (head, tail) = vals.split_at_mut((i + 1) * BLOCK);
            let out = &mut head[i * BLOCK..i * BLOCK + n];
            // Children are after `i`: in `tail`, at offset (c - i - 1) blocks.
            let lane = |c: usize| &tail[(c - i - 1) * BLOCK..(c - i - 1) * BLOCK + n];
            match self.steps[i] {
                Step::Var(k) => out.copy_from_slice(&cases.inputs[k][start..start + n]),
                Step::Fixed(v) => out.fill(v),
                Step::Coef(q) => out.fill(theta[q]),
                // The interpreter's loops (one per operation, vectorised), on a copy of
                // the first operand: the values of `f32::apply`, exactly.
                Step::Unary(op, c) => {
                    out.copy_from_slice(lane(c));
                    unary_block(op, out);
                }
                Step::Binary(op, c, d) => {
                    out.copy_from_slice(lane(c));
                    binary_block(op, out, lane(d));
                }
            }
        }
    }
}

/// `(∂/∂a, ∂/∂b)` of `op(a, b)` whose value is `v`, on the branch the reference took.
#[inline(always)]
fn partials(op: Op, a: f32, b: f32, v: f32) -> (f64, f64) {
    let (a, b, v) = (f64::from(a), f64::from(b), f64::from(v));
    match op {
        Op::Add => (1.0, 1.0),
        Op::Sub => (1.0, -1.0),
        Op::Mul => (b, a),
        Op::Div if b == 0.0 => (0.0, 0.0),
        Op::Div => (1.0 / b, -a / (b * b)),
        Op::Aq => {
            let s = 1.0 + b * b;
            (1.0 / s.sqrt(), -a * b / (s * s.sqrt()))
        }
        // The engine's own approximations: accurate enough for a derivative, and cheaper
        // than libm's f64 functions.
        Op::Sin => (f64::from(crate::machine::f32_cos(a as f32)), 0.0),
        Op::Cos => (-f64::from(crate::machine::f32_sin(a as f32)), 0.0),
        Op::Exp => (v, 0.0),
        Op::Log if a == 0.0 => (0.0, 0.0),
        Op::Log => (1.0 / a, 0.0),
        Op::Sqrt if a == 0.0 => (0.0, 0.0),
        Op::Sqrt => (a.signum() * 0.5 / v, 0.0),
        Op::Abs if a == 0.0 => (0.0, 0.0),
        Op::Abs => (a.signum(), 0.0),
        _ => (0.0, 0.0),
    }
}

/// Node `i`'s adjoint pushed to its only child `c` on the block's `n` rows (children sit
/// after their parent, so `c > i`). One loop per operation, as in the forward pass.
#[inline(always)]
fn unary_adjoint(op: Op, i: usize, c: usize, n: usize, vals: &[f32], adj: &mut [f64]) {
    let (head, tail) = adj.split_at_mut(c * BLOCK);
    let g = &head[i * BLOCK..i * BLOCK + n];
    let ac = &mut tail[..n];
    let (x, v) = (&vals[c * BLOCK..c * BLOCK + n], &vals[i * BLOCK..i * BLOCK + n]);
    macro_rules! each {
        ($op:expr) => {
            for k in 0..n {
                ac[k] += g[k] * partials($op, x[k], 0.0, v[k]).0;
            }
        };
    }
    per_unary_op!(op, each)
}

/// Node `i`'s adjoint pushed to its children `c < d` (see [`unary_adjoint`]).
#[inline(always)]
fn binary_adjoint(
    op: Op,
    i: usize,
    (c, d): (usize, usize),
    n: usize,
    vals: &[f32],
    adj: &mut [f64],
) {
    let (head, tail) = adj.split_at_mut(c * BLOCK);
    let g = &head[i * BLOCK..i * BLOCK + n];
    let (mid, rest) = tail.split_at_mut((d - c) * BLOCK);
    let (ac, ad) = (&mut mid[..n], &mut rest[..n]);
    let lane = |j: usize| &vals[j * BLOCK..j * BLOCK + n];
    let (x, y, v) = (lane(c), lane(d), lane(i));
    macro_rules! each {
        ($op:expr) => {
            for k in 0..n {
                let (da, db) = partials($op, x[k], y[k], v[k]);
                ac[k] += g[k] * da;
                ad[k] += g[k] * db;
            }
        };
    }
    per_binary_op!(op, each)
}

/// Least-squares `(a, b)` of `y ≈ a + b·f`, `(mean y, 0)` for constant `f`.
fn fit_scale(f: &[f64], y: &[f64]) -> (f64, f64) {
    let n = f.len().max(1) as f64;
    let (mf, my) = (f.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sff, mut sfy) = (0.0, 0.0);
    for (&u, &v) in f.iter().zip(y) {
        sff += (u - mf) * (u - mf);
        sfy += (u - mf) * (v - my);
    }
    if sff > 0.0 && sff.is_finite() {
        let b = sfy / sff;
        (my - b * mf, b)
    } else {
        (my, 0.0)
    }
}

impl Optimizer {
    /// An optimiser on a subsample of `cases` (see [`LmOptions::rows`]).
    pub fn new(cases: &Cases<f32>, options: LmOptions, scaling: bool) -> Optimizer {
        Optimizer { options, cases: super::subsample(cases, options.rows), scaling }
    }

    /// The rows the optimiser fits.
    pub fn cases(&self) -> &Cases<f32> {
        &self.cases
    }

    /// The tree's output on every row (exact f32 semantics) for coefficients `theta`.
    fn outputs(&self, plan: &Plan, theta: &[f32], vals: &mut [f32]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.cases.len());
        let mut start = 0;
        while start < self.cases.len() {
            let n = (self.cases.len() - start).min(BLOCK);
            plan.forward(&self.cases, theta, start, n, vals);
            out.extend(vals[..n].iter().map(|&v| f64::from(v)));
            start += BLOCK;
        }
        out
    }

    fn loss(&self, f: &[f64], a: f64, b: f64) -> f64 {
        let y = &self.cases.target;
        let s: f64 = if self.scaling {
            f.iter().zip(y).map(|(&u, &v)| (f64::from(v) - a - b * u).powi(2)).sum()
        } else {
            f.iter().zip(y).map(|(&u, &v)| (f64::from(v) - u).powi(2)).sum()
        };
        if s.is_finite() { s } else { f64::INFINITY }
    }

    /// `(JᵀJ, Jᵀr)` over all rows at `(θ, a, b)`; `None` if a value or derivative is not
    /// finite.
    fn normal_equations(
        &self,
        plan: &Plan,
        theta: &[f32],
        (a, b): (f64, f64),
        vals: &mut [f32],
        adj: &mut [f64],
    ) -> Option<(DMatrix<f64>, DVector<f64>)> {
        let p = plan.params;
        let dim = p + if self.scaling { 2 } else { 0 };
        // The upper triangle of JᵀJ, row by row, as a flat array (the hot loop).
        let mut tri = vec![0.0f64; dim * (dim + 1) / 2];
        let mut jtr = DVector::<f64>::zeros(dim);
        let mut row = vec![0.0f64; dim];
        let mut start = 0;
        while start < self.cases.len() {
            let n = (self.cases.len() - start).min(BLOCK);
            plan.forward(&self.cases, theta, start, n, vals);
            adj.fill(0.0);
            adj[..n].fill(1.0);
            for i in 0..plan.steps.len() {
                match plan.steps[i] {
                    Step::Unary(op, c) => unary_adjoint(op, i, c, n, vals, adj),
                    Step::Binary(op, c, d) => binary_adjoint(op, i, (c, d), n, vals, adj),
                    _ => {}
                }
            }
            for k in 0..n {
                let f = f64::from(vals[k]);
                let y = f64::from(self.cases.target[start + k]);
                let (pred, slope) = if self.scaling { (a + b * f, b) } else { (f, 1.0) };
                for (q, &i) in plan.coef_nodes.iter().enumerate() {
                    row[q] = slope * adj[i * BLOCK + k];
                }
                if self.scaling {
                    row[p] = 1.0;
                    row[p + 1] = f;
                }
                let r = y - pred;
                if !r.is_finite() || row.iter().any(|v| !v.is_finite()) {
                    return None;
                }
                let mut t = 0;
                for u in 0..dim {
                    jtr[u] += row[u] * r;
                    let ru = row[u];
                    for (acc, &rv) in tri[t..t + dim - u].iter_mut().zip(&row[u..]) {
                        *acc += ru * rv;
                    }
                    t += dim - u;
                }
            }
            start += BLOCK;
        }
        let mut jtj = DMatrix::<f64>::zeros(dim, dim);
        let mut t = 0;
        for u in 0..dim {
            for v in u..dim {
                jtj[(u, v)] = tri[t];
                jtj[(v, u)] = tri[t];
                t += 1;
            }
        }
        Some((jtj, jtr))
    }

    /// Tunes the coefficients of `tree` in place; returns whether they changed (only to
    /// values that lower the loss on the optimiser's rows).
    pub fn optimize(&self, tree: &mut Tree, set: &PrimitiveSet) -> bool {
        let Some(plan) = Plan::new(tree, set) else { return false };
        if plan.params == 0 || self.options.iterations == 0 || self.cases.is_empty() {
            return false;
        }
        let mut vals = vec![0.0f32; plan.steps.len() * BLOCK];
        let mut adj = vec![0.0f64; plan.steps.len() * BLOCK];
        let mut theta = tree.coefficients();
        let y: Vec<f64> = self.cases.target.iter().map(|&v| f64::from(v)).collect();
        let f = self.outputs(&plan, &theta, &mut vals);
        let (mut a, mut b) = if self.scaling { fit_scale(&f, &y) } else { (0.0, 1.0) };
        let mut loss = self.loss(&f, a, b);
        if !loss.is_finite() {
            return false;
        }
        let p = plan.params;
        let mut lambda = 1e-3;
        let mut changed = false;
        let mut normal = None;
        for _ in 0..self.options.iterations {
            if normal.is_none() {
                normal = self.normal_equations(&plan, &theta, (a, b), &mut vals, &mut adj);
            }
            let Some((jtj, jtr)) = &normal else { break };
            let mut damped = jtj.clone();
            for u in 0..damped.nrows() {
                damped[(u, u)] += lambda * jtj[(u, u)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let trial: Vec<f32> =
                theta.iter().enumerate().map(|(q, &t)| (f64::from(t) + step[q]) as f32).collect();
            let (ta, tb) = if self.scaling { (a + step[p], b + step[p + 1]) } else { (a, b) };
            let trial_loss = if trial.iter().all(|t| t.is_finite()) {
                let f = self.outputs(&plan, &trial, &mut vals);
                self.loss(&f, ta, tb)
            } else {
                f64::INFINITY
            };
            if trial_loss < loss {
                (theta, a, b, loss) = (trial, ta, tb, trial_loss);
                changed = true;
                normal = None;
                lambda = (lambda / 10.0).max(1e-12);
            } else {
                lambda *= 10.0;
                if lambda > 1e12 {
                    break;
                }
            }
        }
        if changed {
            tree.set_coefficients(&theta);
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tree::expr::Postfix;

    fn set() -> PrimitiveSet {
        PrimitiveSet::expression(
            &[Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Sin, Op::Exp, Op::Aq],
            vec!["x".into()],
            vec![1.0],
        )
    }

    fn f(set: &PrimitiveSet, name: &str) -> Node {
        Node::Func(set.functions.iter().position(|g| g.name == name).unwrap() as u16)
    }

    fn data(g: impl Fn(f32) -> f32) -> Cases<f32> {
        let xs: Vec<f32> = (0..200).map(|i| i as f32 / 40.0 - 2.5).collect();
        let ys = xs.iter().map(|&x| g(x)).collect();
        Cases::new(vec![xs], ys).unwrap()
    }

    #[test]
    fn fits_a_frequency_and_an_exponent() {
        let s = set();
        // sin(c0·x) + exp(c1·x), target sin(1.7x) + exp(-0.6x); scaling absorbs nothing here.
        let cases = data(|x| (1.7 * x).sin() + (-0.6 * x).exp());
        let mut t = Tree::new(vec![
            f(&s, "add"),
            f(&s, "sin"),
            f(&s, "mul"),
            Node::coef(1.5),
            Node::Term(0),
            f(&s, "exp"),
            f(&s, "mul"),
            Node::coef(-0.3),
            Node::Term(0),
        ]);
        for scaling in [true, false] {
            let mut u = t.clone();
            let opt = Optimizer::new(&cases, LmOptions { iterations: 30, rows: 0 }, scaling);
            assert!(opt.optimize(&mut u, &s));
            let c = u.coefficients();
            assert!((c[0] - 1.7).abs() < 1e-3 && (c[1] + 0.6).abs() < 1e-3, "{c:?}");
        }
        // Already optimal coefficients stay put; a tree without coefficients is untouched.
        let opt = Optimizer::new(&cases, LmOptions { iterations: 30, rows: 0 }, true);
        t.set_coefficients(&[1.7, -0.6]);
        let before = t.clone();
        opt.optimize(&mut t, &s);
        let p = |t: &Tree| Postfix::new(t, &s).unwrap().predict_scalar(&cases);
        let err = |t: &Tree| {
            p(t).iter().zip(&cases.target).map(|(a, b)| f64::from(a - b).powi(2)).sum::<f64>()
        };
        assert!(err(&t) <= err(&before));
        let mut plain = Tree::new(vec![f(&s, "mul"), Node::Const(0), Node::Term(0)]);
        assert!(!opt.optimize(&mut plain, &s));
    }

    #[test]
    fn reverse_mode_matches_finite_differences() {
        let s = set();
        let cases = data(|x| x);
        // aq(c0·x, c1) - c2 / (x + c3): every kind of partial derivative.
        let t = Tree::new(vec![
            f(&s, "sub"),
            f(&s, "aq"),
            f(&s, "mul"),
            Node::coef(0.8),
            Node::Term(0),
            Node::coef(1.3),
            f(&s, "div"),
            Node::coef(2.0),
            f(&s, "add"),
            Node::Term(0),
            Node::coef(3.1),
        ]);
        let opt = Optimizer::new(&cases, LmOptions { iterations: 1, rows: 0 }, false);
        let plan = Plan::new(&t, &s).unwrap();
        let theta = t.coefficients();
        let mut vals = vec![0.0f32; plan.steps.len() * BLOCK];
        let mut adj = vec![0.0f64; plan.steps.len() * BLOCK];
        let (_, jtr) =
            opt.normal_equations(&plan, &theta, (0.0, 1.0), &mut vals, &mut adj).unwrap();
        // Jᵀr = -½ ∂loss/∂θ: compare with central differences of the loss (in f64 via f32
        // outputs, so a coarse step).
        for q in 0..theta.len() {
            let h = 1e-2f32;
            let mut up = theta.clone();
            up[q] += h;
            let mut dn = theta.clone();
            dn[q] -= h;
            let lu = opt.loss(&opt.outputs(&plan, &up, &mut vals), 0.0, 1.0);
            let ld = opt.loss(&opt.outputs(&plan, &dn, &mut vals), 0.0, 1.0);
            let fd = -(lu - ld) / (2.0 * f64::from(h)) / 2.0;
            assert!((jtr[q] - fd).abs() < 1e-2 * fd.abs().max(1.0), "{q}: {} vs {fd}", jtr[q]);
        }
    }

    #[test]
    fn subsample_spreads_rows() {
        let cases = data(|x| x);
        let sub = super::super::subsample(&cases, 50);
        assert_eq!(sub.len(), 50);
        assert_eq!(sub.inputs[0][1], cases.inputs[0][4]);
        assert_eq!(super::super::subsample(&cases, 0).len(), 200);
    }
}
