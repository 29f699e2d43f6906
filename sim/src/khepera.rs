//! The Khepera miniature robot (K-Team; Mondada, Franzi & Ienne 1993) as used in the seed
//! experiment: 55 mm body, 53 mm wheel base, 8 IR proximity sensors, two motors with 16 speed
//! levels each (−7..=+8: 7 backward, zero, 8 forward), hence 256 actions.
//!
//! Sensor layout (index, rim position, looking direction; degrees CCW from forward), following
//! the KiKS Khepera simulator's table (directions 90 45 10 −10 −45 −90 180 180, rim positions
//! 68 43 13 −13 −43 −68 −158 158) which matches the Khepera user manual figure:
//! 0 left, 1 front-left diagonal, 2–3 front pair, 4 front-right diagonal, 5 right,
//! 6 rear-right, 7 rear-left (both rear sensors look straight back).
//!
//! Speed: 8 mm/s per level (the classic Khepera figure: one speed unit = 8 mm/s), so the top
//! speed is 64 mm/s forward and 56 mm/s backward.

use crate::robot::{IrSensorSpec, RobotSpec};
use crate::sensors::{IrModel, LightModel};

pub const RADIUS: f64 = 0.0275;
pub const AXLE: f64 = 0.053;
pub const MASS: f64 = 0.08;
/// m/s per motor level.
pub const SPEED_PER_LEVEL: f64 = 0.008;
pub const MIN_LEVEL: i8 = -7;
pub const MAX_LEVEL: i8 = 8;
/// Speed levels per motor.
pub const NUM_LEVELS: usize = 16;
/// Distinct (left, right) commands.
pub const NUM_ACTIONS: usize = NUM_LEVELS * NUM_LEVELS;
/// The seed's planning loop sleeps 300 ms between reading sensors and acting.
pub const CONTROL_PERIOD: f64 = 0.3;

const SENSORS: [(f64, f64); 8] = [
    (68.0, 90.0),
    (43.0, 45.0),
    (13.0, 10.0),
    (-13.0, -10.0),
    (-43.0, -45.0),
    (-68.0, -90.0),
    (-158.0, 180.0),
    (158.0, 180.0),
];

impl RobotSpec {
    /// A Khepera with sensor and motor noise on (IR σ = 20, wheel speed σ = 3 % relative).
    pub fn khepera() -> Self {
        RobotSpec {
            radius: RADIUS,
            axle: AXLE,
            mass: MASS,
            // Slippery floor: the wheels slip as soon as the robot pushes with more than ~0.24 N.
            wheel_friction: 0.3,
            speed_per_level: SPEED_PER_LEVEL,
            min_level: MIN_LEVEL,
            max_level: MAX_LEVEL,
            motor_noise: 0.03,
            ir_sensors: SENSORS
                .iter()
                .map(|&(p, d)| IrSensorSpec { position_deg: p, direction_deg: d })
                .collect(),
            ir_model: IrModel::default(),
            light_model: LightModel::default(),
        }
    }
}

/// Motor level for a level index 0..16 (0 → −7, 7 → 0, 15 → +8). This is also the seed's
/// fitness encoding `m ∈ 0..=15`.
pub fn level_from_index(index: usize) -> Option<i8> {
    (index < NUM_LEVELS).then(|| index as i8 + MIN_LEVEL)
}

/// Inverse of [`level_from_index`].
pub fn index_from_level(level: i8) -> Option<usize> {
    (MIN_LEVEL..=MAX_LEVEL).contains(&level).then(|| (level - MIN_LEVEL) as usize)
}

/// Action index 0..256 → (left, right) levels; `action = 16 · left_index + right_index`.
pub fn action_to_levels(action: usize) -> Option<(i8, i8)> {
    if action >= NUM_ACTIONS {
        return None;
    }
    Some((level_from_index(action / NUM_LEVELS)?, level_from_index(action % NUM_LEVELS)?))
}

/// (left, right) levels → action index 0..256.
pub fn levels_to_action(left: i8, right: i8) -> Option<usize> {
    Some(index_from_level(left)? * NUM_LEVELS + index_from_level(right)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn action_roundtrip() {
        for a in 0..NUM_ACTIONS {
            let (l, r) = action_to_levels(a).unwrap();
            assert_eq!(levels_to_action(l, r), Some(a));
        }
        assert_eq!(action_to_levels(0), Some((-7, -7)));
        assert_eq!(action_to_levels(255), Some((8, 8)));
        assert_eq!(action_to_levels(256), None);
        assert_eq!(levels_to_action(9, 0), None);
        assert_eq!(level_from_index(7), Some(0));
    }
}
