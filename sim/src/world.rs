//! The simulated world: static walls, movable bodies, lights and robots, advanced with a fixed
//! substep. Every world owns its seeded RNG, so a run is a pure function of (arena, seed,
//! commands): no thread, clock or global state is consulted.

use crate::arena::{ArenaConfig, LightConfig, PhysicsConfig, WallConfig};
use crate::body::Body;
pub use crate::body::BodyView;
use crate::broad::BroadPhase;
use crate::contact::{RContact, RELEASE_TOL};
use crate::error::{ConfigError, SimError};
use crate::geometry::{Bounds, DVec2, Pose, dv, point_in_polygon, rotate, v32, wrap_angle};
use crate::ids::Target;
pub use crate::ids::{BodyKind, ContactTarget, RobotId};
use crate::record::{Frame, RecordEvery, Recorder, RobotFrame, Trajectory};
use crate::robot::{Robot, RobotSpec};
use crate::sensors::{IR_MAX, gaussian};
use crate::walls::Walls;
use parry2d::query::{PointQuery, Ray, RayCast};
use parry2d::shape::Ball;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const PLACEMENT_ATTEMPTS: u32 = 10_000;

/// The simulated world. `Clone` gives an independent copy (including the RNG state).
#[derive(Clone, Debug)]
pub struct World {
    pub(crate) arena: ArenaConfig,
    pub(crate) phys: PhysicsConfig,
    pub(crate) walls: Walls,
    pub(crate) bodies: Vec<Body>,
    pub(crate) robots: Vec<Robot>,
    /// Kept valid (every object inside its leaf box) by every public `&mut self` method.
    pub(crate) broad: BroadPhase,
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
    pub(crate) scratch_walls: Vec<u32>,
    pub(crate) scratch_near: Vec<u32>,
}

impl World {
    /// Builds a world from a validated copy of `arena`, with its RNG seeded from `seed`.
    pub fn new(arena: &ArenaConfig, seed: u64) -> Result<World, ConfigError> {
        arena.validate()?;
        let mut bodies: Vec<Body> = Vec::new();
        for (i, b) in arena.obstacles.iter().enumerate() {
            bodies.push(Body::new(BodyKind::Obstacle, i, b));
        }
        for (i, b) in arena.boxes.iter().enumerate() {
            bodies.push(Body::new(BodyKind::Box, i, b));
        }
        let mut broad = BroadPhase::default();
        broad.rebuild(&bodies, &[]);
        Ok(World {
            arena: arena.clone(),
            phys: arena.physics.clone(),
            walls: Walls::new(&arena.walls),
            bodies,
            robots: Vec::new(),
            broad,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            steps: 0,
            contacts: Vec::new(),
            contacts_dirty: true,
            margin: RELEASE_TOL + 1e-3,
            recorder: None,
            scratch_vel: Vec::new(),
            scratch_lim: Vec::new(),
            scratch_targets: Vec::new(),
            scratch_walls: Vec::new(),
            scratch_near: Vec::new(),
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
        self.broad.rebuild(&self.bodies, &self.robots);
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
        let mut near = Vec::new();
        self.walls.nearby(pos, radius, &mut near);
        for &si in &near {
            let s = &self.walls.segs[si as usize];
            if s.near(pos, radius)
                && (s.seg.distance_to_local_point(v32(pos), true) as f64) < radius
            {
                return false;
            }
        }
        self.broad.nearby(pos, radius, &mut near);
        let nb = self.broad.n_bodies();
        for &leaf in &near {
            let leaf = leaf as usize;
            if leaf < nb {
                let b = &self.bodies[leaf];
                if b.pose.position().distance(pos) < radius + b.bound_r
                    && (b.geom.shape().distance_to_point(&b.pose.to_parry(), v32(pos), true) as f64)
                        < radius
                {
                    return false;
                }
            } else {
                let r = &self.robots[leaf - nb];
                if r.pose.position().distance(pos) < radius + r.spec.radius {
                    return false;
                }
            }
        }
        true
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

    /// Sets a robot's wheel speeds directly in m/s (left, right), clamped to the spec's top
    /// speed, without motor levels or motor noise: for robots with continuous motor commands.
    pub fn set_wheel_speeds(&mut self, id: RobotId, left: f64, right: f64) {
        let r = &mut self.robots[id.index()];
        let max = r.spec.max_speed();
        let clamp = |v: f64| if v.is_finite() { v.clamp(-max, max) } else { 0.0 };
        r.wheel = [clamp(left), clamp(right)];
    }

    /// Changes the floor-friction coefficient of an obstacle or box (e.g. as it crosses floor
    /// areas of different friction); negative or non-finite values are ignored.
    pub fn set_body_floor_friction(&mut self, kind: BodyKind, index: usize, mu: f64) {
        if !(mu.is_finite() && mu >= 0.0) {
            return;
        }
        if let Some(b) = self.bodies.iter_mut().find(|b| b.kind == kind && b.index == index) {
            b.floor_friction = mu;
        }
    }

    /// Teleports an obstacle or box (e.g. to set up an episode); overlaps are resolved on the
    /// next step. Returns false (and changes nothing) for a missing body or a non-finite pose.
    pub fn set_body_pose(&mut self, kind: BodyKind, index: usize, pose: Pose) -> bool {
        let Some(bi) = self.bodies.iter().position(|b| b.kind == kind && b.index == index) else {
            return false;
        };
        if !pose.is_finite() {
            return false;
        }
        let b = &mut self.bodies[bi];
        b.pose = Pose { theta: wrap_angle(pose.theta), ..pose };
        b.pending = true;
        self.broad.moved(bi, pose.position());
        self.broad.refresh(&self.bodies, &self.robots);
        self.contacts_dirty = true;
        true
    }

    /// Teleports a robot (e.g. to reset an episode). Contact onsets caused by this are counted
    /// on the next step as usual.
    pub fn set_robot_pose(&mut self, id: RobotId, pose: Pose) {
        if pose.is_finite() {
            self.robots[id.index()].pose = Pose { theta: wrap_angle(pose.theta), ..pose };
            self.broad.moved(self.bodies.len() + id.index(), pose.position());
            self.broad.refresh(&self.bodies, &self.robots);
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
        let mut hit = self.walls.cast_ray(&ray, &mut best);
        let skip = skip.map(|r| self.bodies.len() + r.index());
        self.broad.cast_ray(&ray, &mut best, |leaf, best| {
            if Some(leaf as usize) != skip && self.cast_leaf(leaf as usize, &ray, best) {
                hit = true;
            }
        });
        hit.then_some(best as f64)
    }

    /// Casts many rays at once (e.g. all of a robot's sensor beams): `out[k]` is what
    /// [`World::cast_ray`] would return for `rays[k]` = (origin, unit direction) and range
    /// `max`. One broad-phase query covers them all, so close-together rays are cheap.
    pub fn cast_rays(
        &self,
        rays: &[(DVec2, DVec2)],
        max: f64,
        skip: Option<RobotId>,
        out: &mut [Option<f64>],
    ) {
        let Some(&(first, _)) = rays.first() else { return };
        let (mut lo, mut hi) = (first, first);
        for &(o, d) in rays {
            let e = o + d * max;
            lo = lo.min(o).min(e);
            hi = hi.max(o).max(e);
        }
        let centre = (lo + hi) * 0.5;
        let reach = 0.5 * (hi.x - lo.x).max(hi.y - lo.y);
        let mut walls = Vec::new();
        let mut near = Vec::new();
        self.walls.candidates(centre, reach, &mut walls);
        self.broad.candidates(centre, reach, &mut near);
        if let Some(s) = skip {
            let me = (self.bodies.len() + s.index()) as u32;
            near.retain(|&l| l != me);
        }
        for (&(o, d), slot) in rays.iter().zip(out.iter_mut()) {
            let ray = Ray::new(v32(o), v32(d));
            let mut best = max as f32;
            let mut hit = false;
            for &si in &walls {
                if let Some(t) = self.walls.segs[si as usize].seg.cast_local_ray(&ray, best, true) {
                    best = t;
                    hit = true;
                }
            }
            for &leaf in &near {
                hit |= self.cast_leaf(leaf as usize, &ray, &mut best);
            }
            *slot = hit.then_some(best as f64);
        }
    }

    /// Ray test against broad-phase leaf `leaf` (a body, then robots); shortens `best` on a hit.
    #[inline]
    fn cast_leaf(&self, leaf: usize, ray: &Ray, best: &mut f32) -> bool {
        let t = match self.bodies.get(leaf) {
            Some(b) => b.geom.shape().cast_ray(&b.pose.to_parry(), ray, *best, true),
            None => {
                let r = &self.robots[leaf - self.bodies.len()];
                Ball::new(r.spec.radius as f32).cast_ray(&r.pose.to_parry(), ray, *best, true)
            }
        };
        if let Some(t) = t {
            *best = t;
        }
        t.is_some()
    }

    fn ir_expected_range(&self, id: RobotId, first: usize, out: &mut [f64]) {
        let r = &self.robots[id.index()];
        let model = &r.spec.ir_model;
        let c = r.pose.position();
        let th = r.pose.theta;
        let (s, co) = th.sin_cos();
        let rot = |p: [f64; 2]| DVec2::new(co * p[0] - s * p[1], s * p[0] + co * p[1]);
        let max = model.max_range;
        // Every ray starts on the rim and ends within `max`: one broad-phase query per read
        // finds everything any of them can hit.
        let reach = r.spec.radius + max + 1e-3;
        let mut walls = Vec::new();
        let mut near = Vec::new();
        self.walls.candidates(c, reach, &mut walls);
        self.broad.candidates(c, reach, &mut near);
        let me = (self.bodies.len() + id.index()) as u32;
        near.retain(|&l| l != me);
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
                for &si in &walls {
                    if let Some(t) =
                        self.walls.segs[si as usize].seg.cast_local_ray(&ray, best, true)
                    {
                        best = t;
                        hit = true;
                    }
                }
                for &leaf in &near {
                    hit |= self.cast_leaf(leaf as usize, &ray, &mut best);
                }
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
