//! The one range check of the experiment files: `field = value: must be in lo..=hi`.
//!
//! Every config's `validate` reports a value out of its range the same way, naming the field
//! (as `section.key`), the value read and the allowed values; the caller adds the file's name.
//! Written as `lo <= v && v <= hi`, so that NaN (false both ways) is refused, which
//! `v < lo || v > hi` would let through.

use std::fmt::Display;

/// `Ok` if `lo <= v <= hi`, else `field = v: must be in lo..=hi`.
pub fn within<T: PartialOrd + Display>(field: &str, v: T, lo: T, hi: T) -> Result<(), String> {
    within_because(field, v, lo, hi, "")
}

/// As [`within`], for a bound that comes from another field: `note` (when not empty) names
/// it, as `field = v: must be in lo..=hi (note)`.
pub fn within_because<T: PartialOrd + Display>(
    field: &str,
    v: T,
    lo: T,
    hi: T,
    note: &str,
) -> Result<(), String> {
    if lo <= v && v <= hi {
        return Ok(());
    }
    let note = if note.is_empty() { String::new() } else { format!(" ({note})") };
    Err(format!("{field} = {v}: must be in {lo}..={hi}{note}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_passes_and_outside_names_field_value_and_range() {
        assert_eq!(within("a.n", 3, 1, 3), Ok(()));
        assert_eq!(within("a.x", 0.0, 0.0, 1.0), Ok(()));
        assert_eq!(within("a.n", 0, 1, 3).unwrap_err(), "a.n = 0: must be in 1..=3");
        assert_eq!(within("a.x", 1.5, 0.0, 1.0).unwrap_err(), "a.x = 1.5: must be in 0..=1");
        assert_eq!(
            within_because("m.p", 9usize, 0, 7, "m.size - 1").unwrap_err(),
            "m.p = 9: must be in 0..=7 (m.size - 1)"
        );
    }

    #[test]
    fn nan_and_infinities_are_refused() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = within("a.x", v, -1e300, 1e300).unwrap_err();
            assert!(err.starts_with(&format!("a.x = {v}: must be in")), "{err}");
        }
    }
}
