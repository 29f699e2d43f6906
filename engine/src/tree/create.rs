//! Creation of random trees: Koza's grow and full methods and ramped half-and-half, always
//! within a size budget and a depth, and obeying the set's head rule.
//!
//! Trees are built in prefix order with a stack of open argument slots; before a function is
//! placed, the slots still open must each keep at least one node of the budget, so a tree
//! can always be completed with leaves and never exceeds the size limit. "Full" is therefore
//! full only as far as the size limit allows (six-argument functions reach 150 nodes within
//! three levels).

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::genome::{Limits, Node, Tree};
use super::primitives::{HeadPrimitive, PrimitiveSet};

/// Koza's creation methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Any primitive above the depth, leaves at it: irregular shapes.
    Grow,
    /// Functions above the depth (while the budget allows), leaves at it.
    Full,
}

/// A random leaf: a terminal, or a constant (which counts as one terminal choice).
pub fn random_leaf(set: &PrimitiveSet, rng: &mut Xoshiro256PlusPlus) -> Node {
    let k = rng.random_range(0..set.leaf_choices());
    if k < set.terminals.len() {
        Node::Term(k as u16)
    } else {
        Node::Const(rng.random_range(0..set.constants.len()) as u16)
    }
}

/// A random subtree of at most `max_size` nodes and depth at most `depth` (relative to its
/// own head). With `head`, the first node obeys the set's head rule. `None` when the head
/// rule admits nothing within the budget.
pub fn generate(
    set: &PrimitiveSet,
    method: Method,
    depth: usize,
    max_size: usize,
    head: bool,
    rng: &mut Xoshiro256PlusPlus,
) -> Option<Vec<Node>> {
    if max_size == 0 {
        return None;
    }
    let mut out: Vec<Node> = Vec::with_capacity(max_size.min(64));
    let mut open: Vec<usize> = vec![0];
    let fits = |f: usize, d: usize, budget: usize| d < depth && set.functions[f].arity < budget;
    while let Some(d) = open.pop() {
        // Nodes this slot may use: every other open slot keeps one.
        let budget = max_size - out.len() - open.len();
        let node = match (head && out.is_empty(), set.head_primitives()) {
            (true, Some(heads)) => {
                let ok: Vec<Node> = heads
                    .iter()
                    .filter_map(|h| match *h {
                        HeadPrimitive::Function(f) => {
                            fits(f as usize, d, budget).then_some(Node::Func(f))
                        }
                        HeadPrimitive::Terminal(t) => Some(Node::Term(t)),
                    })
                    .collect();
                if ok.is_empty() {
                    return None;
                }
                ok[rng.random_range(0..ok.len())]
            }
            _ => {
                let funcs: Vec<usize> =
                    (0..set.functions.len()).filter(|&f| fits(f, d, budget)).collect();
                let leaves = set.leaf_choices();
                match method {
                    Method::Full if !funcs.is_empty() => {
                        Node::Func(funcs[rng.random_range(0..funcs.len())] as u16)
                    }
                    Method::Grow if !funcs.is_empty() => {
                        let k = rng.random_range(0..funcs.len() + leaves);
                        if k < funcs.len() {
                            Node::Func(funcs[k] as u16)
                        } else {
                            random_leaf(set, rng)
                        }
                    }
                    _ => random_leaf(set, rng),
                }
            }
        };
        out.push(node);
        for _ in 0..node.arity(set) {
            open.push(d + 1);
        }
    }
    Some(out)
}

/// Ramped half-and-half: `n` trees, depths cycling through `min_depth..=max_depth` (clamped
/// to the limits), alternately grown and full. Trees the head rule cannot start within the
/// limits are impossible once `limits.validate(set)` has passed.
pub fn ramped_half_and_half(
    set: &PrimitiveSet,
    limits: &Limits,
    n: usize,
    min_depth: usize,
    max_depth: usize,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<Tree> {
    let hi = max_depth.min(limits.max_depth);
    let lo = min_depth.min(hi);
    let span = hi - lo + 1;
    (0..n)
        .map(|i| {
            let depth = lo + (i / 2) % span;
            let method = if i % 2 == 0 { Method::Grow } else { Method::Full };
            // A head function needs depth 1 at least.
            let depth = if set.head.is_empty() { depth } else { depth.max(1) };
            let nodes = generate(set, method, depth, limits.max_size, true, rng)
                .or_else(|| generate(set, method, limits.max_depth, limits.max_size, true, rng))
                .expect("validated limits admit a tree");
            Tree::new(nodes)
        })
        .collect()
}
