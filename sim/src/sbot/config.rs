//! The s-bot experiment's simulator parameters, named as in Van Lierde's thesis (Table 2,
//! §3.5) so that experiment files read like the thesis' `experiment.parameters`. Parameters the
//! thesis leaves to its ODE model (body size, top speed, the wheels' inertia, sensor ranges,
//! the floor's friction areas) are ours; each says so and gives its default.
//!
//! [`SbotConfig::validate`] checks every field and names the first bad one with its allowed
//! range (prefix `sbot.`).

use crate::error::{ConfigError, check};
use serde::{Deserialize, Serialize};

/// The five colours of lights and LEDs (Table 2's colour lists).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Colour {
    Red,
    Green,
    Blue,
    Yellow,
    White,
}

/// Everything [`crate::sbot::SbotWorld::new`] needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SbotConfig {
    /// Arena size along x and y (m); the arena is a rectangle enclosed in four walls.
    pub arena_width: f64,
    pub arena_length: f64,
    /// Physics substep (s). Ours: 10 ms, as the Khepera world.
    pub time_step: f64,
    /// Lights above the arena, seen by the ambient-light sensors (and by cameras set to their
    /// colour, as in the light-finding experiment, Table 3).
    pub arena_num_lights: usize,
    pub arena_light_colour: Colour,
    /// Light positions; empty = drawn at random from the seed, else one per light.
    pub arena_light_positions: Vec<[f64; 2]>,
    /// Uniform background reading of every ambient-light sensor, in [0, 1]. Ours.
    pub ambient_level: f64,
    /// Number of friction sub-areas along x and y (§3.3.1: "fixed, independently of the
    /// arena's size"). Ours: 4 × 4.
    pub floor_friction_areas: [u32; 2],
    /// Range [lo, hi] of the floor-friction coefficient drawn for each sub-area. Ours.
    pub floor_friction_range: [f64; 2],
    /// Immovable bricks (obstacles) of `brick_length` (x) × `brick_width` (y) × `brick_height`.
    pub num_bricks: usize,
    pub brick_length: f64,
    pub brick_width: f64,
    pub brick_height: f64,
    /// Movable boxes.
    pub num_boxes: usize,
    pub box_length: f64,
    pub box_width: f64,
    pub box_height: f64,
    /// kg
    pub box_mass: f64,
    /// Movable boxes carrying a light (an LED seen by cameras) of `lightbox_colour`.
    pub num_lightboxes: usize,
    pub lightbox_length: f64,
    pub lightbox_width: f64,
    pub lightbox_height: f64,
    pub lightbox_mass: f64,
    pub lightbox_colour: Colour,
    pub num_robots: usize,
    /// IR sensor slots in use, each in [0, 14]; slot k looks out at k · 24° counter-clockwise
    /// from the robot's heading (slot 0 straight ahead).
    pub ir_position: Vec<u32>,
    /// Ambient-light sensor slots in use, each in [0, 7]; slot k faces k · 45°.
    pub al_position: Vec<u32>,
    /// Sectors of the camera (a power of 2; 0 = no camera).
    pub camera_num_sectors: u32,
    /// Offset of the sectors from the heading, as a fraction of a sector, in [0, 1): with 0
    /// sector 0 starts at the heading, with 0.5 it is centred on it. Table 3 calls it
    /// `camera_offset`, which is accepted too.
    #[serde(alias = "camera_offset")]
    pub camera_sector_offset: f64,
    /// Colours the camera reports, one block of sectors per colour (one colour = the
    /// monochrome camera of §3.3.5.3).
    pub camera_visible_colour: Vec<Colour>,
    /// The proximity camera: only the closest light across all its sectors (0 = none).
    pub proxi_camera_num_sectors: u32,
    pub proxi_camera_visible_colour: Vec<Colour>,
    pub robot_has_light: bool,
    pub robot_light_colour: Colour,
    /// An LED is switched on by a controller output above this value. Ours: 0.5.
    pub led_threshold: f64,
    /// Body radius (m). Ours: 0.058 (the s-bot is 11.6 cm across).
    pub robot_radius: f64,
    /// Distance between the wheels (m). Ours.
    pub robot_axle: f64,
    /// kg. Ours: 0.66, the s-bot's weight.
    pub robot_mass: f64,
    /// Wheel speed (m/s) that a motor input of 1 (forwards) or 0 (backwards) asks for. Ours.
    pub wheel_max_speed: f64,
    /// Time constant (s) with which the wheels approach the commanded speed (§3.3.6.1: they
    /// "come up to speed progressively"); 0 = instantly. Ours: 0.1 s.
    pub wheel_time_constant: f64,
    /// Wheel–floor Coulomb coefficient; the largest push is `wheel_friction · robot_mass · g`.
    pub wheel_friction: f64,
    /// Beyond this distance (m) an IR sensor reads 0 (the response table's last row).
    pub ir_range: f64,
    /// Relative noise of IR and ambient-light readings: each is multiplied by a uniform factor
    /// in [1 − noise, 1 + noise] (§3.3.5.1: ±15 %).
    pub sensor_noise: f64,
    /// Distance (m) at which a light facing an ambient-light sensor gives half its reading.
    pub al_half_distance: f64,
    /// Cameras see lights up to this distance (m).
    pub camera_range: f64,
}

impl Default for SbotConfig {
    fn default() -> Self {
        SbotConfig {
            arena_width: 2.0,
            arena_length: 2.0,
            time_step: 0.01,
            arena_num_lights: 0,
            arena_light_colour: Colour::White,
            arena_light_positions: Vec::new(),
            ambient_level: 0.0,
            floor_friction_areas: [4, 4],
            floor_friction_range: [0.3, 0.7],
            num_bricks: 0,
            brick_length: 0.2,
            brick_width: 0.05,
            brick_height: 0.1,
            num_boxes: 0,
            box_length: 0.1,
            box_width: 0.1,
            box_height: 0.1,
            box_mass: 0.05,
            num_lightboxes: 0,
            lightbox_length: 0.1,
            lightbox_width: 0.4,
            lightbox_height: 0.1,
            lightbox_mass: 0.035,
            lightbox_colour: Colour::Green,
            num_robots: 1,
            ir_position: (0..15).collect(),
            al_position: (0..8).collect(),
            camera_num_sectors: 4,
            camera_sector_offset: 0.5,
            camera_visible_colour: vec![Colour::White],
            proxi_camera_num_sectors: 0,
            proxi_camera_visible_colour: Vec::new(),
            robot_has_light: false,
            robot_light_colour: Colour::Yellow,
            led_threshold: 0.5,
            robot_radius: 0.058,
            robot_axle: 0.09,
            robot_mass: 0.66,
            wheel_max_speed: 0.2,
            wheel_time_constant: 0.1,
            wheel_friction: 0.6,
            ir_range: 0.1,
            sensor_noise: 0.15,
            al_half_distance: 0.5,
            camera_range: 3.0,
        }
    }
}

fn count(field: &str, v: usize, max: usize) -> Result<(), ConfigError> {
    if v <= max {
        Ok(())
    } else {
        Err(ConfigError::new(field, v, format!("must be in [0, {max}]")))
    }
}

fn sectors(field: &str, n: u32) -> Result<(), ConfigError> {
    if n == 0 || (n.is_power_of_two() && n <= 64) {
        Ok(())
    } else {
        Err(ConfigError::new(field, n, "must be 0 or a power of 2 up to 64"))
    }
}

fn slots(field: &str, v: &[u32], n: u32) -> Result<(), ConfigError> {
    for (i, &s) in v.iter().enumerate() {
        if s >= n {
            return Err(ConfigError::new(
                format!("{field}[{i}]"),
                s,
                format!("must be in [0, {}]", n - 1),
            ));
        }
        if v[..i].contains(&s) {
            return Err(ConfigError::new(format!("{field}[{i}]"), s, "each slot may be used once"));
        }
    }
    Ok(())
}

impl SbotConfig {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::range("sbot.arena_width", self.arena_width, 0.3, 100.0)?;
        check::range("sbot.arena_length", self.arena_length, 0.3, 100.0)?;
        check::range("sbot.time_step", self.time_step, 1e-4, 0.05)?;
        count("sbot.arena_num_lights", self.arena_num_lights, 64)?;
        if !self.arena_light_positions.is_empty()
            && self.arena_light_positions.len() != self.arena_num_lights
        {
            return Err(ConfigError::new(
                "sbot.arena_light_positions",
                self.arena_light_positions.len(),
                format!(
                    "must be empty (random) or list arena_num_lights = {} points",
                    self.arena_num_lights
                ),
            ));
        }
        for (i, p) in self.arena_light_positions.iter().enumerate() {
            let f = format!("sbot.arena_light_positions[{i}]");
            check::range(&f, p[0], 0.0, self.arena_width)?;
            check::range(&f, p[1], 0.0, self.arena_length)?;
        }
        check::range("sbot.ambient_level", self.ambient_level, 0.0, 1.0)?;
        for (k, &n) in self.floor_friction_areas.iter().enumerate() {
            if !(1..=64).contains(&n) {
                return Err(ConfigError::new(
                    format!("sbot.floor_friction_areas[{k}]"),
                    n,
                    "must be in [1, 64]",
                ));
            }
        }
        let [lo, hi] = self.floor_friction_range;
        check::range("sbot.floor_friction_range[0]", lo, 0.0, 10.0)?;
        check::range("sbot.floor_friction_range[1]", hi, lo, 10.0)?;
        count("sbot.num_bricks", self.num_bricks, 256)?;
        count("sbot.num_boxes", self.num_boxes, 64)?;
        count("sbot.num_lightboxes", self.num_lightboxes, 64)?;
        for (name, v) in [
            ("brick_length", self.brick_length),
            ("brick_width", self.brick_width),
            ("brick_height", self.brick_height),
            ("box_length", self.box_length),
            ("box_width", self.box_width),
            ("box_height", self.box_height),
            ("lightbox_length", self.lightbox_length),
            ("lightbox_width", self.lightbox_width),
            ("lightbox_height", self.lightbox_height),
        ] {
            check::range(&format!("sbot.{name}"), v, 1e-3, 10.0)?;
        }
        check::positive("sbot.box_mass", self.box_mass)?;
        check::positive("sbot.lightbox_mass", self.lightbox_mass)?;
        if !(1..=64).contains(&self.num_robots) {
            return Err(ConfigError::new("sbot.num_robots", self.num_robots, "must be in [1, 64]"));
        }
        slots("sbot.ir_position", &self.ir_position, 15)?;
        slots("sbot.al_position", &self.al_position, 8)?;
        sectors("sbot.camera_num_sectors", self.camera_num_sectors)?;
        sectors("sbot.proxi_camera_num_sectors", self.proxi_camera_num_sectors)?;
        if !(self.camera_sector_offset.is_finite()
            && (0.0..1.0).contains(&self.camera_sector_offset))
        {
            return Err(ConfigError::new(
                "sbot.camera_sector_offset",
                self.camera_sector_offset,
                "must be in [0, 1)",
            ));
        }
        check::range("sbot.led_threshold", self.led_threshold, 0.0, 1.0)?;
        check::range("sbot.robot_radius", self.robot_radius, 0.01, 1.0)?;
        check::range("sbot.robot_axle", self.robot_axle, 0.01, 2.0 * self.robot_radius)?;
        check::positive("sbot.robot_mass", self.robot_mass)?;
        check::range("sbot.wheel_max_speed", self.wheel_max_speed, 1e-3, 1.0)?;
        check::range("sbot.wheel_time_constant", self.wheel_time_constant, 0.0, 10.0)?;
        check::range("sbot.wheel_friction", self.wheel_friction, 1e-3, 10.0)?;
        check::range("sbot.ir_range", self.ir_range, 1e-3, 1.0)?;
        check::range("sbot.sensor_noise", self.sensor_noise, 0.0, 1.0)?;
        check::range("sbot.al_half_distance", self.al_half_distance, 1e-3, 100.0)?;
        check::range("sbot.camera_range", self.camera_range, 1e-2, 1000.0)?;
        Ok(())
    }
}
