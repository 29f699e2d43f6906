//! Local optimisation of the real-valued coefficients of expression trees ([`Node::Coef`]):
//! Levenberg-Marquardt on the training data, as Operon tunes its trees' coefficients, with
//! the linear scaling `a + b·f` fitted jointly. Lamarckian: the tuned values are written
//! back into the tree, so its offspring inherit them.
//!
//! * [`lm`]: the tree's values and reverse-mode derivatives over blocks of rows (the
//!   reference f32 semantics for the values, so that an accepted step is judged on exactly
//!   the predictions every backend computes), and the damped Gauss-Newton iteration;
//! * [`OptimizingObjective`]: an [`ExprObjective`] whose [`TreeObjective::improve`] runs
//!   the optimiser on the trees the generational algorithm picks.
//!
//! Derivatives are computed by this interpreter only (the JIT scores, it does not
//! differentiate). Every tree is optimised independently and deterministically, so the
//! result does not depend on the thread count or the scoring backend.

pub mod lm;

use rayon::prelude::*;

use crate::cases::Cases;
use crate::tree::evolve::{ExprObjective, TreeObjective};
use crate::tree::genome::{Node, Tree};
use crate::tree::primitives::PrimitiveSet;

pub use lm::{LmOptions, Optimizer};

/// An [`ExprObjective`] that tunes trees' coefficients before they are scored.
pub struct OptimizingObjective<'a> {
    pub inner: ExprObjective<'a>,
    pub optimizer: &'a Optimizer,
}

impl TreeObjective for OptimizingObjective<'_> {
    fn errors(&self, set: &PrimitiveSet, trees: &[&Tree]) -> Vec<f64> {
        self.inner.errors(set, trees)
    }

    fn improve(&self, set: &PrimitiveSet, trees: &mut [&mut Tree]) {
        trees.par_iter_mut().for_each(|t| {
            if t.nodes.iter().any(|n| matches!(n, Node::Coef(_))) {
                self.optimizer.optimize(t, set);
            }
        });
    }
}

/// Rows `0, k, 2k, ...` of `cases` (at most `rows`; all when `rows` is 0 or at least the
/// case count): a deterministic, evenly spread subsample.
pub fn subsample(cases: &Cases<f32>, rows: usize) -> Cases<f32> {
    let n = cases.len();
    if rows == 0 || rows >= n {
        return cases.clone();
    }
    let pick: Vec<usize> = (0..rows).map(|i| i * n / rows).collect();
    let inputs = cases.inputs.iter().map(|c| pick.iter().map(|&i| c[i]).collect()).collect();
    let target = pick.iter().map(|&i| cases.target[i]).collect();
    Cases::new(inputs, target).expect("a subsample of valid cases is valid")
}
