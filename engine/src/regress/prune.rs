//! Pruning of a tree run's chosen model: sub-trees that do not earn their nodes are replaced,
//! as long as the training error stays within the model rule's bound (the best error of the
//! run plus the front tolerance, [`super::config::TreeRun::front_tolerance`]).
//!
//! The search leaves behind sub-trees that compute almost a constant (`log(abs(v + 0.43))`
//! over a narrow range, `cos(theta)·1e-7`) or whose effect the coefficients can absorb, and
//! a run that stops at the target R² stops at the first tree that reaches it, bloat
//! included. The front only holds trees the search produced; pruning edits the chosen one.
//! Each pass builds, for every function node, the tree with that sub-tree replaced by one
//! coefficient (started at the sub-tree's mean output on the optimiser's rows) and the trees
//! with it replaced by each of its children (hoisting), re-fits every candidate's
//! coefficients by Levenberg-Marquardt, scores all of them on the training cases, and keeps
//! the smallest candidate within the bound (the lowest error among equals, then the first).
//! Passes repeat until none qualifies; every accepted candidate is smaller, so at most
//! size − 1 passes run. Candidates are optimised in parallel, each a pure function of its
//! tree, and chosen in a fixed order: the result does not depend on the thread count.

use rayon::prelude::*;

use crate::cases::Cases;
use crate::fitness::{FitnessSpec, TargetStats};
use crate::optimize::Optimizer;
use crate::tree::expr::{TreeEvaluator, TreeInterpreter};
use crate::tree::genome::{Node, Tree};
use crate::tree::primitives::PrimitiveSet;
use crate::tree::variation::splice;

/// What pruning scores with: the run's evaluator, training cases, fitness and optimiser.
pub struct Pruner<'a> {
    pub set: &'a PrimitiveSet,
    pub evaluator: &'a dyn TreeEvaluator,
    pub train: &'a Cases<f32>,
    pub target: &'a TargetStats,
    pub spec: &'a FitnessSpec,
    pub optimizer: &'a Optimizer,
}

impl Pruner<'_> {
    /// The pruned `tree` and its training error; `tree` and `error` themselves when no
    /// candidate has an error of at most `bound`.
    pub fn prune(&self, tree: &Tree, error: f64, bound: f64) -> (Tree, f64) {
        let (mut tree, mut error) = (tree.clone(), error);
        loop {
            let mut candidates = self.candidates(&tree);
            if candidates.is_empty() {
                return (tree, error);
            }
            candidates.par_iter_mut().for_each(|t| {
                if t.nodes.iter().any(|n| matches!(n, Node::Coef(_))) {
                    self.optimizer.optimize(t, self.set);
                }
            });
            let refs: Vec<&Tree> = candidates.iter().collect();
            let scores = self.evaluator.score(self.set, &refs, self.train, self.target, self.spec);
            let best = candidates
                .iter()
                .zip(&scores)
                .enumerate()
                .filter(|(_, (_, s))| s.error.is_finite() && s.error <= bound)
                .min_by(|(j, (a, x)), (k, (b, y))| {
                    (a.len().cmp(&b.len())).then(x.error.total_cmp(&y.error)).then(j.cmp(k))
                })
                .map(|(k, (_, s))| (k, s.error));
            match best {
                Some((k, e)) => {
                    tree = candidates.swap_remove(k);
                    error = e;
                }
                None => return (tree, error),
            }
        }
    }

    /// Every tree one replacement away from `tree`: each function node's sub-tree replaced
    /// by a coefficient at its mean output, or by one of its children.
    fn candidates(&self, tree: &Tree) -> Vec<Tree> {
        let set = self.set;
        let rows = self.optimizer.cases();
        let mut out = Vec::new();
        for i in (0..tree.len()).filter(|&i| tree.nodes[i].is_function()) {
            let end = tree.subtree_end(i, set);
            let sub = Tree::new(tree.nodes[i..end].to_vec());
            let values = TreeInterpreter::default().predict(set, &sub, rows);
            let mean =
                values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len().max(1) as f64;
            if mean.is_finite() && (mean as f32).is_finite() {
                out.push(splice(&tree.nodes, i, end, &[Node::coef(mean as f32)]));
            }
            for c in tree.children(i, set) {
                out.push(splice(&tree.nodes, i, end, &tree.nodes[c..tree.subtree_end(c, set)]));
            }
        }
        out.retain(|t| t.check(set).is_ok());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::isa::Op;
    use crate::optimize::LmOptions;

    /// `2x + 1` written with a dead sine term and a constant-building sub-tree: pruning
    /// keeps the fit (linear scaling absorbs the rest) with fewer nodes, the same way on
    /// one thread or two, and keeps the tree when nothing is within the bound.
    #[test]
    fn prunes_dead_subtrees_within_the_bound_the_same_on_any_thread_count() {
        let set = PrimitiveSet::expression(&[Op::Add, Op::Mul, Op::Sin], vec!["x".into()], vec![]);
        let xs: Vec<f32> = (0..200).map(|i| i as f32 / 50.0 - 2.0).collect();
        let ys: Vec<f32> = xs.iter().map(|x| 2.0 * x + 1.0).collect();
        let cases = Cases::new(vec![xs], ys).unwrap();
        let (add, mul, sin) = (Node::Func(0), Node::Func(1), Node::Func(2));
        let x = Node::Term(0);
        // (2 + 0.5·0.5)·x + 1e-6·sin(x·x): 13 nodes.
        let tree = Tree::new(vec![
            add,
            mul,
            add,
            Node::coef(2.0),
            mul,
            Node::coef(0.5),
            Node::coef(0.5),
            x,
            mul,
            Node::coef(1e-6),
            sin,
            mul,
            x,
            x,
        ]);
        tree.check(&set).unwrap();
        let spec = FitnessSpec::scaled_mse();
        let target = TargetStats::of(&cases);
        let interp = TreeInterpreter::default();
        let optimizer = Optimizer::new(&cases, LmOptions { iterations: 10, rows: 0 }, true);
        let pruner = Pruner {
            set: &set,
            evaluator: &interp,
            train: &cases,
            target: &target,
            spec: &spec,
            optimizer: &optimizer,
        };
        let error = interp.score(&set, &[&tree], &cases, &target, &spec)[0].error;
        let bound = error + 1e-6 * target.sst() / target.n as f64;
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| pruner.prune(&tree, error, bound))
        };
        let (small, e) = run(1);
        assert_eq!((small.clone(), e.to_bits()), {
            let (t, e) = run(2);
            (t, e.to_bits())
        });
        assert!(e <= bound, "{e} > {bound}");
        // Scaling makes `x` alone exact: the smallest tree within the bound.
        assert_eq!(small.nodes, vec![x], "{:?}", small.to_sexpr(&set));
        assert_eq!(interp.score(&set, &[&small], &cases, &target, &spec)[0].error, e);
        // A bound below every candidate keeps the tree.
        let (kept, ke) = pruner.prune(&tree, error, -1.0);
        assert_eq!((kept, ke), (tree, error));
    }
}
