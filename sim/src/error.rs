//! Error types. Configuration problems name the offending field, its value and what is allowed,
//! so a user editing an experiment TOML file can fix it without reading the source.

use thiserror::Error;

/// A configuration value is out of range or malformed.
///
/// Displays as `"arena.obstacles[2].mass = -1: must be > 0"`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field} = {value}: {expected}")]
pub struct ConfigError {
    /// Dotted path of the field, e.g. `arena.obstacles[2].mass`.
    pub field: String,
    /// The offending value, as written by `Debug`.
    pub value: String,
    /// What would have been accepted.
    pub expected: String,
}

impl ConfigError {
    pub(crate) fn new(
        field: impl Into<String>,
        value: impl std::fmt::Debug,
        expected: impl Into<String>,
    ) -> Self {
        ConfigError { field: field.into(), value: format!("{value:?}"), expected: expected.into() }
    }
}

/// Errors returned by [`crate::World`] operations.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// Invalid arena or robot configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Random placement found no collision-free pose (the arena is too crowded).
    #[error("no free pose for a body of radius {radius} m after {attempts} attempts")]
    NoFreePose { radius: f64, attempts: u32 },
}

/// Checks used by the `validate()` functions; each returns the error naming `field`.
pub(crate) mod check {
    use super::ConfigError;

    pub fn finite(field: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(ConfigError::new(field, v, "must be a finite number"))
        }
    }
    pub fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(ConfigError::new(field, v, "must be > 0"))
        }
    }
    pub fn non_negative(field: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(ConfigError::new(field, v, "must be >= 0"))
        }
    }
    pub fn range(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(ConfigError::new(field, v, format!("must be in [{lo}, {hi}]")))
        }
    }
    pub fn point(field: &str, p: [f64; 2]) -> Result<(), ConfigError> {
        // parry2d works in f32; keep coordinates where f32 still resolves tenths of a millimetre.
        if p.iter().all(|v| v.is_finite() && v.abs() <= 1000.0) {
            Ok(())
        } else {
            Err(ConfigError::new(field, p, "coordinates must be finite and within ±1000 m"))
        }
    }
}
