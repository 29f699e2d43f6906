//! The GA's operators: rank-based parent selection, one-point crossover, Gaussian mutation.

use rand::{Rng, RngExt};

/// Standard normal variates by the Box–Muller transform.
///
/// Written out rather than taken from a distributions crate so that the variate sequence
/// for a seed is defined here and stays the same across dependency upgrades (saved runs
/// resume identically). One variate per call: the second of each pair is dropped, which
/// keeps the generator's position a function of the number of calls alone.
#[derive(Clone, Copy, Debug)]
pub struct Gaussian;

impl Gaussian {
    /// A variate with mean 0 and standard deviation `sigma`.
    pub fn sample<R: Rng + ?Sized>(self, rng: &mut R, sigma: f64) -> f64 {
        // 1 − U lies in ]0, 1], so the logarithm is finite.
        let u1 = 1.0 - rng.random::<f64>();
        let u2 = rng.random::<f64>();
        sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Index of a parent among `n` ranked survivors (0 is the best), chosen with probability
/// proportional to `n − rank` (linear rank selection: the best is `n` times as likely as the
/// worst survivor). Rank rather than fitness proportion, so the pressure does not depend on
/// the fitness scale, which differs per experiment.
pub fn rank_select<R: Rng + ?Sized>(rng: &mut R, n: usize) -> usize {
    debug_assert!(n >= 1);
    let total = n * (n + 1) / 2;
    let mut ticket = rng.random_range(0..total);
    for rank in 0..n {
        let weight = n - rank;
        if ticket < weight {
            return rank;
        }
        ticket -= weight;
    }
    n - 1
}

/// One-point crossover (§3.4.2): a cut point in 1..len is drawn, and the child takes the
/// genes left of it from `a` and the rest from `b`. A genome of one gene is copied from `a`.
pub fn one_point_crossover<R: Rng + ?Sized>(rng: &mut R, a: &[f64], b: &[f64]) -> Vec<f64> {
    debug_assert_eq!(a.len(), b.len());
    if a.len() < 2 {
        return a.to_vec();
    }
    let cut = rng.random_range(1..a.len());
    a[..cut].iter().chain(&b[cut..]).copied().collect()
}

/// Mutates each gene with probability `prob` by adding a Gaussian variate of standard
/// deviation `sigma`, then clamps it into `[lo, hi]`.
pub fn mutate<R: Rng + ?Sized>(
    rng: &mut R,
    genes: &mut [f64],
    prob: f64,
    sigma: f64,
    lo: f64,
    hi: f64,
) {
    for g in genes {
        if rng.random_bool(prob) {
            *g = (*g + Gaussian.sample(rng, sigma)).clamp(lo, hi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn rank_selection_follows_linear_weights() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut counts = [0usize; 4];
        for _ in 0..100_000 {
            counts[rank_select(&mut rng, 4)] += 1;
        }
        // Expected 40 %, 30 %, 20 %, 10 %.
        for (c, want) in counts.iter().zip([0.4, 0.3, 0.2, 0.1]) {
            let f = *c as f64 / 100_000.0;
            assert!((f - want).abs() < 0.01, "{counts:?}");
        }
    }

    #[test]
    fn crossover_takes_a_prefix_and_a_suffix() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let a = [0.0; 8];
        let b = [1.0; 8];
        for _ in 0..100 {
            let c = one_point_crossover(&mut rng, &a, &b);
            let cut = c.iter().position(|&g| g == 1.0).expect("suffix from b is non-empty");
            assert!(cut >= 1 && c[cut..].iter().all(|&g| g == 1.0), "{c:?}");
        }
    }

    #[test]
    fn gaussian_has_the_requested_moments_and_mutation_clamps() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let xs: Vec<f64> = (0..100_000).map(|_| Gaussian.sample(&mut rng, 0.1)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.002 && (var.sqrt() - 0.1).abs() < 0.002, "{mean} {var}");
        let mut g = vec![0.99; 1000];
        mutate(&mut rng, &mut g, 1.0, 0.5, 0.0, 1.0);
        assert!(g.iter().all(|&x| (0.0..=1.0).contains(&x)));
        assert!(g.contains(&1.0) && g.iter().any(|&x| x < 0.9));
        let mut h = vec![0.5; 1000];
        mutate(&mut rng, &mut h, 0.15, 0.1, 0.0, 1.0);
        let changed = h.iter().filter(|&&x| x != 0.5).count();
        assert!((100..200).contains(&changed), "{changed} of 1000 at p = 0.15");
    }
}
