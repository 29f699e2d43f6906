//! Fitness: error measures, linear scaling and R², and the exact reduction order all backends
//! share.
//!
//! Per-case terms are computed in f64 (a product of two f32 values is exact in f64) and summed
//! into [`LANES`] interleaved accumulators: case `i` goes to lane `i % 16`. The lanes are then
//! combined in the fixed order of [`combine`]. This order is what a 4 × 4-lane SIMD loop
//! produces naturally, so the JIT can fuse the reduction into its kernel and still return the
//! same bits as the interpreter.
//!
//! Linear scaling (Keijzer 2003, as in Operon): the prediction `f` is replaced by `a + b·f`
//! with `a`, `b` the least-squares fit to the target, in closed form from the moments
//! Σf, Σf², Σf·y (the target's moments are constants of the data). It applies to MSE.

use serde::{Deserialize, Serialize};

use crate::cases::Cases;
use crate::machine::Value;

/// Number of interleaved accumulators of the reduction.
pub const LANES: usize = 16;

/// How prediction errors are summarised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// Sum of absolute errors (the paper's).
    Sae,
    /// Mean squared error.
    Mse,
}

impl std::str::FromStr for Metric {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sae" => Ok(Metric::Sae),
            "mse" => Ok(Metric::Mse),
            other => Err(format!("unknown metric '{other}' (allowed: sae, mse)")),
        }
    }
}

/// The fitness function of a regression run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
pub struct FitnessSpec {
    pub metric: Metric,
    /// Fit `a + b·f` before scoring (MSE only).
    pub linear_scaling: bool,
}

impl FitnessSpec {
    pub const fn sae() -> FitnessSpec {
        FitnessSpec { metric: Metric::Sae, linear_scaling: false }
    }
    pub const fn scaled_mse() -> FitnessSpec {
        FitnessSpec { metric: Metric::Mse, linear_scaling: true }
    }

    /// Which per-case sums the reduction needs.
    pub const fn terms(&self) -> Terms {
        match (self.linear_scaling, self.metric) {
            (true, _) => Terms::Moments,
            (false, Metric::Sae) => Terms::AbsError,
            (false, Metric::Mse) => Terms::SquaredError,
        }
    }
}

/// The quantities summed over cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Terms {
    /// One sum: |f − y|.
    AbsError,
    /// One sum: (f − y)².
    SquaredError,
    /// Three sums: f, f², f·y.
    Moments,
}

impl Terms {
    pub const fn count(self) -> usize {
        match self {
            Terms::Moments => 3,
            _ => 1,
        }
    }
}

/// Most reduction terms of any [`Terms`].
pub const MAX_TERMS: usize = 3;

/// The raw lane sums of a reduction: `sums[term][lane]` for the first `terms.count()` terms
/// (the rest stay zero). A fixed array: one is made per program evaluation, and at small
/// case counts an allocation is a noticeable part of the call. Equality compares the terms
/// in use only.
#[derive(Clone, Debug)]
pub struct LaneSums {
    pub terms: Terms,
    pub sums: [[f64; LANES]; MAX_TERMS],
}

impl PartialEq for LaneSums {
    fn eq(&self, other: &LaneSums) -> bool {
        self.terms == other.terms && self.lanes() == other.lanes()
    }
}

impl LaneSums {
    pub fn new(terms: Terms) -> LaneSums {
        LaneSums { terms, sums: [[0.0; LANES]; MAX_TERMS] }
    }

    /// The sums of the terms in use.
    pub fn lanes(&self) -> &[[f64; LANES]] {
        &self.sums[..self.terms.count()]
    }

    pub fn lanes_mut(&mut self) -> &mut [[f64; LANES]] {
        &mut self.sums[..self.terms.count()]
    }

    /// Adds the contribution of case number `case`, prediction `f`, target `y`.
    #[inline(always)]
    pub fn add<T: Value>(&mut self, case: usize, f: T, y: T) {
        let lane = case % LANES;
        let (f, y) = (f.to_f64(), y.to_f64());
        match self.terms {
            Terms::AbsError => self.sums[0][lane] += (f - y).abs(),
            Terms::SquaredError => {
                let d = f - y;
                self.sums[0][lane] += d * d;
            }
            Terms::Moments => {
                self.sums[0][lane] += f;
                self.sums[1][lane] += f * f;
                self.sums[2][lane] += f * y;
            }
        }
    }

    /// The combined value of each term (zero beyond `terms.count()`).
    pub fn totals(&self) -> [f64; MAX_TERMS] {
        self.sums.each_ref().map(combine)
    }
}

/// Combines 16 lane sums in the canonical order: lanes `l, l+4, l+8, l+12` pairwise, then the
/// four results pairwise.
#[inline]
pub fn combine(a: &[f64; LANES]) -> f64 {
    let t = |l: usize| (a[l] + a[4 + l]) + (a[8 + l] + a[12 + l]);
    (t(0) + t(1)) + (t(2) + t(3))
}

/// Constants of a data set's target, needed to finish a scaled reduction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetStats {
    pub n: usize,
    pub sum: f64,
    pub sum_sq: f64,
}

impl TargetStats {
    pub fn of<T: Value>(cases: &Cases<T>) -> TargetStats {
        let mut s = LaneSums::new(Terms::Moments);
        for (i, &y) in cases.target.iter().enumerate() {
            s.add(i, y, y);
        }
        let t = s.totals();
        TargetStats { n: cases.len(), sum: t[0], sum_sq: t[1] }
    }

    /// Σ(y − ȳ)².
    pub fn sst(&self) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        (self.sum_sq - self.sum * self.sum / self.n as f64).max(0.0)
    }
}

/// A program's score on a set of cases.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Lower is better; non-finite predictions give +inf.
    pub error: f64,
    /// Linear-scaling coefficients `(a, b)`: the model is `a + b·f`.
    pub scale: Option<(f64, f64)>,
}

impl Score {
    pub const WORST: Score = Score { error: f64::INFINITY, scale: None };
}

/// Turns lane sums into a score.
pub fn finish(spec: &FitnessSpec, sums: &LaneSums, target: &TargetStats) -> Score {
    debug_assert_eq!(sums.terms, spec.terms(), "sums of another fitness");
    let totals = sums.totals();
    let n = target.n.max(1) as f64;
    let sanitize = |e: f64| {
        if e.is_finite() { e.max(0.0) } else { f64::INFINITY }
    };
    match spec.terms() {
        Terms::AbsError => Score { error: sanitize(totals[0]), scale: None },
        Terms::SquaredError => Score { error: sanitize(totals[0] / n), scale: None },
        Terms::Moments => {
            let (sf, sff, sfy) = (totals[0], totals[1], totals[2]);
            if !(sf.is_finite() && sff.is_finite() && sfy.is_finite()) {
                return Score::WORST;
            }
            let var_f = sff - sf * sf / n;
            let cov = sfy - sf * target.sum / n;
            // A constant prediction: the best fit is the mean of the target.
            let b = if var_f > 1e-12 * sff.abs().max(1e-300) && var_f > 0.0 {
                cov / var_f
            } else {
                0.0
            };
            let a = (target.sum - b * sf) / n;
            // Σ(a + b f − y)² expanded in the moments.
            let sse = target.sum_sq - 2.0 * a * target.sum - 2.0 * b * sfy
                + n * a * a
                + 2.0 * a * b * sf
                + b * b * sff;
            Score { error: sanitize(sse / n), scale: Some((a, b)) }
        }
    }
}

/// R² of predictions against targets (1 − SSE/SST); `None` when the target is constant.
pub fn r_squared(pred: &[f64], target: &[f64]) -> Option<f64> {
    let n = target.len();
    if n == 0 || pred.len() != n {
        return None;
    }
    let mean = target.iter().sum::<f64>() / n as f64;
    let sst: f64 = target.iter().map(|y| (y - mean) * (y - mean)).sum();
    let sse: f64 = pred.iter().zip(target).map(|(f, y)| (f - y) * (f - y)).sum();
    if !sse.is_finite() {
        return Some(f64::NEG_INFINITY);
    }
    if sst <= 0.0 {
        return if sse == 0.0 { Some(1.0) } else { None };
    }
    Some(1.0 - sse / sst)
}
