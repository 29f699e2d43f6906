//! The f32 edge values that every differential test and fuzz target feeds the backends:
//! one list, so that a value added for one backend is checked against all of them.
//!
//! Each one is a case where an f32 backend can round, propagate or compare differently
//! from the interpreter: both signed zeros, ±1 (identities of `*` and `/`, the ends of the
//! sigmoid's range), NaN, both infinities and a subnormal (flush-to-zero modes). Tests that
//! need more (another NaN sign, magnitudes near the range of `exp`, …) append their own
//! with [`f32_edges_and`], which keeps this list as the prefix.

/// Signed zeros, ±1, NaN, ±∞ and a subnormal, in the order the tests index them.
pub const F32_EDGES: [f32; 8] =
    [0.0, -0.0, 1.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e-40];

/// [`F32_EDGES`] followed by `extra`, as an array (usable in a `const`). `N` must be
/// `8 + M`: a mismatch fails at compile time where the result is a `const`.
pub const fn f32_edges_and<const M: usize, const N: usize>(extra: [f32; M]) -> [f32; N] {
    assert!(N == F32_EDGES.len() + M, "N = F32_EDGES.len() + M");
    let mut out = [0.0; N];
    let mut i = 0;
    while i < N {
        out[i] = if i < F32_EDGES.len() { F32_EDGES[i] } else { extra[i - F32_EDGES.len()] };
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extras_follow_the_shared_prefix_bit_for_bit() {
        const ALL: [f32; 10] = f32_edges_and([-f32::NAN, 2.5]);
        let bits: Vec<u32> = ALL.iter().map(|x| x.to_bits()).collect();
        let want: Vec<u32> =
            F32_EDGES.iter().chain(&[-f32::NAN, 2.5]).map(|x| x.to_bits()).collect();
        assert_eq!(bits, want);
    }
}
