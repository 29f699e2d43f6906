//! The simulated world: static walls, movable bodies, lights and robots, advanced with a fixed
//! substep. Every world owns its seeded RNG, so a run is a pure function of (arena, seed,
//! commands): no thread, clock or global state is consulted.

use crate::arena::{
    ArenaConfig, BodyConfig, LightConfig, PhysicsConfig, ShapeConfig, WallConfig, wall_segments,
};
use crate::error::{ConfigError, SimError};
use crate::geometry::DVec2;
use crate::geometry::{Bounds, Pose, dv, point_in_polygon, rotate, v32, v64, wrap_angle};
use crate::record::{Frame, RecordEvery, Recorder, RobotFrame, Trajectory};
use crate::robot::{Robot, RobotSpec};
use crate::sensors::{IR_MAX, gaussian};
use parry2d::math::Vec2;
use parry2d::query::{PointQuery, Ray, RayCast};
use parry2d::shape::{Ball, ConvexPolygon, Cuboid, Segment, Shape};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Handle of a robot in a [`World`] (its insertion index). Methods taking a `RobotId` panic if
/// it was not returned by the same world (a programming error, not a data error).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RobotId(pub u32);

impl RobotId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Kind of a movable body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyKind {
    Obstacle,
    Box,
}

/// What a robot is touching.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ContactTarget {
    /// Index into `ArenaConfig::walls` (a whole polyline counts as one wall).
    Wall(usize),
    Obstacle(usize),
    Box(usize),
    Robot(RobotId),
}

/// Internal contact target; bodies are obstacles followed by boxes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) enum Target {
    Wall(u32),
    Body(u32),
    Robot(u32),
}

#[derive(Clone, Debug)]
pub(crate) enum Geom {
    Ball(Ball),
    Cuboid(Cuboid),
    Poly(ConvexPolygon),
}

impl Geom {
    pub(crate) fn shape(&self) -> &dyn Shape {
        match self {
            Geom::Ball(s) => s,
            Geom::Cuboid(s) => s,
            Geom::Poly(s) => s,
        }
    }
}

#[derive(Clone, Debug)]
pub(crate) struct Body {
    pub kind: BodyKind,
    pub index: usize,
    pub geom: Geom,
    pub pose: Pose,
    pub mass: f64,
    pub floor_friction: f64,
    pub fixed: bool,
    /// Squared radius of gyration about the centre of mass.
    pub rg2: f64,
    /// Radius of a circle around the pose origin containing the shape (broad phase).
    pub bound_r: f64,
    /// Outline in the local frame, for rendering.
    pub outline: Vec<DVec2>,
    // Per-substep scratch.
    pub push_force: f64,
    pub push_factor: f64,
    pub vel: DVec2,
    pub omega: f64,
    /// Moved during this substep (only moved bodies need wall/body overlap checks).
    pub moved: bool,
}

#[derive(Clone, Debug)]
pub(crate) struct WallSeg {
    pub seg: Segment,
    pub min: DVec2,
    pub max: DVec2,
    pub wall: u32,
}

impl WallSeg {
    #[inline]
    pub fn near(&self, c: DVec2, reach: f64) -> bool {
        c.x + reach >= self.min.x
            && c.x - reach <= self.max.x
            && c.y + reach >= self.min.y
            && c.y - reach <= self.max.y
    }
}

/// A robot's contact (or near-contact) with something, `n` pointing from the robot to it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RContact {
    pub target: Target,
    /// Segment index for wall contacts (a wall has many segments).
    pub seg: u32,
    pub n: DVec2,
    /// Signed gap, negative when penetrating.
    pub dist: f64,
    /// Point on the robot's rim.
    pub point: DVec2,
}

/// Gap below which a robot counts as touching (m).
pub(crate) const TOUCH_TOL: f64 = 0.3e-3;
/// Gap above which a touching robot counts as released; the hysteresis stops a robot
/// grinding along a wall from registering a fresh collision every few steps.
pub(crate) const RELEASE_TOL: f64 = 1.5e-3;
const PLACEMENT_ATTEMPTS: u32 = 10_000;

/// A view of one obstacle or box, for rendering and task logic.
#[derive(Clone, Copy, Debug)]
pub struct BodyView<'a> {
    pub kind: BodyKind,
    /// Index within its kind's list in the arena config.
    pub index: usize,
    /// Pose of the body's centre of mass (for rects and circles: the configured centre).
    pub pose: Pose,
    pub config: &'a BodyConfig,
    outline: &'a [DVec2],
}

impl BodyView<'_> {
    /// Outline polygon in world coordinates (circles as 24-gons).
    pub fn outline(&self) -> Vec<[f64; 2]> {
        self.outline.iter().map(|p| self.pose.transform_point(*p)).map(|p| [p.x, p.y]).collect()
    }
}

/// The simulated world. `Clone` gives an independent copy (including the RNG state).
#[derive(Clone, Debug)]
pub struct World {
    pub(crate) arena: ArenaConfig,
    pub(crate) phys: PhysicsConfig,
    pub(crate) segs: Vec<WallSeg>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) robots: Vec<Robot>,
    pub(crate) rng: Xoshiro256PlusPlus,
    pub(crate) steps: u64,
    pub(crate) contacts: Vec<RContact>,
    pub(crate) contacts_dirty: bool,
    /// Detection reach beyond a robot's rim: covers speculative contacts for one substep.
    pub(crate) margin: f64,
    pub(crate) recorder: Option<Recorder>,
    pub(crate) scratch_vel: Vec<(DVec2, f64)>,
    pub(crate) scratch_lim: Vec<f64>,
    pub(crate) scratch_targets: Vec<Target>,
}

pub(crate) fn polygon_hull(points: &[[f64; 2]]) -> Option<ConvexPolygon> {
    let pts: Vec<Vec2> = points.iter().map(|p| v32(dv(*p))).collect();
    let hull = ConvexPolygon::from_convex_hull(&pts)?;
    let area = hull.mass_properties(1.0).mass();
    (hull.points().len() >= 3 && area > 1e-10).then_some(hull)
}

fn make_body(kind: BodyKind, index: usize, cfg: &BodyConfig) -> Body {
    let angle = cfg.angle_deg.to_radians();
    let mut pose = Pose::new(cfg.position[0], cfg.position[1], angle);
    let (geom, rg2, outline) = match &cfg.shape {
        ShapeConfig::Circle { radius } => {
            let outline = (0..24)
                .map(|i| rotate(DVec2::new(*radius, 0.0), i as f64 * std::f64::consts::TAU / 24.0))
                .collect();
            (Geom::Ball(Ball::new(*radius as f32)), radius * radius / 2.0, outline)
        }
        ShapeConfig::Rect { width, height } => {
            let (hx, hy) = (width / 2.0, height / 2.0);
            let outline = vec![
                DVec2::new(-hx, -hy),
                DVec2::new(hx, -hy),
                DVec2::new(hx, hy),
                DVec2::new(-hx, hy),
            ];
            (
                Geom::Cuboid(Cuboid::new(Vec2::new(hx as f32, hy as f32))),
                (width * width + height * height) / 12.0,
                outline,
            )
        }
        ShapeConfig::Polygon { points } => {
            // validate() guarantees a hull; re-centre it on its centre of mass so pushing torques
            // and rotations are about the right point.
            let hull = polygon_hull(points).expect("validated polygon");
            let mp = hull.mass_properties(1.0);
            let com = v64(mp.local_com);
            let local: Vec<DVec2> = hull.points().iter().map(|p| v64(*p) - com).collect();
            let centred =
                ConvexPolygon::from_convex_polyline(local.iter().map(|p| v32(*p)).collect())
                    .unwrap_or(hull);
            let rg2 = (1.0 / mp.inv_principal_inertia as f64) * mp.inv_mass as f64;
            let p = pose.transform_point(com);
            pose.x = p.x;
            pose.y = p.y;
            (Geom::Poly(centred), rg2, local)
        }
    };
    let bound_r = outline.iter().map(|p: &DVec2| p.length()).fold(0.0, f64::max) + 1e-6;
    Body {
        kind,
        index,
        geom,
        pose,
        mass: cfg.mass,
        floor_friction: cfg.floor_friction,
        fixed: cfg.fixed,
        rg2,
        bound_r,
        outline,
        push_force: 0.0,
        push_factor: 0.0,
        vel: DVec2::ZERO,
        omega: 0.0,
        // Configs may place bodies overlapping walls; let the first step resolve that.
        moved: true,
    }
}

impl World {
    /// Builds a world from a validated copy of `arena`, with its RNG seeded from `seed`.
    pub fn new(arena: &ArenaConfig, seed: u64) -> Result<World, ConfigError> {
        arena.validate()?;
        let mut segs = Vec::new();
        for (wi, w) in arena.walls.iter().enumerate() {
            for (a, b) in wall_segments(w) {
                segs.push(WallSeg {
                    seg: Segment::new(v32(a), v32(b)),
                    min: a.min(b),
                    max: a.max(b),
                    wall: wi as u32,
                });
            }
        }
        let mut bodies: Vec<Body> = Vec::new();
        for (i, b) in arena.obstacles.iter().enumerate() {
            bodies.push(make_body(BodyKind::Obstacle, i, b));
        }
        for (i, b) in arena.boxes.iter().enumerate() {
            bodies.push(make_body(BodyKind::Box, i, b));
        }
        Ok(World {
            arena: arena.clone(),
            phys: arena.physics.clone(),
            segs,
            bodies,
            robots: Vec::new(),
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            steps: 0,
            contacts: Vec::new(),
            contacts_dirty: true,
            margin: RELEASE_TOL + 1e-3,
            recorder: None,
            scratch_vel: Vec::new(),
            scratch_lim: Vec::new(),
            scratch_targets: Vec::new(),
        })
    }

    /// Adds a robot at `pose`. The pose is not checked for overlap (use
    /// [`World::random_free_pose`] or [`World::is_free`]); overlaps are pushed apart on the next step.
    pub fn add_robot(&mut self, spec: RobotSpec, pose: Pose) -> Result<RobotId, SimError> {
        spec.validate("robot")?;
        if !pose.is_finite() {
            return Err(ConfigError::new("robot.pose", pose, "coordinates must be finite").into());
        }
        let r = spec.radius;
        let spread = spec.ir_model.ray_spread_deg.to_radians();
        let ir_geom = spec
            .ir_sensors
            .iter()
            .map(|s| {
                let o = rotate(DVec2::new(r, 0.0), s.position_deg.to_radians());
                let d = s.direction_deg.to_radians();
                let dir = |a: f64| {
                    let v = rotate(DVec2::X, a);
                    [v.x, v.y]
                };
                ([o.x, o.y], [dir(d + spread), dir(d), dir(d - spread)])
            })
            .collect();
        let n_ir = spec.ir_sensors.len();
        self.margin =
            self.margin.max(RELEASE_TOL + 1e-3 + 2.0 * spec.max_speed() * self.phys.time_step);
        self.robots.push(Robot {
            spec,
            pose: Pose { theta: wrap_angle(pose.theta), ..pose },
            levels: [0, 0],
            wheel: [0.0, 0.0],
            touching: Vec::new(),
            collisions: 0,
            added_at: self.time(),
            last_ir: vec![0; n_ir],
            contacts: (0, 0),
            ir_geom,
        });
        self.contacts_dirty = true;
        Ok(RobotId(self.robots.len() as u32 - 1))
    }

    /// Adds a robot at a random collision-free pose (drawn from the world RNG).
    pub fn add_robot_random(
        &mut self,
        spec: RobotSpec,
        clearance: f64,
    ) -> Result<RobotId, SimError> {
        spec.validate("robot")?;
        let pose = self.random_free_pose(spec.radius, clearance)?;
        self.add_robot(spec, pose)
    }

    /// Draws a uniformly random pose whose disc of `radius + clearance` touches nothing and lies
    /// inside every boundary wall and outside every solid closed wall.
    pub fn random_free_pose(&mut self, radius: f64, clearance: f64) -> Result<Pose, SimError> {
        let b = self.bounds();
        let need = radius + clearance.max(0.0);
        let err = SimError::NoFreePose { radius, attempts: PLACEMENT_ATTEMPTS };
        if !(need.is_finite() && radius > 0.0)
            || b.width() <= 2.0 * need
            || b.height() <= 2.0 * need
        {
            return Err(err);
        }
        for _ in 0..PLACEMENT_ATTEMPTS {
            let x = self.rng.random_range(b.min[0] + need..b.max[0] - need);
            let y = self.rng.random_range(b.min[1] + need..b.max[1] - need);
            let theta = self.rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            if self.is_free(DVec2::new(x, y), need) {
                return Ok(Pose::new(x, y, theta));
            }
        }
        Err(err)
    }

    /// True if a disc at `pos` with `radius` overlaps no wall, body or robot and lies in free space.
    pub fn is_free(&self, pos: DVec2, radius: f64) -> bool {
        for w in &self.arena.walls {
            if w.closed {
                let inside = point_in_polygon(pos, &w.points);
                if inside != w.boundary {
                    return false;
                }
            }
        }
        for s in &self.segs {
            if s.near(pos, radius)
                && (s.seg.distance_to_local_point(v32(pos), true) as f64) < radius
            {
                return false;
            }
        }
        for b in &self.bodies {
            if b.pose.position().distance(pos) < radius + b.bound_r
                && (b.geom.shape().distance_to_point(&b.pose.to_parry(), v32(pos), true) as f64)
                    < radius
            {
                return false;
            }
        }
        self.robots.iter().all(|r| r.pose.position().distance(pos) >= radius + r.spec.radius)
    }

    /// Commands motor levels; values outside the spec's range are clamped. With motor noise on,
    /// each wheel's actual speed gets a fresh relative Gaussian error.
    pub fn set_motors(&mut self, id: RobotId, left: i8, right: i8) {
        let r = &mut self.robots[id.index()];
        let (lo, hi) = (r.spec.min_level, r.spec.max_level);
        r.levels = [left.clamp(lo, hi), right.clamp(lo, hi)];
        for k in 0..2 {
            let mut v = r.levels[k] as f64 * r.spec.speed_per_level;
            if r.spec.motor_noise > 0.0 && v != 0.0 {
                v *= 1.0 + r.spec.motor_noise * gaussian(&mut self.rng);
            }
            r.wheel[k] = v;
        }
    }

    /// Commands a Khepera action index 0..256 (see [`crate::khepera::action_to_levels`]);
    /// returns false (and leaves the motors alone) for an out-of-range index.
    pub fn set_action(&mut self, id: RobotId, action: usize) -> bool {
        match crate::khepera::action_to_levels(action) {
            Some((l, r)) => {
                self.set_motors(id, l, r);
                true
            }
            None => false,
        }
    }

    /// Runs whole substeps covering `seconds` (rounded to the nearest substep count).
    pub fn advance(&mut self, seconds: f64) {
        if !(seconds.is_finite() && seconds > 0.0) {
            return;
        }
        let n = (seconds / self.phys.time_step).round() as u64;
        for _ in 0..n {
            self.step();
        }
    }

    /// Sets motors then advances `period` seconds: one sense–act cycle of the seed's planner.
    pub fn control_step(&mut self, id: RobotId, left: i8, right: i8, period: f64) {
        self.set_motors(id, left, right);
        self.advance(period);
    }

    /// Teleports a robot (e.g. to reset an episode). Contact onsets caused by this are counted
    /// on the next step as usual.
    pub fn set_robot_pose(&mut self, id: RobotId, pose: Pose) {
        if pose.is_finite() {
            self.robots[id.index()].pose = Pose { theta: wrap_angle(pose.theta), ..pose };
            self.contacts_dirty = true;
        }
    }

    // ----- sensors -----

    /// Noisy IR readings of a Khepera-like robot with 8 sensors (missing sensors read 0).
    pub fn read_ir(&mut self, id: RobotId) -> [u16; 8] {
        let mut out = [0u16; 8];
        self.read_ir_into(id, &mut out);
        out
    }

    /// Noisy IR readings into `out` (0..=1023, higher = closer); returns how many were written.
    pub fn read_ir_into(&mut self, id: RobotId, out: &mut [u16]) -> usize {
        let n = out.len().min(self.robots[id.index()].ir_geom.len());
        let mut raw = [0.0f64; 32];
        let mut written = 0;
        while written < n {
            let chunk = (n - written).min(32);
            self.ir_expected_range(id, written, &mut raw[..chunk]);
            let sigma = self.robots[id.index()].spec.ir_model.noise_sigma;
            for k in 0..chunk {
                let mut v = raw[k];
                if sigma > 0.0 {
                    v += sigma * gaussian(&mut self.rng);
                }
                out[written + k] = v.round().clamp(0.0, IR_MAX) as u16;
            }
            written += chunk;
        }
        let r = &mut self.robots[id.index()];
        r.last_ir[..n].copy_from_slice(&out[..n]);
        n
    }

    /// Noise-free IR readings (no RNG use), one per sensor.
    pub fn ir_expected(&self, id: RobotId) -> Vec<f64> {
        let mut v = vec![0.0; self.robots[id.index()].ir_geom.len()];
        self.ir_expected_range(id, 0, &mut v);
        v
    }

    /// Distance (m) along a ray from `origin` in direction `dir` (unit) to the nearest wall,
    /// body or robot other than `skip`, up to `max`.
    pub fn cast_ray(
        &self,
        origin: DVec2,
        dir: DVec2,
        max: f64,
        skip: Option<RobotId>,
    ) -> Option<f64> {
        let ray = Ray::new(v32(origin), v32(dir));
        let mut best = max as f32;
        let mut hit = false;
        let (lo, hi) = (origin.min(origin + dir * max), origin.max(origin + dir * max));
        for s in &self.segs {
            if s.max.x < lo.x || s.min.x > hi.x || s.max.y < lo.y || s.min.y > hi.y {
                continue;
            }
            if let Some(t) = s.seg.cast_local_ray(&ray, best, true) {
                best = t;
                hit = true;
            }
        }
        self.cast_dynamic(&ray, origin, max, skip.map(|r| r.0), &mut best, &mut hit);
        hit.then_some(best as f64)
    }

    fn cast_dynamic(
        &self,
        ray: &Ray,
        origin: DVec2,
        max: f64,
        skip: Option<u32>,
        best: &mut f32,
        hit: &mut bool,
    ) {
        for b in &self.bodies {
            if b.pose.position().distance(origin) > max + b.bound_r {
                continue;
            }
            if let Some(t) = b.geom.shape().cast_ray(&b.pose.to_parry(), ray, *best, true) {
                *best = t;
                *hit = true;
            }
        }
        for (j, r) in self.robots.iter().enumerate() {
            if Some(j as u32) == skip || r.pose.position().distance(origin) > max + r.spec.radius {
                continue;
            }
            let ball = Ball::new(r.spec.radius as f32);
            if let Some(t) = ball.cast_ray(&r.pose.to_parry(), ray, *best, true) {
                *best = t;
                *hit = true;
            }
        }
    }

    fn ir_expected_range(&self, id: RobotId, first: usize, out: &mut [f64]) {
        let r = &self.robots[id.index()];
        let model = &r.spec.ir_model;
        let c = r.pose.position();
        let th = r.pose.theta;
        let (s, co) = th.sin_cos();
        let rot = |p: [f64; 2]| DVec2::new(co * p[0] - s * p[1], s * p[0] + co * p[1]);
        let max = model.max_range;
        let reach = r.spec.radius + max + 1e-3;
        // Broad phase once per read: only segments near the robot are ray-tested.
        let mut near_buf = [0u32; 128];
        let mut nn = 0;
        let mut overflow = false;
        for (i, sg) in self.segs.iter().enumerate() {
            if sg.near(c, reach) {
                if nn == near_buf.len() {
                    overflow = true;
                    break;
                }
                near_buf[nn] = i as u32;
                nn += 1;
            }
        }
        let all: Vec<u32>;
        let near: &[u32] = if overflow {
            all = (0..self.segs.len() as u32).collect();
            &all
        } else {
            &near_buf[..nn]
        };
        let wsum: f64 = model.ray_weights.iter().sum();
        for (k, o) in out.iter_mut().enumerate() {
            let (ol, dirs) = r.ir_geom[first + k];
            let origin = c + rot(ol);
            let mut acc = 0.0;
            for (ri, d) in dirs.iter().enumerate() {
                let w = model.ray_weights[ri];
                if w == 0.0 {
                    continue;
                }
                let ray = Ray::new(v32(origin), v32(rot(*d)));
                let mut best = max as f32;
                let mut hit = false;
                for &si in near {
                    if let Some(t) = self.segs[si as usize].seg.cast_local_ray(&ray, best, true) {
                        best = t;
                        hit = true;
                    }
                }
                self.cast_dynamic(&ray, origin, max, Some(id.0), &mut best, &mut hit);
                acc += w * model.response(hit.then_some(best as f64));
            }
            *o = acc / wsum;
        }
    }

    /// Noisy ambient-light brightness per IR sensor (0..=1023, higher = brighter), see
    /// [`crate::sensors::LightModel`].
    pub fn read_light(&mut self, id: RobotId) -> Vec<f32> {
        let r = &self.robots[id.index()];
        let c = r.pose.position();
        let th = r.pose.theta;
        let mut out = Vec::with_capacity(r.ir_geom.len());
        for (ol, dirs) in &r.ir_geom {
            let origin = c + rotate(dv(*ol), th);
            let axis = rotate(dv(dirs[1]), th);
            let mut acc = 0.0;
            for l in &self.arena.lights {
                let to = dv(l.position) - origin;
                let d = to.length();
                if d < 1e-9 {
                    acc += IR_MAX * l.intensity;
                    continue;
                }
                let u = to / d;
                let cosa = axis.dot(u);
                if cosa <= 0.0 || l.intensity == 0.0 {
                    continue;
                }
                if self.cast_ray(origin, u, d, Some(id)).is_some() {
                    continue; // occluded
                }
                acc += r.spec.light_model.response(l.intensity, d, cosa);
            }
            out.push(acc);
        }
        let sigma = self.robots[id.index()].spec.light_model.noise_sigma;
        out.into_iter()
            .map(|v| {
                let v = if sigma > 0.0 { v + sigma * gaussian(&mut self.rng) } else { v };
                v.clamp(0.0, IR_MAX) as f32
            })
            .collect()
    }

    // ----- state queries -----

    /// Simulated seconds since creation.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.phys.time_step
    }
    /// Substeps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    pub fn time_step(&self) -> f64 {
        self.phys.time_step
    }
    pub fn robot(&self, id: RobotId) -> &Robot {
        &self.robots[id.index()]
    }
    pub fn robots(&self) -> impl Iterator<Item = (RobotId, &Robot)> {
        self.robots.iter().enumerate().map(|(i, r)| (RobotId(i as u32), r))
    }
    pub fn num_robots(&self) -> usize {
        self.robots.len()
    }
    pub fn collisions(&self, id: RobotId) -> u64 {
        self.robots[id.index()].collisions
    }
    pub fn in_contact(&self, id: RobotId) -> bool {
        self.robots[id.index()].in_contact()
    }
    /// Collisions per minute of simulated time since the robot was added.
    pub fn collisions_per_minute(&self, id: RobotId) -> f64 {
        let r = &self.robots[id.index()];
        let el = self.time() - r.added_at;
        if el <= 0.0 { 0.0 } else { r.collisions as f64 * 60.0 / el }
    }
    /// What the robot touches now.
    pub fn touching(&self, id: RobotId) -> Vec<ContactTarget> {
        self.robots[id.index()].touching.iter().map(|t| self.public_target(*t)).collect()
    }

    pub(crate) fn public_target(&self, t: Target) -> ContactTarget {
        match t {
            Target::Wall(w) => ContactTarget::Wall(w as usize),
            Target::Robot(r) => ContactTarget::Robot(RobotId(r)),
            Target::Body(b) => {
                let b = &self.bodies[b as usize];
                match b.kind {
                    BodyKind::Obstacle => ContactTarget::Obstacle(b.index),
                    BodyKind::Box => ContactTarget::Box(b.index),
                }
            }
        }
    }

    // ----- geometry for rendering -----

    pub fn arena(&self) -> &ArenaConfig {
        &self.arena
    }
    pub fn bounds(&self) -> Bounds {
        self.arena.bounds()
    }
    pub fn walls(&self) -> &[WallConfig] {
        &self.arena.walls
    }
    pub fn lights(&self) -> &[LightConfig] {
        &self.arena.lights
    }
    /// Obstacles then boxes, with current poses.
    pub fn bodies(&self) -> impl Iterator<Item = BodyView<'_>> {
        self.bodies.iter().map(|b| BodyView {
            kind: b.kind,
            index: b.index,
            pose: b.pose,
            config: match b.kind {
                BodyKind::Obstacle => &self.arena.obstacles[b.index],
                BodyKind::Box => &self.arena.boxes[b.index],
            },
            outline: &b.outline,
        })
    }
    pub fn body_pose(&self, kind: BodyKind, index: usize) -> Option<Pose> {
        self.bodies.iter().find(|b| b.kind == kind && b.index == index).map(|b| b.pose)
    }

    // ----- recording -----

    /// Starts (or restarts) recording; the current state becomes the first frame.
    pub fn start_recording(&mut self, every: RecordEvery) {
        let n = match every {
            RecordEvery::Steps(n) => n.max(1) as u64,
            RecordEvery::Seconds(t) if t.is_finite() && t > 0.0 => {
                ((t / self.phys.time_step).round() as u64).max(1)
            }
            RecordEvery::Seconds(_) => 1,
        };
        self.recorder = Some(Recorder {
            every: n,
            traj: Trajectory {
                arena: self.arena.clone(),
                every_steps: n.min(u32::MAX as u64) as u32,
                time_step: self.phys.time_step,
                frames: Vec::new(),
            },
        });
        self.record_frame();
    }
    /// Stops recording and returns what was recorded.
    pub fn stop_recording(&mut self) -> Option<Trajectory> {
        self.recorder.take().map(|r| r.traj)
    }
    pub fn recording(&self) -> Option<&Trajectory> {
        self.recorder.as_ref().map(|r| &r.traj)
    }

    pub(crate) fn record_frame(&mut self) {
        let t = self.time();
        let Some(rec) = self.recorder.as_mut() else {
            return;
        };
        rec.traj.frames.push(Frame {
            t,
            robots: self
                .robots
                .iter()
                .map(|r| RobotFrame {
                    pose: r.pose,
                    ir: r.last_ir.clone(),
                    motors: r.levels,
                    in_contact: r.in_contact(),
                    collisions: r.collisions,
                })
                .collect(),
            bodies: self.bodies.iter().map(|b| b.pose).collect(),
        });
    }
}
