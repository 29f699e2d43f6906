//! The Pareto front of error against size over a whole run: for every tree size the best
//! tree seen so far (first of equals), and from those the trees that no smaller tree
//! matches. A regression run reports the front and chooses its model from it
//! ([`Front::choose`]: the smallest tree within a tolerance of the best error), so that a
//! tiny gain in training error does not buy a much larger formula.

use super::genome::Tree;
use crate::selection::rank_key;

/// Best (error, tree) per size, over every population offered.
#[derive(Clone, Debug, Default)]
pub struct Front {
    by_size: Vec<Option<(f64, Tree)>>,
}

impl Front {
    /// Offers every member (in order; a tree replaces the one of its size only if strictly
    /// better, so the result does not depend on anything but the members and their order).
    pub fn offer(&mut self, population: &[Tree], errors: &[f64]) {
        for (t, &e) in population.iter().zip(errors) {
            if !e.is_finite() || t.is_empty() {
                continue;
            }
            let s = t.len();
            if s >= self.by_size.len() {
                self.by_size.resize(s + 1, None);
            }
            let better = match &self.by_size[s] {
                Some((old, _)) => rank_key(e) < rank_key(*old),
                None => true,
            };
            if better {
                self.by_size[s] = Some((e, t.clone()));
            }
        }
    }

    /// Every size's best tree, by increasing size (dominated ones included).
    pub fn trees(&self) -> impl Iterator<Item = &Tree> {
        self.by_size.iter().flatten().map(|(_, t)| t)
    }

    /// The non-dominated points by increasing size (and so strictly decreasing error).
    pub fn points(&self) -> Vec<(f64, &Tree)> {
        let mut out: Vec<(f64, &Tree)> = Vec::new();
        for (e, t) in self.by_size.iter().flatten() {
            if out.last().is_none_or(|(best, _)| *e < *best) {
                out.push((*e, t));
            }
        }
        out
    }

    /// The index in [`Front::points`] of the smallest tree whose error is at most the best
    /// error plus `tolerance` (`None` for an empty front).
    pub fn choose(&self, tolerance: f64) -> Option<usize> {
        let points = self.points();
        let best = points.last()?.0;
        points.iter().position(|(e, _)| *e <= best + tolerance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tree::genome::Node;

    fn tree(n: usize) -> Tree {
        Tree::new(vec![Node::Term(0); n])
    }

    #[test]
    fn keeps_the_non_dominated_best_and_chooses_the_smallest_within_tolerance() {
        let mut f = Front::default();
        f.offer(&[tree(5), tree(3), tree(9), tree(7)], &[0.5, 1.0, 0.1, 0.6]);
        f.offer(&[tree(3), tree(1), tree(9)], &[0.9, f64::NAN, 0.1]);
        let p: Vec<(f64, usize)> = f.points().iter().map(|(e, t)| (*e, t.len())).collect();
        // Size 7 (0.6) is dominated by size 5 (0.5); NaN never enters.
        assert_eq!(p, vec![(0.9, 3), (0.5, 5), (0.1, 9)]);
        assert_eq!(f.choose(0.0), Some(2));
        assert_eq!(f.choose(0.45), Some(1));
        assert_eq!(f.choose(1.0), Some(0));
        assert_eq!(Front::default().choose(1.0), None);
    }
}
