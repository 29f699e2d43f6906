//! Differential-drive robot description ([`RobotSpec`]) and its run-time state ([`Robot`]).
//! The spec is data (serde) so experiments can tweak a robot from TOML.

use crate::error::{ConfigError, check};
use crate::geometry::Pose;
use crate::ids::Target;
use crate::sensors::{IrModel, LightModel};
use serde::{Deserialize, Serialize};

/// One proximity sensor, placed on the robot's rim.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IrSensorSpec {
    /// Where on the rim, degrees counter-clockwise from the robot's forward axis.
    pub position_deg: f64,
    /// Direction the sensor looks, degrees in the robot frame.
    pub direction_deg: f64,
}

/// Physical and sensor parameters of a circular differential-drive robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Body radius, m.
    pub radius: f64,
    /// Distance between the wheels' contact points, m.
    pub axle: f64,
    /// kg
    pub mass: f64,
    /// Wheel–floor Coulomb coefficient. `wheel_friction · mass · g` is the largest force the
    /// robot can push with before its wheels slip.
    pub wheel_friction: f64,
    /// Wheel speed per motor level, m/s.
    pub speed_per_level: f64,
    pub min_level: i8,
    pub max_level: i8,
    /// Relative standard deviation of each wheel's speed, drawn anew on every `set_motors`.
    pub motor_noise: f64,
    pub ir_sensors: Vec<IrSensorSpec>,
    #[serde(default)]
    pub ir_model: IrModel,
    #[serde(default)]
    pub light_model: LightModel,
}

impl RobotSpec {
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        check::range(&format!("{field}.radius"), self.radius, 1e-3, 1.0)?;
        check::range(&format!("{field}.axle"), self.axle, 1e-3, 2.0 * self.radius.max(1e-3))?;
        check::positive(&format!("{field}.mass"), self.mass)?;
        check::range(&format!("{field}.wheel_friction"), self.wheel_friction, 1e-3, 10.0)?;
        check::range(&format!("{field}.speed_per_level"), self.speed_per_level, 0.0, 1.0)?;
        if self.min_level > 0 {
            return Err(ConfigError::new(
                format!("{field}.min_level"),
                self.min_level,
                "must be <= 0",
            ));
        }
        if self.max_level < 0 {
            return Err(ConfigError::new(
                format!("{field}.max_level"),
                self.max_level,
                "must be >= 0",
            ));
        }
        check::range(&format!("{field}.motor_noise"), self.motor_noise, 0.0, 1.0)?;
        for (i, s) in self.ir_sensors.iter().enumerate() {
            check::finite(&format!("{field}.ir_sensors[{i}].position_deg"), s.position_deg)?;
            check::finite(&format!("{field}.ir_sensors[{i}].direction_deg"), s.direction_deg)?;
        }
        self.ir_model.validate(&format!("{field}.ir_model"))?;
        check::non_negative(
            &format!("{field}.light_model.noise_sigma"),
            self.light_model.noise_sigma,
        )?;
        Ok(())
    }

    /// Same robot with all sensor and motor noise switched off (for tests and demos).
    pub fn noiseless(mut self) -> Self {
        self.motor_noise = 0.0;
        self.ir_model.noise_sigma = 0.0;
        self.light_model.noise_sigma = 0.0;
        self
    }

    /// Top speed in m/s.
    pub fn max_speed(&self) -> f64 {
        self.speed_per_level * (self.max_level as f64).max(-(self.min_level as f64))
    }
}

/// Run-time state of one robot in a [`crate::World`].
#[derive(Clone, Debug)]
pub struct Robot {
    pub(crate) spec: RobotSpec,
    pub(crate) pose: Pose,
    pub(crate) levels: [i8; 2],
    /// Actual wheel speeds (m/s) after noise.
    pub(crate) wheel: [f64; 2],
    pub(crate) touching: Vec<Target>,
    pub(crate) collisions: u64,
    pub(crate) added_at: f64,
    pub(crate) last_ir: Vec<u16>,
    /// Range of this robot's entries in the world's contact list.
    pub(crate) contacts: (u32, u32),
    /// Cached sensor geometry in the robot frame: (origin, ray directions) per sensor.
    pub(crate) ir_geom: Vec<([f64; 2], [[f64; 2]; 3])>,
}

impl Robot {
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }
    pub fn pose(&self) -> Pose {
        self.pose
    }
    /// Motor levels last commanded (after clamping to the spec's limits), (left, right).
    pub fn levels(&self) -> (i8, i8) {
        (self.levels[0], self.levels[1])
    }
    /// Actual wheel speeds in m/s (including motor noise), (left, right).
    pub fn wheel_speeds(&self) -> (f64, f64) {
        (self.wheel[0], self.wheel[1])
    }
    /// Collisions counted at contact onset since the robot was added.
    pub fn collisions(&self) -> u64 {
        self.collisions
    }
    /// Touching a wall, body or robot right now.
    pub fn in_contact(&self) -> bool {
        !self.touching.is_empty()
    }
    /// Simulated time at which the robot was added.
    pub fn added_at(&self) -> f64 {
        self.added_at
    }
    /// Last IR values returned by a read (zeros before the first read).
    pub fn last_ir(&self) -> &[u16] {
        &self.last_ir
    }
}
