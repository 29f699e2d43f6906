//! The reference interpreter of expression trees over fitness cases, and the evaluator seam
//! every tree backend implements.
//!
//! Semantics: a function node applies its operation to its arguments' values with exactly
//! [`Value::apply`] of the f32 machine (protected division, `aq`, the out-of-line
//! transcendental functions), a variable leaf is its input column, a constant leaf its value
//! in the set's table. Fitness is the engine's reduction ([`LaneSums`], [`fitness::finish`]),
//! so a tree and a linear program computing the same predictions score the same bits; the
//! JIT (which compiles trees into linear programs) must match this interpreter bit for bit.
//!
//! Two paths, one semantics: a scalar stack machine (one case at a time) and a batched one
//! that runs every node over a block of [`BLOCK`] cases (the fair baseline for the JIT).

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use super::genome::{Node, Tree};
use super::primitives::{FunctionKind, PrimitiveSet};
use crate::cases::Cases;
use crate::evaluator::EvalStats;
use crate::fitness::{self, FitnessSpec, LaneSums, Score, TargetStats};
use crate::interp::BLOCK;
use crate::isa::Op;
use crate::machine::Value;

/// One step of a postfix program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// Push input column `k`.
    Var(usize),
    /// Push a constant.
    Const(f32),
    /// Pop the argument(s), push `op` of them.
    Op(Op),
}

/// An expression tree ready to interpret: postfix steps and the stack depth they need.
#[derive(Clone, Debug, PartialEq)]
pub struct Postfix {
    pub steps: Vec<Step>,
    pub stack: usize,
}

/// Why a tree cannot be evaluated as an expression.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ExprError {
    #[error(transparent)]
    Tree(#[from] super::genome::TreeError),
    #[error("function '{0}' is not an operation (a control primitive in an expression)")]
    NotAnOp(String),
}

impl Postfix {
    /// Translates a tree of an expression set (checked first).
    pub fn new(tree: &Tree, set: &PrimitiveSet) -> Result<Postfix, ExprError> {
        tree.check(set)?;
        let mut steps = Vec::with_capacity(tree.len());
        // Prefix to postfix: a node is emitted once its last argument has been.
        let mut pending: Vec<(Step, usize)> = Vec::new();
        let (mut depth, mut stack) = (0usize, 0usize);
        for &n in &tree.nodes {
            let step = match n {
                Node::Term(t) => Step::Var(t as usize),
                Node::Const(c) => Step::Const(set.constants[c as usize]),
                Node::Coef(b) => Step::Const(f32::from_bits(b)),
                Node::Func(f) => match set.functions[f as usize].kind {
                    FunctionKind::Op(op) => Step::Op(op),
                    _ => return Err(ExprError::NotAnOp(set.functions[f as usize].name.clone())),
                },
            };
            let arity = n.arity(set);
            if arity > 0 {
                pending.push((step, arity));
                continue;
            }
            steps.push(step);
            depth += 1;
            stack = stack.max(depth);
            // Close every function whose last argument this completed.
            while let Some((s, left)) = pending.last_mut() {
                *left -= 1;
                if *left > 0 {
                    break;
                }
                let s = *s;
                pending.pop();
                let Step::Op(op) = s else { unreachable!("only operations take arguments") };
                steps.push(s);
                depth -= if op.is_unary() { 0 } else { 1 };
            }
        }
        Ok(Postfix { steps, stack })
    }

    /// The value on one case (`inputs` in variable order).
    pub fn run(&self, inputs: &[f32], stack: &mut Vec<f32>) -> f32 {
        stack.clear();
        for s in &self.steps {
            match *s {
                Step::Var(k) => stack.push(inputs[k]),
                Step::Const(c) => stack.push(c),
                Step::Op(op) if op.is_unary() => {
                    let a = stack.last_mut().expect("checked tree");
                    *a = f32::apply(op, *a, 0.0);
                }
                Step::Op(op) => {
                    let b = stack.pop().expect("checked tree");
                    let a = stack.last_mut().expect("checked tree");
                    *a = f32::apply(op, *a, b);
                }
            }
        }
        stack[0]
    }

    /// Scalar path: every case's prediction.
    pub fn predict_scalar(&self, cases: &Cases<f32>) -> Vec<f32> {
        let mut stack = Vec::with_capacity(self.stack);
        let mut row = vec![0.0; cases.n_inputs()];
        (0..cases.len())
            .map(|c| {
                for (k, col) in cases.inputs.iter().enumerate() {
                    row[k] = col[c];
                }
                self.run(&row, &mut stack)
            })
            .collect()
    }

    /// Runs the block of up to [`BLOCK`] cases at `start`; the result is `stack[0][..n]`
    /// (lanes past the block's `n` cases are neither computed nor read).
    fn run_block(&self, cases: &Cases<f32>, start: usize, stack: &mut [[f32; BLOCK]]) {
        let n = (cases.len() - start).min(BLOCK);
        let mut top = 0usize;
        for s in &self.steps {
            match *s {
                Step::Var(k) => {
                    stack[top][..n].copy_from_slice(&cases.inputs[k][start..start + n]);
                    top += 1;
                }
                Step::Const(c) => {
                    stack[top][..n].fill(c);
                    top += 1;
                }
                Step::Op(op) if op.is_unary() => unary_block(op, &mut stack[top - 1][..n]),
                Step::Op(op) => {
                    let (lo, hi) = stack.split_at_mut(top - 1);
                    binary_block(op, &mut lo[top - 2][..n], &hi[0][..n]);
                    top -= 1;
                }
            }
        }
    }

    /// Batched path: every case's prediction.
    pub fn predict_batched(&self, cases: &Cases<f32>) -> Vec<f32> {
        let mut out = vec![0.0; cases.len()];
        let mut stack = vec![[0.0f32; BLOCK]; self.stack.max(1)];
        let mut start = 0;
        while start < cases.len() {
            let n = (cases.len() - start).min(BLOCK);
            self.run_block(cases, start, &mut stack);
            out[start..start + n].copy_from_slice(&stack[0][..n]);
            start += BLOCK;
        }
        out
    }

    /// Scalar path: the fitness reduction against the target.
    pub fn sums_scalar(&self, cases: &Cases<f32>, spec: &FitnessSpec) -> LaneSums {
        let mut sums = LaneSums::new(spec.terms());
        for (c, f) in self.predict_scalar(cases).into_iter().enumerate() {
            sums.add(c, f, cases.target[c]);
        }
        sums
    }

    /// Batched path: the fitness reduction against the target.
    pub fn sums_batched(&self, cases: &Cases<f32>, spec: &FitnessSpec) -> LaneSums {
        let mut sums = LaneSums::new(spec.terms());
        let mut stack = vec![[0.0f32; BLOCK]; self.stack.max(1)];
        let mut start = 0;
        while start < cases.len() {
            let n = (cases.len() - start).min(BLOCK);
            self.run_block(cases, start, &mut stack);
            for (k, &f) in stack[0][..n].iter().enumerate() {
                sums.add(start + k, f, cases.target[start + k]);
            }
            start += BLOCK;
        }
        sums
    }
}

/// `match op` with one arm per unary operation, each expanding `$each!(Op::X)` with a
/// constant operation, so that the loop `$each` writes is specialised (and vectorised) per
/// operation; shared by the interpreter's blocks and the optimiser's passes
/// (`crate::optimize::lm`).
macro_rules! per_unary_op {
    ($op:expr, $each:ident) => {
        match $op {
            Op::Sin => $each!(Op::Sin),
            Op::Cos => $each!(Op::Cos),
            Op::Exp => $each!(Op::Exp),
            Op::Log => $each!(Op::Log),
            Op::Sqrt => $each!(Op::Sqrt),
            Op::Abs => $each!(Op::Abs),
            other => $each!(other),
        }
    };
}

/// [`per_unary_op`] for the binary operations.
macro_rules! per_binary_op {
    ($op:expr, $each:ident) => {
        match $op {
            Op::Add => $each!(Op::Add),
            Op::Sub => $each!(Op::Sub),
            Op::Mul => $each!(Op::Mul),
            Op::Div => $each!(Op::Div),
            Op::Aq => $each!(Op::Aq),
            other => $each!(other),
        }
    };
}
pub(crate) use {per_binary_op, per_unary_op};

/// `a[k] = op(a[k])` in place, one loop per operation (also the optimiser's forward pass,
/// `crate::optimize::lm`, so both compute the very same values).
#[inline(always)]
pub(crate) fn unary_block(op: Op, a: &mut [f32]) {
    macro_rules! each {
        ($op:expr) => {
            for v in a.iter_mut() {
                *v = f32::apply($op, *v, 0.0);
            }
        };
    }
    per_unary_op!(op, each)
}

/// `a[k] = op(a[k], b[k])` in place (see [`unary_block`]).
#[inline(always)]
pub(crate) fn binary_block(op: Op, a: &mut [f32], b: &[f32]) {
    // One loop per operation, so each is a tight vectorisable loop.
    macro_rules! each {
        ($op:expr) => {
            for (x, &y) in a.iter_mut().zip(b) {
                *x = f32::apply($op, *x, y);
            }
        };
    }
    per_binary_op!(op, each)
}

/// Evaluates expression trees of one primitive set over cases: the seam between the
/// generational algorithm and a backend (the interpreter here, the JIT in `evojit-jit`).
///
/// Results depend only on the trees and the cases, never on threads or timing.
pub trait TreeEvaluator: Send + Sync {
    fn name(&self) -> &'static str;

    /// Scores a batch of trees (in order); a tree that is not an expression of `set` scores
    /// [`Score::WORST`].
    fn score(
        &self,
        set: &PrimitiveSet,
        trees: &[&Tree],
        cases: &Cases<f32>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score>;

    /// The prediction of one tree on every case (zeros if it is not an expression of `set`).
    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32>;

    /// Trees interpreted and compiled so far (backends that count).
    fn stats(&self) -> EvalStats {
        EvalStats::default()
    }
}

/// The reference interpreter as a [`TreeEvaluator`] (batched path; trees in parallel).
#[derive(Clone, Copy, Debug, Default)]
pub struct TreeInterpreter {
    /// Use the scalar path instead of the batched one.
    pub scalar: bool,
}

impl TreeInterpreter {
    /// The lane sums of one tree (`None` if it is not an expression of `set`).
    pub fn sums(
        &self,
        set: &PrimitiveSet,
        tree: &Tree,
        cases: &Cases<f32>,
        spec: &FitnessSpec,
    ) -> Option<LaneSums> {
        let p = Postfix::new(tree, set).ok()?;
        Some(if self.scalar { p.sums_scalar(cases, spec) } else { p.sums_batched(cases, spec) })
    }
}

impl TreeEvaluator for TreeInterpreter {
    fn name(&self) -> &'static str {
        if self.scalar { "tree-interp-scalar" } else { "tree-interp" }
    }

    fn score(
        &self,
        set: &PrimitiveSet,
        trees: &[&Tree],
        cases: &Cases<f32>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        trees
            .par_iter()
            .map(|t| match self.sums(set, t, cases, spec) {
                Some(s) => fitness::finish(spec, &s, target),
                None => Score::WORST,
            })
            .collect()
    }

    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32> {
        match Postfix::new(tree, set) {
            Ok(p) if self.scalar => p.predict_scalar(cases),
            Ok(p) => p.predict_batched(cases),
            Err(_) => vec![0.0; cases.len()],
        }
    }
}

/// The reference interpreter counting the trees it scores (for run statistics: the
/// regression driver reports them as `interpreted`).
#[derive(Debug, Default)]
pub struct CountingInterpreter {
    pub interp: TreeInterpreter,
    scored: AtomicU64,
}

impl CountingInterpreter {
    pub fn new(interp: TreeInterpreter) -> CountingInterpreter {
        CountingInterpreter { interp, scored: AtomicU64::new(0) }
    }
}

impl TreeEvaluator for CountingInterpreter {
    fn name(&self) -> &'static str {
        self.interp.name()
    }

    fn score(
        &self,
        set: &PrimitiveSet,
        trees: &[&Tree],
        cases: &Cases<f32>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        self.scored.fetch_add(trees.len() as u64, Ordering::Relaxed);
        self.interp.score(set, trees, cases, target, spec)
    }

    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32> {
        self.interp.predict(set, tree, cases)
    }

    fn stats(&self) -> EvalStats {
        EvalStats { interpreted: self.scored.load(Ordering::Relaxed), ..EvalStats::default() }
    }
}
