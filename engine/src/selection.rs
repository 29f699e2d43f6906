//! Selection: who competes, who reproduces, who is replaced.
//!
//! Selection runs in two phases so that a non-stationary objective can re-score exactly the
//! competitors before they are compared (the paper's step 2):
//! 1. [`Selection::competitors`] draws the members that take part (RNG only);
//! 2. [`Selection::matings`] ranks them by error and pairs parents with the slots their two
//!    offspring will overwrite.
//!
//! * [`SteadyStateTournament`]: Nordin's cycle — pick 4 distinct members, the best 2 are the
//!   parents of 2 offspring, which replace the worst 2. Many disjoint tournaments can be
//!   drawn at once (a *batch*); being disjoint, applying them together equals applying them
//!   one after the other.
//! * [`GenerationalTournament`]: a whole new population from k-tournaments, with elitism,
//!   for comparison.
//!
//! Errors: lower is better; NaN ranks as +inf; ties go to the member drawn first.

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

/// One reproduction event: two parents (population indices, better first) and the slots
/// their two children overwrite (`None`: the child is discarded).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mating {
    pub parents: [usize; 2],
    pub replace: [Option<usize>; 2],
}

/// A selection scheme.
pub trait Selection: Send + Sync {
    /// The members that compete in the next round (distinct indices).
    fn competitors(&self, population: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<usize>;

    /// Ranks the `competitors` (as returned by [`Selection::competitors`]) by `errors`
    /// (indexed by population slot) and returns the reproduction events.
    fn matings(
        &self,
        competitors: &[usize],
        errors: &[f64],
        rng: &mut Xoshiro256PlusPlus,
    ) -> Vec<Mating>;
}

/// NaN sorts as the worst error.
#[inline]
pub fn rank_key(e: f64) -> f64 {
    if e.is_nan() { f64::INFINITY } else { e }
}

/// `k` distinct indices of `0..n` (partial Fisher-Yates on a sparse swap map, so the cost is
/// O(k) even for huge populations).
pub fn distinct(n: usize, k: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<usize> {
    let k = k.min(n);
    let mut swaps: std::collections::HashMap<usize, usize> =
        std::collections::HashMap::with_capacity(2 * k);
    let mut out = Vec::with_capacity(k);
    for i in 0..k {
        let j = rng.random_range(i..n);
        let vj = *swaps.get(&j).unwrap_or(&j);
        let vi = *swaps.get(&i).unwrap_or(&i);
        swaps.insert(j, vi);
        out.push(vj);
    }
    out
}

/// Nordin's steady-state tournament, `batch` disjoint tournaments of `size` at a time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SteadyStateTournament {
    /// Members per tournament (4 in the paper; at least 4, so that winners and losers differ).
    pub size: usize,
    /// Disjoint tournaments per round.
    pub batch: usize,
}

impl Default for SteadyStateTournament {
    fn default() -> Self {
        SteadyStateTournament { size: 4, batch: 1 }
    }
}

impl Selection for SteadyStateTournament {
    fn competitors(&self, population: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<usize> {
        let groups = self.batch.min(population / self.size.max(1)).max(1);
        distinct(population, groups * self.size, rng)
    }

    fn matings(
        &self,
        competitors: &[usize],
        errors: &[f64],
        _rng: &mut Xoshiro256PlusPlus,
    ) -> Vec<Mating> {
        competitors
            .chunks(self.size.max(1))
            .filter(|g| g.len() >= 4)
            .map(|group| {
                let mut ranked: Vec<usize> = group.to_vec();
                // Stable: ties keep draw order.
                ranked.sort_by(|&x, &y| rank_key(errors[x]).total_cmp(&rank_key(errors[y])));
                let n = ranked.len();
                Mating {
                    parents: [ranked[0], ranked[1]],
                    replace: [Some(ranked[n - 1]), Some(ranked[n - 2])],
                }
            })
            .collect()
    }
}

/// Generational k-tournament selection: the `elitism` best members survive unchanged, every
/// other slot is filled by an offspring of two tournament winners.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GenerationalTournament {
    pub size: usize,
    pub elitism: usize,
}

impl GenerationalTournament {
    /// The best of `size` random members (with replacement across tournaments).
    pub fn tournament(&self, errors: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
        let mut best = rng.random_range(0..errors.len());
        for _ in 1..self.size.max(1) {
            let c = rng.random_range(0..errors.len());
            if rank_key(errors[c]) < rank_key(errors[best]) {
                best = c;
            }
        }
        best
    }
}

impl Selection for GenerationalTournament {
    /// Everybody competes in a generation.
    fn competitors(&self, population: usize, _rng: &mut Xoshiro256PlusPlus) -> Vec<usize> {
        (0..population).collect()
    }

    fn matings(
        &self,
        competitors: &[usize],
        errors: &[f64],
        rng: &mut Xoshiro256PlusPlus,
    ) -> Vec<Mating> {
        let n = competitors.len().min(errors.len());
        if n == 0 {
            return Vec::new();
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&x, &y| rank_key(errors[x]).total_cmp(&rank_key(errors[y])));
        let elites = self.elitism.min(n);
        // Slots to refill: all but the elites, in population order (deterministic).
        let mut keep = vec![false; n];
        for &e in &order[..elites] {
            keep[e] = true;
        }
        let slots: Vec<usize> = (0..n).filter(|&i| !keep[i]).collect();
        slots
            .chunks(2)
            .map(|pair| {
                let p1 = self.tournament(&errors[..n], rng);
                let p2 = self.tournament(&errors[..n], rng);
                Mating { parents: [p1, p2], replace: [Some(pair[0]), pair.get(1).copied()] }
            })
            .collect()
    }
}
