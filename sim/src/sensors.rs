//! Sensor response models. Geometry (ray casting) lives in the world; this module turns a
//! measured distance into a reading, so the curves can be unit-tested and swapped per robot.

use crate::error::{ConfigError, check};
use serde::{Deserialize, Serialize};

/// Infrared proximity response.
///
/// Base curve, from Enki's Khepera/e-puck style IR model (Magnenat et al., Enki simulator):
/// `F(x) = m (c − x0²) / (x² − 2·x0·x + c)`, with `x` the distance in **cm** from the sensor to the
/// reflecting surface. With m = 1200, x0 = −0.9, c = 7 this gives ≈1061 at contact, 758 at 1 cm,
/// 347 at 3 cm, 181 at 5 cm — a long tail, whereas a real Khepera reads ~0 beyond ~5 cm. We
/// therefore cut the curve at `max_range` and rescale so the reading spans 0..=1023:
/// `reading(x) = 1023 · (F(x) − F(xmax)) / (F(0) − F(xmax))` for x < xmax, else 0.
/// With the default xmax = 5.5 cm: 1023 at contact, ≈680 at 1 cm, ≈214 at 3 cm, ≈27 at 5 cm.
///
/// Each sensor casts three rays (its axis and ±`ray_spread_deg`), combined by a weighted mean of
/// their readings (emission cone); Gaussian noise of σ = `noise_sigma` is then added and the
/// result rounded and clamped to 0..=1023.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IrModel {
    pub m: f64,
    pub x0: f64,
    pub c: f64,
    /// Metres; nothing further away is seen.
    pub max_range: f64,
    /// Angle of the two side rays from the sensor axis, degrees.
    pub ray_spread_deg: f64,
    /// Weights of the (left, centre, right) rays.
    pub ray_weights: [f64; 3],
    /// Standard deviation of additive Gaussian noise, in reading units.
    pub noise_sigma: f64,
}

impl Default for IrModel {
    fn default() -> Self {
        IrModel {
            m: 1200.0,
            x0: -0.9,
            c: 7.0,
            max_range: 0.055,
            ray_spread_deg: 15.0,
            ray_weights: [0.25, 0.5, 0.25],
            noise_sigma: 20.0,
        }
    }
}

/// Highest IR reading.
pub const IR_MAX: f64 = 1023.0;

impl IrModel {
    /// Enki base curve, x in cm.
    pub fn base(&self, x_cm: f64) -> f64 {
        self.m * (self.c - self.x0 * self.x0) / (x_cm * x_cm - 2.0 * self.x0 * x_cm + self.c)
    }

    /// Noise-free reading for a surface at `dist` metres (`None` = nothing in range).
    pub fn response(&self, dist: Option<f64>) -> f64 {
        let Some(d) = dist else { return 0.0 };
        if d >= self.max_range {
            return 0.0;
        }
        let xmax = self.max_range * 100.0;
        let far = self.base(xmax);
        let v = IR_MAX * (self.base(d.max(0.0) * 100.0) - far) / (self.base(0.0) - far);
        v.clamp(0.0, IR_MAX)
    }

    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        check::positive(&format!("{field}.m"), self.m)?;
        check::finite(&format!("{field}.x0"), self.x0)?;
        check::finite(&format!("{field}.c"), self.c)?;
        if self.c <= self.x0 * self.x0 {
            return Err(ConfigError::new(
                format!("{field}.c"),
                self.c,
                format!("must be > x0² = {}", self.x0 * self.x0),
            ));
        }
        check::range(&format!("{field}.max_range"), self.max_range, 1e-3, 1.0)?;
        check::range(&format!("{field}.ray_spread_deg"), self.ray_spread_deg, 0.0, 90.0)?;
        for (i, w) in self.ray_weights.iter().enumerate() {
            check::non_negative(&format!("{field}.ray_weights[{i}]"), *w)?;
        }
        if self.ray_weights.iter().sum::<f64>() <= 0.0 {
            return Err(ConfigError::new(
                format!("{field}.ray_weights"),
                self.ray_weights,
                "must not all be 0",
            ));
        }
        check::non_negative(&format!("{field}.noise_sigma"), self.noise_sigma)?;
        Ok(())
    }
}

/// Ambient-light response of the same sensors (brightness, higher = brighter; note the real
/// Khepera reports the inverse, ~500 dark to ~50 bright).
///
/// For each light not occluded by a wall, body or robot:
/// `1023 · intensity · max(0, cos φ) / (1 + (d / 0.1 m)²)`, φ the angle between the sensor axis
/// and the light, d the distance; contributions are summed, noise added, clamped to 0..=1023.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightModel {
    pub noise_sigma: f64,
}

impl Default for LightModel {
    fn default() -> Self {
        LightModel { noise_sigma: 5.0 }
    }
}

impl LightModel {
    pub fn response(&self, intensity: f64, dist: f64, cos_angle: f64) -> f64 {
        IR_MAX * intensity * cos_angle.max(0.0) / (1.0 + (dist / 0.1).powi(2))
    }
}

/// Standard normal sample (rand_distr's ziggurat `StandardNormal`; its libm arithmetic gives the
/// same numbers on every platform, which seeded runs rely on).
pub(crate) fn gaussian<R: rand::Rng + ?Sized>(rng: &mut R) -> f64 {
    rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn curve_is_monotone_and_cut() {
        let m = IrModel::default();
        assert!((m.response(Some(0.0)) - 1023.0).abs() < 1e-9);
        let r1 = m.response(Some(0.01));
        let r3 = m.response(Some(0.03));
        let r5 = m.response(Some(0.05));
        assert!(r1 > r3 && r3 > r5 && r5 > 0.0, "{r1} {r3} {r5}");
        assert!(r5 < 60.0);
        assert_eq!(m.response(Some(0.06)), 0.0);
        assert_eq!(m.response(None), 0.0);
    }
}
