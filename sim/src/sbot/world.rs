//! [`SbotWorld`]: Van Lierde's arena (§3.3.1-3.3.3) with s-bots (§3.3.4-3.3.6), built on the
//! Khepera [`World`]: its walls, bricks and boxes are the world's walls and bodies, its robots
//! the world's discs, so pushing, contacts and the broad phase are the same code. This file
//! adds what the s-bot has and the Khepera does not: continuous wheel commands with inertia,
//! floor-friction sub-areas under the boxes, coloured lights and LEDs, and the s-bot sensors.
//!
//! Determinism: the world draws from two seeded generators (the inner world's and ours, for
//! placement, friction and sensor noise), both derived from the seed; nothing else is consulted.

use super::config::{Colour, SbotConfig};
use super::response::{al_response, ir_response};
use crate::arena::{ArenaConfig, BodyConfig, ShapeConfig};
use crate::error::{ConfigError, SimError};
use crate::geometry::{DVec2, Pose, wrap_angle};
use crate::ids::{BodyKind, RobotId};
use crate::record::{RecordEvery, Trajectory};
use crate::robot::RobotSpec;
use crate::sensors::{IrModel, LightModel};
use crate::world::World;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::TAU;

/// Angles (degrees, from the sensor axis) of the rays an IR sensor casts; the closest hit
/// gives the distance and angle looked up in the response table.
const IR_FAN_DEG: [f64; 5] = [-45.0, -22.5, 0.0, 22.5, 45.0];
/// Angle between neighbouring IR slots (15 around the body) and ambient-light slots (8).
const IR_SLOT_DEG: f64 = 24.0;
const AL_SLOT_DEG: f64 = 45.0;
const PLACEMENT_ATTEMPTS: u32 = 10_000;

/// A light above the arena.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SbotLight {
    pub position: DVec2,
    pub colour: Colour,
}

/// One reading of a robot's sensors (see [`SbotConfig`] for the slots and sectors).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SbotSensors {
    /// Per `ir_position` slot, in [0, 1] (1 = touching), noisy.
    pub ir: Vec<f64>,
    /// Per `al_position` slot, in [0, 1], noisy.
    pub al: Vec<f64>,
    /// `camera[c * n + s]`: distance (m) from the camera to the brightest light of colour
    /// `camera_visible_colour[c]` in sector `s` (n = `camera_num_sectors`), or 0 if none.
    /// Sectors count counter-clockwise from the heading (shifted by `camera_sector_offset`).
    pub camera: Vec<f64>,
    /// The proximity camera: (sector, distance) of the closest light of its colours.
    pub proxi_camera: Option<(usize, f64)>,
}

#[derive(Clone, Debug)]
struct Sbot {
    /// Commanded wheel speeds (m/s), left and right.
    target: [f64; 2],
    /// Actual wheel speeds (m/s), lagging behind `target`.
    wheel: [f64; 2],
    led: bool,
}

/// The s-bot simulator. `Clone` gives an independent copy.
#[derive(Clone, Debug)]
pub struct SbotWorld {
    cfg: SbotConfig,
    world: World,
    rng: Xoshiro256PlusPlus,
    robots: Vec<Sbot>,
    lights: Vec<SbotLight>,
    /// Floor-friction coefficient of each sub-area, row-major (x fastest).
    floor: Vec<f64>,
    scratch_rays: Vec<(DVec2, DVec2)>,
    scratch_hits: Vec<Option<f64>>,
}

fn rect(length: f64, width: f64, p: DVec2, angle_deg: f64, mass: f64, fixed: bool) -> BodyConfig {
    BodyConfig {
        shape: ShapeConfig::Rect { width: length, height: width },
        position: [p.x, p.y],
        angle_deg,
        mass,
        floor_friction: 0.5,
        fixed,
    }
}

impl SbotWorld {
    /// Builds the arena of `config`: bricks, boxes, light-boxes, lights and robots placed at
    /// random (non-overlapping) from `seed` unless positions are given, floor friction drawn.
    pub fn new(config: &SbotConfig, seed: u64) -> Result<SbotWorld, SimError> {
        config.validate()?;
        let c = config;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5b07_5b07_5b07_5b07);
        let mut arena = ArenaConfig::rectangle(c.arena_width, c.arena_length);
        arena.name = "sbot".into();
        arena.physics.time_step = c.time_step;
        // Bodies are placed one by one on free spots (their bounding discs do not overlap).
        let mut placed: Vec<(DVec2, f64)> = Vec::new();
        let mut spot = |rng: &mut Xoshiro256PlusPlus, r: f64| -> Result<DVec2, SimError> {
            let err = SimError::NoFreePose { radius: r, attempts: PLACEMENT_ATTEMPTS };
            if 2.0 * r >= c.arena_width.min(c.arena_length) {
                return Err(err);
            }
            for _ in 0..PLACEMENT_ATTEMPTS {
                let p = DVec2::new(
                    rng.random_range(r..c.arena_width - r),
                    rng.random_range(r..c.arena_length - r),
                );
                if placed.iter().all(|&(q, rq)| q.distance(p) > r + rq) {
                    placed.push((p, r));
                    return Ok(p);
                }
            }
            Err(err)
        };
        let half_diag = |l: f64, w: f64| 0.5 * (l * l + w * w).sqrt();
        for _ in 0..c.num_bricks {
            let p = spot(&mut rng, half_diag(c.brick_length, c.brick_width))?;
            let a = rng.random_range(0.0..180.0);
            arena.obstacles.push(rect(c.brick_length, c.brick_width, p, a, 1.0, true));
        }
        for _ in 0..c.num_boxes {
            let p = spot(&mut rng, half_diag(c.box_length, c.box_width))?;
            let a = rng.random_range(0.0..180.0);
            arena.boxes.push(rect(c.box_length, c.box_width, p, a, c.box_mass, false));
        }
        for _ in 0..c.num_lightboxes {
            let p = spot(&mut rng, half_diag(c.lightbox_length, c.lightbox_width))?;
            let a = rng.random_range(0.0..180.0);
            arena.boxes.push(rect(
                c.lightbox_length,
                c.lightbox_width,
                p,
                a,
                c.lightbox_mass,
                false,
            ));
        }
        let mut world = World::new(&arena, seed)?;
        let spec = RobotSpec {
            radius: c.robot_radius,
            axle: c.robot_axle,
            mass: c.robot_mass,
            wheel_friction: c.wheel_friction,
            // One "level" is the top speed, so the world's contact margin covers it.
            speed_per_level: c.wheel_max_speed,
            min_level: -1,
            max_level: 1,
            motor_noise: 0.0,
            ir_sensors: Vec::new(),
            ir_model: IrModel::default(),
            light_model: LightModel { noise_sigma: 0.0 },
        };
        let mut robots = Vec::new();
        for _ in 0..c.num_robots {
            world.add_robot_random(spec.clone(), 0.01)?;
            robots.push(Sbot { target: [0.0; 2], wheel: [0.0; 2], led: false });
        }
        let lights = (0..c.arena_num_lights)
            .map(|i| {
                let position = match c.arena_light_positions.get(i) {
                    Some(p) => DVec2::new(p[0], p[1]),
                    None => DVec2::new(
                        rng.random_range(0.0..c.arena_width),
                        rng.random_range(0.0..c.arena_length),
                    ),
                };
                SbotLight { position, colour: c.arena_light_colour }
            })
            .collect();
        let mut sw = SbotWorld {
            cfg: c.clone(),
            world,
            rng,
            robots,
            lights,
            floor: Vec::new(),
            scratch_rays: Vec::new(),
            scratch_hits: Vec::new(),
        };
        sw.randomize_floor();
        Ok(sw)
    }

    /// Draws a new friction coefficient for every floor sub-area (the thesis does this per
    /// experiment or per evaluation).
    pub fn randomize_floor(&mut self) {
        let [nx, ny] = self.cfg.floor_friction_areas;
        let [lo, hi] = self.cfg.floor_friction_range;
        self.floor = (0..nx * ny)
            .map(|_| if hi > lo { self.rng.random_range(lo..hi) } else { lo })
            .collect();
        self.apply_floor();
    }

    /// Floor-friction coefficient of the sub-area containing `p` (clamped to the arena).
    pub fn floor_friction_at(&self, p: DVec2) -> f64 {
        let [nx, ny] = self.cfg.floor_friction_areas;
        let cell =
            |v: f64, size: f64, n: u32| ((v / size * n as f64).floor().max(0.0) as u32).min(n - 1);
        let ix = cell(p.x, self.cfg.arena_width, nx);
        let iy = cell(p.y, self.cfg.arena_length, ny);
        self.floor[(iy * nx + ix) as usize]
    }

    /// Sets every box's floor friction to that of the sub-area under its centre.
    fn apply_floor(&mut self) {
        let n = self.cfg.num_boxes + self.cfg.num_lightboxes;
        for i in 0..n {
            if let Some(p) = self.world.body_pose(BodyKind::Box, i) {
                let mu = self.floor_friction_at(p.position());
                self.world.set_body_floor_friction(BodyKind::Box, i, mu);
            }
        }
    }

    // ----- actuators -----

    /// Motor inputs in [0, 1] for the left and right wheel: 0 is full speed backwards, 0.5 stop,
    /// 1 full speed ahead (§3.3.6.1). The wheels reach the speed progressively.
    pub fn set_wheels(&mut self, id: RobotId, left: f64, right: f64) {
        let max = self.cfg.wheel_max_speed;
        let speed =
            |x: f64| if x.is_finite() { (2.0 * x.clamp(0.0, 1.0) - 1.0) * max } else { 0.0 };
        self.robots[id.index()].target = [speed(left), speed(right)];
    }

    /// Switches the robot's LED (if `robot_has_light`).
    pub fn set_led(&mut self, id: RobotId, on: bool) {
        self.robots[id.index()].led = on && self.cfg.robot_has_light;
    }

    /// Switches the LED from a controller output: on above `led_threshold` (§3.3.6.2).
    pub fn set_led_output(&mut self, id: RobotId, output: f64) {
        self.set_led(id, output > self.cfg.led_threshold);
    }

    /// Advances `seconds` of simulated time in whole physics substeps.
    pub fn step(&mut self, seconds: f64) {
        if !(seconds.is_finite() && seconds > 0.0) {
            return;
        }
        let dt = self.cfg.time_step;
        let tau = self.cfg.wheel_time_constant;
        let gain = if tau > 0.0 { 1.0 - (-dt / tau).exp() } else { 1.0 };
        for _ in 0..(seconds / dt).round() as u64 {
            for (i, r) in self.robots.iter_mut().enumerate() {
                for k in 0..2 {
                    r.wheel[k] += (r.target[k] - r.wheel[k]) * gain;
                }
                self.world.set_wheel_speeds(RobotId(i as u32), r.wheel[0], r.wheel[1]);
            }
            self.world.step();
            self.apply_floor();
        }
    }

    // ----- sensors -----

    /// Reads all sensors of robot `id` (draws noise from the world's generator).
    pub fn read_sensors(&mut self, id: RobotId) -> SbotSensors {
        let mut s = SbotSensors::default();
        self.read_sensors_into(id, &mut s);
        s
    }

    /// As [`Self::read_sensors`], reusing `out`'s buffers.
    pub fn read_sensors_into(&mut self, id: RobotId, out: &mut SbotSensors) {
        let pose = self.world.robot(id).pose();
        let c = pose.position();
        let cfg = &self.cfg;
        let rad = cfg.robot_radius;
        let noise = cfg.sensor_noise;
        // IR: a fan of rays per sensor, cast together.
        self.scratch_rays.clear();
        for &slot in &cfg.ir_position {
            let axis = pose.theta + (slot as f64 * IR_SLOT_DEG).to_radians();
            let origin = c + DVec2::new(axis.cos(), axis.sin()) * rad;
            for off in IR_FAN_DEG {
                let a = axis + off.to_radians();
                self.scratch_rays.push((origin, DVec2::new(a.cos(), a.sin())));
            }
        }
        self.scratch_hits.resize(self.scratch_rays.len(), None);
        self.world.cast_rays(&self.scratch_rays, cfg.ir_range, Some(id), &mut self.scratch_hits);
        out.ir.clear();
        for hits in self.scratch_hits.chunks(IR_FAN_DEG.len()) {
            let closest = hits
                .iter()
                .zip(IR_FAN_DEG)
                .filter_map(|(h, off)| h.map(|d| (d, off)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let v = closest.map_or(0.0, |(d, off)| ir_response(d / cfg.ir_range, off));
            out.ir.push(v);
        }
        // Ambient light: the arena's lights, unshaded, plus the background level.
        out.al.clear();
        for &slot in &cfg.al_position {
            let a = pose.theta + (slot as f64 * AL_SLOT_DEG).to_radians();
            let facing = DVec2::new(a.cos(), a.sin());
            let at = c + facing * rad;
            let mut v = cfg.ambient_level;
            for l in &self.lights {
                let to = l.position - at;
                let d = to.length();
                let cos = if d > 1e-9 { facing.dot(to) / d } else { 1.0 };
                v += al_response(d, cos, cfg.al_half_distance);
            }
            out.al.push(v);
        }
        for v in out.ir.iter_mut().chain(out.al.iter_mut()) {
            if noise > 0.0 && *v > 0.0 {
                *v *= 1.0 + self.rng.random_range(-noise..=noise);
            }
            *v = v.clamp(0.0, 1.0);
        }
        // Cameras: lights and LEDs by colour and sector.
        let n = cfg.camera_num_sectors as usize;
        out.camera.clear();
        out.camera.resize(n * cfg.camera_visible_colour.len(), 0.0);
        out.proxi_camera = None;
        let pn = cfg.proxi_camera_num_sectors as usize;
        let mut proxi_best = f64::INFINITY;
        for (pos, colour) in self.light_sources(id) {
            let to = pos - c;
            let d = to.length();
            if d > cfg.camera_range {
                continue;
            }
            let bearing = (to.y.atan2(to.x) - pose.theta).rem_euclid(TAU);
            if n > 0 {
                let s = sector(bearing, n, cfg.camera_sector_offset);
                for (ci, _) in
                    cfg.camera_visible_colour.iter().enumerate().filter(|(_, c)| **c == colour)
                {
                    // All lights are equally bright, so the brightest is the closest.
                    let slot = &mut out.camera[ci * n + s];
                    if *slot == 0.0 || d < *slot {
                        *slot = d.max(f64::MIN_POSITIVE);
                    }
                }
            }
            if pn > 0 && cfg.proxi_camera_visible_colour.contains(&colour) && d < proxi_best {
                proxi_best = d;
                out.proxi_camera = Some((sector(bearing, pn, cfg.camera_sector_offset), d));
            }
        }
    }

    /// Every light a camera on robot `id` could see: arena lights, lit LEDs of the other robots,
    /// light-boxes. The camera looks up at a hemispheric mirror, over the boxes and robots, so
    /// nothing on the floor hides a light.
    fn light_sources(&self, id: RobotId) -> Vec<(DVec2, Colour)> {
        let mut v: Vec<(DVec2, Colour)> =
            self.lights.iter().map(|l| (l.position, l.colour)).collect();
        for (j, r) in self.robots.iter().enumerate() {
            if j != id.index() && r.led {
                v.push((
                    self.world.robot(RobotId(j as u32)).pose().position(),
                    self.cfg.robot_light_colour,
                ));
            }
        }
        for i in 0..self.cfg.num_lightboxes {
            if let Some(p) = self.lightbox_pose(i) {
                v.push((p.position(), self.cfg.lightbox_colour));
            }
        }
        v
    }

    // ----- state -----

    pub fn config(&self) -> &SbotConfig {
        &self.cfg
    }
    /// The underlying world (walls, bodies, robots), e.g. for rendering.
    pub fn world(&self) -> &World {
        &self.world
    }
    pub fn time(&self) -> f64 {
        self.world.time()
    }
    pub fn num_robots(&self) -> usize {
        self.robots.len()
    }
    pub fn robot_ids(&self) -> impl Iterator<Item = RobotId> + use<> {
        (0..self.robots.len() as u32).map(RobotId)
    }
    pub fn robot_pose(&self, id: RobotId) -> Pose {
        self.world.robot(id).pose()
    }
    /// Actual (lagging) wheel speeds in m/s, (left, right).
    pub fn wheel_speeds(&self, id: RobotId) -> (f64, f64) {
        let w = self.robots[id.index()].wheel;
        (w[0], w[1])
    }
    pub fn led_on(&self, id: RobotId) -> bool {
        self.robots[id.index()].led
    }
    /// Collisions of the robot with walls, bricks, boxes and robots so far.
    pub fn collisions(&self, id: RobotId) -> u64 {
        self.world.collisions(id)
    }
    pub fn lights(&self) -> &[SbotLight] {
        &self.lights
    }
    pub fn box_pose(&self, i: usize) -> Option<Pose> {
        (i < self.cfg.num_boxes).then(|| self.world.body_pose(BodyKind::Box, i)).flatten()
    }
    pub fn lightbox_pose(&self, i: usize) -> Option<Pose> {
        (i < self.cfg.num_lightboxes)
            .then(|| self.world.body_pose(BodyKind::Box, self.cfg.num_boxes + i))
            .flatten()
    }
    pub fn brick_pose(&self, i: usize) -> Option<Pose> {
        self.world.body_pose(BodyKind::Obstacle, i)
    }

    /// Starts recording robot and box poses (see [`World::start_recording`]).
    pub fn start_recording(&mut self, every: RecordEvery) {
        self.world.start_recording(every);
    }
    pub fn stop_recording(&mut self) -> Option<Trajectory> {
        self.world.stop_recording()
    }

    // ----- placing things (episode set-up) -----

    /// Moves a robot (speeds and LED unchanged).
    pub fn set_robot_pose(&mut self, id: RobotId, pose: Pose) {
        self.world.set_robot_pose(id, pose);
    }
    /// Stops a robot's wheels at once (e.g. between evaluations).
    pub fn stop_robot(&mut self, id: RobotId) {
        let r = &mut self.robots[id.index()];
        r.target = [0.0; 2];
        r.wheel = [0.0; 2];
        self.world.set_wheel_speeds(id, 0.0, 0.0);
    }
    pub fn set_box_pose(&mut self, i: usize, pose: Pose) -> Result<(), ConfigError> {
        self.set_body(i, self.cfg.num_boxes, 0, "box", pose)
    }
    pub fn set_lightbox_pose(&mut self, i: usize, pose: Pose) -> Result<(), ConfigError> {
        self.set_body(i, self.cfg.num_lightboxes, self.cfg.num_boxes, "lightbox", pose)
    }
    pub fn set_light_position(&mut self, i: usize, p: DVec2) -> Result<(), ConfigError> {
        let n = self.lights.len();
        match self.lights.get_mut(i) {
            Some(l) if p.x.is_finite() && p.y.is_finite() => {
                l.position = p;
                Ok(())
            }
            Some(_) => Err(ConfigError::new("light position", p, "must be finite")),
            None => Err(ConfigError::new("light index", i, format!("the arena has {n} lights"))),
        }
    }

    fn set_body(
        &mut self,
        i: usize,
        n: usize,
        first: usize,
        what: &str,
        pose: Pose,
    ) -> Result<(), ConfigError> {
        if i >= n {
            return Err(ConfigError::new(format!("{what} index"), i, format!("the arena has {n}")));
        }
        let pose = Pose { theta: wrap_angle(pose.theta), ..pose };
        if !self.world.set_body_pose(BodyKind::Box, first + i, pose) {
            return Err(ConfigError::new(format!("{what} pose"), pose, "must be finite"));
        }
        self.apply_floor();
        Ok(())
    }
}

/// Sector (0..n) of a bearing in [0, 2π) measured counter-clockwise from the heading, with
/// sectors shifted clockwise by `offset` of a sector (0.5 centres sector 0 on the heading).
pub fn sector(bearing: f64, n: usize, offset: f64) -> usize {
    let w = TAU / n as f64;
    (((bearing + offset * w) / w).floor() as usize) % n
}
