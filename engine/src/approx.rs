//! The f32 machine's transcendental functions, defined as fixed sequences of IEEE single
//! precision operations, so that vector code can compute exactly the same values.
//!
//! Each function here is the reference semantics of its operation (the interpreter, the
//! batched interpreter, constant folding and the Cranelift tier's calls all run it); the x86
//! tier emits the very same operations, lane by lane, in the same order. Every step is one
//! of: an IEEE `+ − ×` (no fused multiply-add, so hosts without FMA agree), a round to the
//! nearest integer with ties to even (`vroundps`), a conversion to `i32` with x86's rule for
//! out-of-range and NaN inputs ([`cvt_i32`]), an integer add, subtract, shift or mask on the
//! bits, a compare-and-select, or `min`/`max` with x86's operand-order rule ([`min_ps`],
//! [`max_ps`]). Range reductions are Cody-Waite splits whose leading parts have few enough
//! significant bits that their products with the reduction multiple are exact; polynomials
//! are evaluated by Horner's rule with coefficients from Cephes (exp, log) and a minimax fit
//! (sin). Measured errors, the domains they hold on, and the special values are in
//! `docs/transcendentals.md`.

// Constants keep the digits of the values they were derived from (Cephes's tables, the
// exact splits of π); each rounds to the f32 intended. `p = p + c` spells out one IEEE
// operation per line, as the x86 tier emits them.
#![allow(clippy::excessive_precision, clippy::assign_op_pattern)]

/// `1/π`, the multiplier that finds the reduction multiple of sin and cos.
pub const FRAC_1_PI: f32 = std::f32::consts::FRAC_1_PI;
/// π as `PI_A + PI_B + PI_C` (≈ 61 bits): `PI_A` and `PI_B` have 13 significant bits, so
/// their products with a multiple of ½ below 2^10 are exact.
pub const PI_A: f32 = 3.1416015625;
pub const PI_B: f32 = -8.909_031_748_771_667e-6;
pub const PI_C: f32 = 1.215_420_125_655_342e-10;
/// The reduced argument of sin/cos is clamped to ±this (π/2 rounded up), so that outside the
/// accurate domain (where the reduction loses its exactness) results stay in [-1, 1].
pub const SIN_CLAMP: f32 = std::f32::consts::FRAC_PI_2;
/// Odd minimax polynomial for sin on [-π/2, π/2]: `r + r·z·(S3 + z·(S5 + ...))`, `z = r²`.
pub const SIN_COEFFS: [f32; 5] =
    [-2.386_834_6e-8, 2.752_397_1e-6, -1.984_083_3e-4, 8.333_330_7e-3, -1.666_666_6e-1];

/// exp's input is clamped to `[EXP_LO, EXP_HI]`: below, the result rounds to 0; above, it
/// overflows to +inf; and within, the scale `2^k` stays in two normal factors.
pub const EXP_LO: f32 = -104.0;
pub const EXP_HI: f32 = 89.0;
pub const LOG2_E: f32 = std::f32::consts::LOG2_E;
/// ln 2 as `LN2_A + LN2_B` (Cephes): `LN2_A` has 9 significant bits.
pub const LN2_A: f32 = 0.693_359_375;
pub const LN2_B: f32 = -2.121_944_4e-4;
/// Cephes expf: `e^r ≈ 1 + r + r²·P(r)` on [-ln2/2, ln2/2], highest degree first.
pub const EXP_COEFFS: [f32; 6] =
    [1.987_569_1e-4, 1.398_199_9e-3, 8.333_452e-3, 4.166_579_6e-2, 1.666_666_5e-1, 5.000_000_1e-1];

/// ln 2 as `LOG_LN2_A + LOG_LN2_B` for log: `LOG_LN2_A` is ln 2 truncated to 16 bits, so that
/// both parts are positive (`k·LN2_A` and `k·LN2_B` then add up to +inf, not NaN, when
/// `k` is +inf) and `k·LOG_LN2_A` is exact for every `|k| ≤ 255`.
pub const LOG_LN2_A: f32 = 0.693_145_751_953_125;
pub const LOG_LN2_B: f32 = 1.428_606_8e-6;

/// The bits of √½: subtracting them splits `x` into `2^k·m` with `m` in [√½, √2).
pub const LOG_SPLIT: i32 = 0x3F35_04F3;
pub const MANTISSA: i32 = 0x007F_FFFF;
/// Cephes logf: `log(1+f) ≈ f − f²/2 + f³·P(f)` on [√½−1, √2−1], highest degree first.
pub const LOG_COEFFS: [f32; 9] = [
    7.037_683_6e-2,
    -1.151_461e-1,
    1.167_699_9e-1,
    -1.242_014_1e-1,
    1.424_932_3e-1,
    -1.666_805_8e-1,
    2.000_071_4e-1,
    -2.499_999_4e-1,
    3.333_333_1e-1,
];

/// `cvtps2dq`: round to nearest even; NaN and values outside the `i32` range give `i32::MIN`.
#[inline(always)]
pub fn cvt_i32(x: f32) -> i32 {
    let r = x.round_ties_even();
    if (-2147483648.0..2147483648.0).contains(&r) { r as i32 } else { i32::MIN }
}

/// `minps(a, b)`: `a` if `a < b`, else `b` (so a NaN in either place gives `b`).
#[inline(always)]
pub fn min_ps(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// `maxps(a, b)`: `a` if `a > b`, else `b`.
#[inline(always)]
pub fn max_ps(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// `x − k·π` by Cody-Waite, clamped to ±[`SIN_CLAMP`] (NaN passes).
#[inline(always)]
fn reduce_pi(x: f32, k: f32) -> f32 {
    let r = ((x - k * PI_A) - k * PI_B) - k * PI_C;
    max_ps(-SIN_CLAMP, min_ps(SIN_CLAMP, r))
}

/// `sin(r)` on [-π/2, π/2], after the sign of `r` is flipped where `n` is odd.
#[inline(always)]
fn sin_poly(r: f32, n: i32) -> f32 {
    let r = f32::from_bits(r.to_bits() ^ (n.wrapping_shl(31) as u32));
    let z = r * r;
    let [c11, c9, c7, c5, c3] = SIN_COEFFS;
    let mut q = z * c11;
    q = q + c9;
    q = q * z;
    q = q + c7;
    q = q * z;
    q = q + c5;
    q = q * z;
    q = q + c3;
    q = q * z;
    q = q * r;
    r + q
}

/// `sin x = (−1)^k sin(x − kπ)`, `k` the nearest integer to `x/π`.
#[inline(always)]
pub fn sin(x: f32) -> f32 {
    let k = (x * FRAC_1_PI).round_ties_even();
    let r = reduce_pi(x, k);
    sin_poly(r, cvt_i32(k))
}

/// `cos x = (−1)^(k+1) sin(x − (k+½)π)`, `k` the nearest integer to `x/π − ½`: a reduction
/// to the zeros of cos, so that it is as accurate near them as sin is near its own.
#[inline(always)]
pub fn cos(x: f32) -> f32 {
    let k = (x * FRAC_1_PI - 0.5).round_ties_even();
    let h = k + 0.5;
    let r = reduce_pi(x, h);
    sin_poly(r, cvt_i32(h + 0.5))
}

/// `e^x = 2^k·e^r`, `k` the nearest integer to `x·log2 e`; the scale is applied as two
/// factors `2^(k>>1)·2^(k−(k>>1))` so that overflow to +inf and gradual underflow happen in
/// the last multiplication, rounded once.
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    let t = max_ps(EXP_LO, min_ps(EXP_HI, x));
    let k = (t * LOG2_E).round_ties_even();
    let mut r = t - k * LN2_A;
    r = r - k * LN2_B;
    let mut p = r * EXP_COEFFS[0];
    for c in &EXP_COEFFS[1..] {
        p = p + c;
        p = p * r;
    }
    p = p * r;
    p = p + r;
    p = p + 1.0;
    let n = cvt_i32(k);
    let h = n >> 1;
    let n2 = n.wrapping_sub(h);
    let scale = |e: i32| f32::from_bits(e.wrapping_add(127).wrapping_shl(23) as u32);
    p = p * scale(h);
    p * scale(n2)
}

/// Protected logarithm `log|x|`: `log 0 = 0`; inputs below the smallest normal float count
/// as it (`log` of a subnormal is `log 2^-126`); `+inf` and NaN come out as they went in.
#[inline(always)]
pub fn log(a: f32) -> f32 {
    let mut x = a.abs();
    if x == 0.0 {
        x = 1.0;
    }
    x = max_ps(f32::MIN_POSITIVE, x);
    let special = x.is_nan() || x == f32::INFINITY;
    let ix = (x.to_bits() as i32).wrapping_sub(LOG_SPLIT);
    let mut kf = (ix >> 23) as f32;
    if special {
        kf = x;
    }
    let f = f32::from_bits(((ix & MANTISSA).wrapping_add(LOG_SPLIT)) as u32) - 1.0;
    let mut p = f * LOG_COEFFS[0];
    for c in &LOG_COEFFS[1..] {
        p = p + c;
        p = p * f;
    }
    p = p - 0.5;
    p = p * f;
    p = p * f;
    p = p + f;
    p = p + kf * LOG_LN2_B;
    p + kf * LOG_LN2_A
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between `got` and the correctly rounded `want`.
    fn ulps(got: f32, want: f64) -> f64 {
        let w = want as f32;
        if got == w {
            return 0.0;
        }
        let ord = |v: f32| {
            let b = v.to_bits() as i32;
            if b < 0 { i32::MIN.wrapping_sub(b) as i64 } else { b as i64 }
        };
        (ord(got) - ord(w)).unsigned_abs() as f64
    }

    /// Max ulp and absolute error of `f` against `g` over every `step`-th f32 in `[lo, hi]`.
    fn sweep(f: fn(f32) -> f32, g: fn(f64) -> f64, lo: f32, hi: f32, step: u32) -> (f64, f64) {
        let (mut u, mut e) = (0.0f64, 0.0f64);
        let mut check = |x: f32| {
            let got = f(x);
            let want = g(x as f64);
            u = u.max(ulps(got, want));
            e = e.max((got as f64 - want).abs());
        };
        for (from, to) in [(lo.max(0.0), hi), ((-hi).max(0.0), -lo)] {
            if to < from {
                continue;
            }
            let mut b = from.to_bits();
            while b <= to.to_bits() {
                let x = f32::from_bits(b);
                check(x);
                check(-x);
                b += step;
            }
        }
        (u, e)
    }

    // Dense sweeps (about 10^6 values each, well under a second in release) of the bounds
    // `docs/transcendentals.md` documents from exhaustive runs of the
    // `transcendental_errors` example.
    #[test]
    fn sin_cos_error_bounds() {
        let pi = std::f32::consts::PI;
        for (name, f, g) in
            [("sin", sin as fn(f32) -> f32, f64::sin as fn(f64) -> f64), ("cos", cos, f64::cos)]
        {
            let (u, e) = sweep(f, g, -pi, pi, 1024);
            assert!(u <= 3.0 && e <= 1.6e-7, "{name} on [-π, π]: {u} ulp, {e:e} abs");
            let (_, e) = sweep(f, g, -100.0, 100.0, 1021);
            assert!(e <= 1.6e-7, "{name} on [-100, 100]: {e:e} abs");
        }
    }

    #[test]
    fn exp_error_bounds() {
        let (u, _) = sweep(exp, f64::exp, -87.0, 88.0, 1024);
        assert!(u <= 2.0, "exp on [-87, 88]: {u} ulp");
    }

    #[test]
    fn log_error_bounds() {
        let log_abs = |x: f64| x.abs().ln();
        let (u, e) = sweep(log, log_abs, f32::MIN_POSITIVE, f32::MAX, 2048);
        assert!(u <= 2.0 && e <= 1e-5, "log on normal floats: {u} ulp, {e:e} abs");
    }

    #[test]
    fn special_values() {
        assert!(sin(f32::NAN).is_nan() && sin(f32::INFINITY).is_nan());
        assert!(cos(f32::NAN).is_nan() && cos(f32::NEG_INFINITY).is_nan());
        // x − 0·π is +0 for both zeros.
        assert_eq!(sin(0.0).to_bits(), 0);
        assert_eq!(sin(-0.0).to_bits(), 0);
        assert_eq!(cos(0.0), 1.0);
        for x in [1e5f32, -3e7, 1e20, f32::MAX, -f32::MAX] {
            assert!(sin(x).abs() <= 1.0 && cos(x).abs() <= 1.0, "bounded at {x}");
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f32::INFINITY), f32::INFINITY);
        assert_eq!(exp(89.0), f32::INFINITY);
        assert_eq!(exp(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp(-104.0), 0.0);
        assert!(exp(-100.0) > 0.0, "gradual underflow");
        assert!(exp(f32::NAN).is_nan());
        assert_eq!(log(0.0).to_bits(), 0);
        assert_eq!(log(-0.0).to_bits(), 0);
        assert_eq!(log(1.0), 0.0);
        assert_eq!(log(f32::INFINITY), f32::INFINITY);
        assert_eq!(log(f32::NEG_INFINITY), f32::INFINITY);
        assert!(log(f32::NAN).is_nan());
        assert_eq!(log(1e-40), log(f32::MIN_POSITIVE));
    }
}
