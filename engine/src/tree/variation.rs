//! Variation of trees: subtree crossover (Koza's 90/10 choice of function and terminal
//! points), subtree mutation and point mutation, and their composition.
//!
//! Every operator returns trees within its [`Limits`] that obey the set's head rule: a
//! candidate child that would break either is redrawn a few times, and if none is admissible
//! the parent is returned unchanged (Koza's rule: an oversized offspring is replaced by its
//! parent).

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::create::{self, Method};
use super::genome::{Limits, Node, Tree};
use super::primitives::PrimitiveSet;

/// Makes two children from two parent trees.
pub trait TreeVariation: Send + Sync {
    fn vary(
        &self,
        a: &Tree,
        b: &Tree,
        set: &PrimitiveSet,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Tree, Tree);
}

/// Redraws of an operator's points before it gives up and returns the parent.
pub const RETRIES: usize = 16;

/// A crossover or mutation point: with probability `function_rate` a function node (if the
/// tree has one), otherwise a leaf, each uniformly (Koza: 90 % functions).
pub fn choose_point(t: &Tree, function_rate: f64, rng: &mut Xoshiro256PlusPlus) -> usize {
    let functions = t.nodes.iter().filter(|n| n.is_function()).count();
    let want_function = functions > 0 && rng.random_bool(function_rate.clamp(0.0, 1.0));
    let pool = if want_function { functions } else { t.len() - functions };
    let k = rng.random_range(0..pool);
    t.nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.is_function() == want_function)
        .nth(k)
        .map_or(0, |(i, _)| i)
}

/// `a` with its subtree `[i, end)` replaced by `graft`.
pub(crate) fn splice(a: &[Node], i: usize, end: usize, graft: &[Node]) -> Tree {
    let mut nodes = Vec::with_capacity(a.len() - (end - i) + graft.len());
    nodes.extend_from_slice(&a[..i]);
    nodes.extend_from_slice(graft);
    nodes.extend_from_slice(&a[end..]);
    Tree::new(nodes)
}

fn admissible(t: &Tree, set: &PrimitiveSet, limits: &Limits) -> bool {
    t.len() <= limits.max_size
        && t.nodes[0].allowed_at_head(set)
        && t.depth(set) <= limits.max_depth
}

/// Subtree crossover: a subtree of each parent changes places with one of the other.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubtreeCrossover {
    pub limits: Limits,
    /// Probability that a crossover point is a function node (Koza: 0.9).
    pub function_rate: f64,
}

impl SubtreeCrossover {
    /// Two children, or `None` if no admissible pair of points was found.
    pub fn cross(
        &self,
        a: &Tree,
        b: &Tree,
        set: &PrimitiveSet,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Option<(Tree, Tree)> {
        if a.is_empty() || b.is_empty() {
            return None;
        }
        for _ in 0..RETRIES {
            let i = choose_point(a, self.function_rate, rng);
            let j = choose_point(b, self.function_rate, rng);
            let (ei, ej) = (a.subtree_end(i, set), b.subtree_end(j, set));
            let ca = splice(&a.nodes, i, ei, &b.nodes[j..ej]);
            let cb = splice(&b.nodes, j, ej, &a.nodes[i..ei]);
            if admissible(&ca, set, &self.limits) && admissible(&cb, set, &self.limits) {
                return Some((ca, cb));
            }
        }
        None
    }
}

impl TreeVariation for SubtreeCrossover {
    fn vary(
        &self,
        a: &Tree,
        b: &Tree,
        set: &PrimitiveSet,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Tree, Tree) {
        self.cross(a, b, set, rng).unwrap_or_else(|| (a.clone(), b.clone()))
    }
}

/// Subtree mutation: a random subtree is replaced by a grown one of depth at most
/// `max_depth` (and within the limits).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubtreeMutation {
    pub limits: Limits,
    /// Deepest new subtree.
    pub max_depth: usize,
}

impl SubtreeMutation {
    pub fn mutate(&self, t: &Tree, set: &PrimitiveSet, rng: &mut Xoshiro256PlusPlus) -> Tree {
        if t.is_empty() {
            return t.clone();
        }
        let depths = t.depths(set);
        for _ in 0..RETRIES {
            let i = rng.random_range(0..t.len());
            let end = t.subtree_end(i, set);
            let room_depth = self.limits.max_depth.saturating_sub(depths[i]);
            let depth = rng.random_range(0..=room_depth.min(self.max_depth));
            let budget = self.limits.max_size.saturating_sub(t.len() - (end - i));
            let Some(graft) = create::generate(set, Method::Grow, depth, budget, i == 0, rng)
            else {
                continue;
            };
            let child = splice(&t.nodes, i, end, &graft);
            if admissible(&child, set, &self.limits) {
                return child;
            }
        }
        t.clone()
    }
}

/// Point mutation: one node becomes another primitive of the same arity (a leaf another
/// terminal or constant), obeying the head rule at the head.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointMutation;

impl PointMutation {
    /// The mutated tree; unchanged if the chosen node has no alternative.
    pub fn mutate(&self, t: &Tree, set: &PrimitiveSet, rng: &mut Xoshiro256PlusPlus) -> Tree {
        if t.is_empty() {
            return t.clone();
        }
        let i = rng.random_range(0..t.len());
        let old = t.nodes[i];
        let mut alternatives: Vec<Node> = match old {
            Node::Func(f) => {
                let arity = set.functions[f as usize].arity;
                (0..set.functions.len())
                    .filter(|&g| g != f as usize && set.functions[g].arity == arity)
                    .map(|g| Node::Func(g as u16))
                    .collect()
            }
            Node::Term(_) | Node::Const(_) | Node::Coef(_) => {
                let mut v: Vec<Node> = (0..set.terminals.len())
                    .map(|k| Node::Term(k as u16))
                    .filter(|n| *n != old)
                    .collect();
                if let Some(c) = old.coef_value() {
                    // A coefficient: the same leaf with a perturbed value.
                    v.push(Node::coef(perturb(c, rng)));
                } else if !set.constants.is_empty() {
                    // A constant leaf: redraw its value (one choice, like one terminal).
                    let c = rng.random_range(0..set.constants.len()) as u16;
                    if Node::Const(c) != old {
                        v.push(Node::Const(c));
                    }
                }
                v
            }
        };
        if i == 0 {
            alternatives.retain(|n| n.allowed_at_head(set));
        }
        if alternatives.is_empty() {
            return t.clone();
        }
        let mut child = t.clone();
        child.nodes[i] = alternatives[rng.random_range(0..alternatives.len())];
        child
    }
}

/// `c` moved by a normal step of a tenth of its magnitude (at least 0.1), as Operon's
/// one-point mutation moves a coefficient; the result is finite.
pub fn perturb(c: f32, rng: &mut Xoshiro256PlusPlus) -> f32 {
    // Box-Muller: one standard normal from two uniforms.
    let (u1, u2): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random());
    let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
    let v = (f64::from(c) + 0.1 * f64::from(c.abs()).max(1.0) * z) as f32;
    if v.is_finite() { v } else { c }
}

/// The composition used by the generational algorithm: crossover with `crossover_rate`
/// (else copies), then per child with `mutation_rate` one mutation, a point mutation with
/// probability `point_rate` and a subtree mutation otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TreeOperators {
    pub limits: Limits,
    pub crossover_rate: f64,
    pub function_rate: f64,
    pub mutation_rate: f64,
    pub point_rate: f64,
    pub mutation_depth: usize,
    /// Trees hold real-valued coefficients ([`Node::Coef`]) instead of table constants:
    /// every constant a child receives from creation is lifted to a coefficient of the same
    /// value, and point mutation perturbs a coefficient instead of redrawing it.
    #[serde(default)]
    pub coefficients: bool,
}

impl Default for TreeOperators {
    /// Seed 001 §3.4: crossover 0.85, mutation 0.1; Koza's 90/10 point choice; subtree
    /// mutation grows at most 5 levels.
    fn default() -> Self {
        TreeOperators {
            limits: Limits::default(),
            crossover_rate: 0.85,
            function_rate: 0.9,
            mutation_rate: 0.1,
            point_rate: 0.5,
            mutation_depth: 5,
            coefficients: false,
        }
    }
}

impl TreeOperators {
    fn mutate(&self, t: Tree, set: &PrimitiveSet, rng: &mut Xoshiro256PlusPlus) -> Tree {
        if !rng.random_bool(self.mutation_rate.clamp(0.0, 1.0)) {
            return t;
        }
        if rng.random_bool(self.point_rate.clamp(0.0, 1.0)) {
            PointMutation.mutate(&t, set, rng)
        } else {
            SubtreeMutation { limits: self.limits, max_depth: self.mutation_depth }
                .mutate(&t, set, rng)
        }
    }
}

impl TreeVariation for TreeOperators {
    fn vary(
        &self,
        a: &Tree,
        b: &Tree,
        set: &PrimitiveSet,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Tree, Tree) {
        let (ca, cb) = if rng.random_bool(self.crossover_rate.clamp(0.0, 1.0)) {
            SubtreeCrossover { limits: self.limits, function_rate: self.function_rate }
                .vary(a, b, set, rng)
        } else {
            (a.clone(), b.clone())
        };
        let (mut ca, mut cb) = (self.mutate(ca, set, rng), self.mutate(cb, set, rng));
        if self.coefficients {
            ca.lift_constants(set);
            cb.lift_constants(set);
        }
        (ca, cb)
    }
}
