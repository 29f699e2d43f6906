//! The activation function and input sanitising shared by the reference and the JIT.
//!
//! The logistic function is computed with basic IEEE operations only (no `exp`, no fused
//! multiply-add), so that scalar Rust code and vector JIT code round identically:
//! `σ(x) = 0.5 + 0.5 · tanh(x/2)`, with `tanh` by the (7, 6) Padé approximant of Lambert's
//! continued fraction, `u(u⁶ + 378u⁴ + 17325u² + 135135) / (28u⁶ + 3150u⁴ + 62370u² + 135135)`,
//! its argument clamped to ±[`U_MAX`] (where the approximant is just below 1) and its value
//! to [−1, 1]. The absolute error against the exact logistic is below 5·10⁻⁵ everywhere
//! (tested). Clamps are compare-and-select (`if a > b { b } else { a }`), which the JIT
//! reproduces with `fcmp` + `bitselect`; `f32::min` would differ from Cranelift's `fmin` on
//! signed zeros.

/// Bound of the `tanh` argument: the approximant reaches 1 at ≈4.9718.
pub const U_MAX: f32 = 4.97;

/// Inputs are clamped to ±`INPUT_LIMIT` (after NaN → 0), so that sums stay finite.
pub const INPUT_LIMIT: f32 = 1.0e6;

/// The approximant's coefficients, in the order the evaluation uses them.
pub const P: [f32; 3] = [378.0, 17325.0, 135135.0];
pub const Q: [f32; 4] = [28.0, 3150.0, 62370.0, 135135.0];

/// The logistic function's approximation (see the module documentation for the exact
/// operation order).
#[inline]
pub fn sigmoid(x: f32) -> f32 {
    let u = 0.5 * x;
    let u = if u > U_MAX { U_MAX } else { u };
    let u = if u < -U_MAX { -U_MAX } else { u };
    let u2 = u * u;
    let num = u * (((u2 + P[0]) * u2 + P[1]) * u2 + P[2]);
    let den = ((Q[0] * u2 + Q[1]) * u2 + Q[2]) * u2 + Q[3];
    let t = num / den;
    let t = if t > 1.0 { 1.0 } else { t };
    let t = if t < -1.0 { -1.0 } else { t };
    0.5 + 0.5 * t
}

/// NaN becomes 0; other values are clamped to ±[`INPUT_LIMIT`].
#[inline]
pub fn sanitize_input(x: f32) -> f32 {
    #[allow(clippy::eq_op)]
    let x = if x != x { 0.0 } else { x };
    let x = if x > INPUT_LIMIT { INPUT_LIMIT } else { x };
    if x < -INPUT_LIMIT { -INPUT_LIMIT } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_to_the_logistic_and_nearly_monotone() {
        let mut prev = 0.0f32;
        for i in 0..=400_000 {
            let x = -20.0 + i as f32 * 1e-4;
            let s = sigmoid(x);
            let exact = 1.0 / (1.0 + (-(x as f64)).exp());
            assert!((s as f64 - exact).abs() < 5e-5, "σ({x}) = {s}, exact {exact}");
            // Monotone up to rounding (the f32 rational function jitters by an ulp or so).
            assert!(s >= prev - 1e-6, "not monotone at {x}");
            prev = s;
        }
        assert_eq!(sigmoid(0.0), 0.5);
        assert_eq!((sigmoid(f32::MAX), sigmoid(f32::MIN)), (sigmoid(1e3), sigmoid(-1e3)));
    }

    #[test]
    fn inputs_are_made_finite() {
        assert_eq!(sanitize_input(f32::NAN), 0.0);
        assert_eq!(sanitize_input(f32::INFINITY), INPUT_LIMIT);
        assert_eq!(sanitize_input(f32::NEG_INFINITY), -INPUT_LIMIT);
        assert_eq!(sanitize_input(0.25), 0.25);
    }
}
