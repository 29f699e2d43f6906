//! The substep integrator and its quasi-static contact model.
//!
//! Robots are velocity-driven (their wheels set the body velocity), bodies have no momentum
//! (floor friction stops a box within a millisecond at these speeds). Each substep:
//! 1. contacts found at the end of the previous step (with a speculative margin) constrain the
//!    robot's desired velocity: the part that would close more than the gap is removed
//!    (the slippery floor lets the wheels slip), and Coulomb friction with coefficient
//!    `wall_friction` — budget proportional to the removed normal velocity — eats into the
//!    tangential slip of the rim, split between sliding and spinning as for a uniform disc;
//!    touching a wall additionally damps spinning;
//! 2. a movable body is pushed when the robots' summed traction (`wheel_friction · m · g`) beats
//!    its floor friction (`floor_friction · m · g`): the pushers keep the fraction
//!    `1 − F_floor / F_traction` of their approach speed and the body's contact point moves with
//!    them (an impulse-like split between translation and rotation);
//! 3. poses are integrated (robots exactly along their wheels' arc, see
//!    [`crate::kinematics`]), then remaining penetrations are removed by position projection
//!    (bodies out of walls and each other, robots out of everything);
//! 4. contacts are detected again and collision onsets counted.
//!
//! Broad phases ([`crate::walls::Walls`], [`crate::broad::BroadPhase`]) pick the candidates of
//! every query; the exact tests then run over them in the same ascending order as a scan over
//! everything would, so the results are identical to the exhaustive version.

use crate::broad::Cursor;
use crate::contact::{RContact, RELEASE_TOL, SLOP, TOUCH_TOL, robot_body, robot_seg};
use crate::geometry::{DVec2, cross, perp, v64, wrap_angle};
use crate::ids::{RobotId, Target};
use crate::kinematics::{chord_velocity, wheel_twist};
use crate::world::World;

/// How far (m) a body or robot may be pushed out of things within one pass before its
/// candidate list, found around where it started, might be incomplete.
const PASS_SLACK: f64 = 0.005;

impl World {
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

    /// Advances the world by one physics substep.
    pub fn step(&mut self) {
        if self.contacts_dirty {
            self.detect_contacts(false);
        }
        let dt = self.phys.time_step;
        let g = self.phys.gravity;
        let mu = self.phys.wall_friction;
        let damp = self.phys.contact_spin_damping;

        for b in &mut self.bodies {
            b.push_force = 0.0;
            b.vel = DVec2::ZERO;
            b.omega = 0.0;
            b.moved = std::mem::take(&mut b.pending);
        }
        self.scratch_vel.clear();
        for r in &self.robots {
            let (v, w) = wheel_twist(r.wheel[0], r.wheel[1], r.spec.axle);
            self.scratch_vel.push((chord_velocity(r.pose.theta, v, w, dt), w));
        }

        // Which bodies are being pushed, and how hard (cooperative pushing adds up).
        for (ri, r) in self.robots.iter().enumerate() {
            let (a, z) = (r.contacts.0 as usize, r.contacts.1 as usize);
            for c in &self.contacts[a..z] {
                if let Target::Body(bi) = c.target {
                    let b = &mut self.bodies[bi as usize];
                    if !b.fixed && self.scratch_vel[ri].0.dot(c.n) - c.dist.max(0.0) / dt > 0.0 {
                        b.push_force += r.spec.wheel_friction * r.spec.mass * g;
                    }
                }
            }
        }
        for b in &mut self.bodies {
            b.push_factor = if b.fixed || b.push_force <= 0.0 {
                0.0
            } else {
                (1.0 - b.floor_friction * b.mass * g / b.push_force).max(0.0)
            };
        }

        for ri in 0..self.robots.len() {
            let (mut vel, mut w) = self.scratch_vel[ri];
            let r = &self.robots[ri];
            let rad = r.spec.radius;
            let (a, z) = (r.contacts.0 as usize, r.contacts.1 as usize);
            self.scratch_lim.clear();
            let mut spin_blocked = false;
            for c in &self.contacts[a..z] {
                let allowed = c.dist.max(0.0) / dt;
                let excess = vel.dot(c.n) - allowed;
                let mut lim = allowed;
                let mut yields = false;
                if let Target::Body(bi) = c.target {
                    let b = &mut self.bodies[bi as usize];
                    if excess > 0.0 && b.push_factor > 0.0 {
                        let vp = b.push_factor * excess;
                        lim += vp;
                        yields = true;
                        // Contact point moves at vp along n; share it between translation and
                        // rotation as a frictionless impulse on a free body would.
                        let arm = c.point - b.pose.position();
                        let rn = cross(arm, c.n);
                        let lambda = vp / (1.0 + rn * rn / b.rg2);
                        b.vel += c.n * lambda;
                        b.omega += lambda * rn / b.rg2;
                    }
                }
                if c.dist <= TOUCH_TOL && !yields {
                    spin_blocked = true;
                }
                self.scratch_lim.push(lim);
            }
            // Two Gauss–Seidel sweeps settle corners (two walls at once).
            for _ in 0..2 {
                for (c, &lim) in self.contacts[a..z].iter().zip(&self.scratch_lim) {
                    let excess = vel.dot(c.n) - lim;
                    if excess <= 0.0 {
                        continue;
                    }
                    vel -= c.n * excess;
                    let t = perp(c.n);
                    let slip = vel.dot(t) + w * rad;
                    let du = slip.clamp(-mu * excess, mu * excess);
                    vel -= t * (du / 3.0);
                    w -= 2.0 * du / (3.0 * rad);
                }
            }
            if spin_blocked {
                w *= 1.0 - damp;
            }
            self.scratch_vel[ri] = (vel, w);
        }

        let nb = self.bodies.len();
        for (ri, (r, &(vel, w))) in self.robots.iter_mut().zip(&self.scratch_vel).enumerate() {
            r.pose.x += vel.x * dt;
            r.pose.y += vel.y * dt;
            r.pose.theta = wrap_angle(r.pose.theta + w * dt);
            self.broad.moved(nb + ri, r.pose.position());
        }
        for (bi, b) in self.bodies.iter_mut().enumerate() {
            if b.vel != DVec2::ZERO || b.omega != 0.0 {
                b.pose.x += b.vel.x * dt;
                b.pose.y += b.vel.y * dt;
                b.pose.theta = wrap_angle(b.pose.theta + b.omega * dt);
                b.moved = true;
                self.broad.moved(bi, b.pose.position());
            }
        }

        self.resolve_penetrations();
        self.steps += 1;
        self.detect_contacts(true);
        if let Some(rec) = &self.recorder
            && self.steps.is_multiple_of(rec.every)
        {
            self.record_frame();
        }
    }

    /// Rebuilds every robot's contact list and touching set; counts onsets if `count`.
    pub(crate) fn detect_contacts(&mut self, count: bool) {
        self.contacts_dirty = false;
        self.contacts.clear();
        self.broad.refresh(&self.bodies, &self.robots);
        let margin = self.margin;
        let nb = self.bodies.len();
        let mut walls = std::mem::take(&mut self.scratch_walls);
        let mut near = std::mem::take(&mut self.scratch_near);
        for ri in 0..self.robots.len() {
            let start = self.contacts.len();
            let c = self.robots[ri].pose.position();
            let rad = self.robots[ri].spec.radius;
            let reach = rad + margin;
            self.walls.nearby(c, reach, &mut walls);
            for &si in &walls {
                let s = &self.walls.segs[si as usize];
                if !s.near(c, reach) {
                    continue;
                }
                let (n, dist) = robot_seg(c, rad, s);
                if dist <= margin {
                    self.contacts.push(RContact {
                        target: Target::Wall(s.wall),
                        seg: si,
                        n,
                        dist,
                        point: c + n * rad,
                    });
                }
            }
            // Leaves are bodies then robots, so this keeps the exhaustive scan's order.
            self.broad.nearby(c, reach, &mut near);
            for &leaf in &near {
                let leaf = leaf as usize;
                if leaf < nb {
                    let b = &self.bodies[leaf];
                    if b.pose.position().distance(c) > reach + b.bound_r {
                        continue;
                    }
                    let (n, dist) = robot_body(c, rad, b);
                    if dist <= margin {
                        self.contacts.push(RContact {
                            target: Target::Body(leaf as u32),
                            seg: 0,
                            n,
                            dist,
                            point: c + n * rad,
                        });
                    }
                    continue;
                }
                let rj = leaf - nb;
                if rj == ri {
                    continue;
                }
                let o = &self.robots[rj];
                let d = o.pose.position() - c;
                let len = d.length();
                let dist = len - rad - o.spec.radius;
                if dist <= margin {
                    let n = if len > 1e-12 { d / len } else { DVec2::X };
                    self.contacts.push(RContact {
                        target: Target::Robot(rj as u32),
                        seg: 0,
                        n,
                        dist,
                        point: c + n * rad,
                    });
                }
            }
            let end = self.contacts.len();
            // Touching set with hysteresis; a polyline counts once however many segments touch.
            let mut now = std::mem::take(&mut self.scratch_targets);
            now.clear();
            let robot = &self.robots[ri];
            for ct in &self.contacts[start..end] {
                let was = robot.touching.contains(&ct.target);
                if (ct.dist <= TOUCH_TOL || (was && ct.dist <= RELEASE_TOL))
                    && !now.contains(&ct.target)
                {
                    now.push(ct.target);
                }
            }
            now.sort_unstable();
            let robot = &mut self.robots[ri];
            if count {
                robot.collisions +=
                    now.iter().filter(|t| !robot.touching.contains(t)).count() as u64;
            }
            std::mem::swap(&mut robot.touching, &mut now);
            self.scratch_targets = now;
            robot.contacts = (start as u32, end as u32);
        }
        self.scratch_walls = walls;
        self.scratch_near = near;
    }

    /// Projects penetrating shapes apart. Bodies yield to walls; robots yield to everything
    /// (their approach was already limited by the velocity pass, so this only mops up residue).
    fn resolve_penetrations(&mut self) {
        let iters = self.phys.solver_iterations;
        let nb = self.bodies.len();
        let nr = self.robots.len();
        let nseg = self.walls.segs.len();
        let mut walls = std::mem::take(&mut self.scratch_walls);
        let mut near = std::mem::take(&mut self.scratch_near);
        for _ in 0..iters {
            let mut moved = false;
            self.broad.refresh(&self.bodies, &self.robots);
            for bi in 0..nb {
                moved |= self.body_out_of_walls(bi, nseg, &mut walls);
            }
            // Body pairs: the broad phase's overlapping pairs, in lexicographic order, until
            // something drifts out of its leaf box; then every remaining pair.
            let mut k = 0;
            let mut linear: Option<(usize, usize)> = None;
            loop {
                let (i, j) = match linear {
                    Some((i, j)) => match next_pair(i, j, nb) {
                        Some(p) => {
                            linear = Some(p);
                            p
                        }
                        None => break,
                    },
                    None => match self.broad.body_pairs().get(k) {
                        Some(&(i, j)) => {
                            k += 1;
                            (i as usize, j as usize)
                        }
                        None => break,
                    },
                };
                moved |= self.separate_bodies(i, j);
                if linear.is_none() && !self.broad.valid() {
                    linear = Some((i, j));
                }
            }
            for ri in 0..nr {
                let rad = self.robots[ri].spec.radius;
                let start = self.robots[ri].pose.position();
                let mut c = start;
                self.broad.nearby(start, rad + PASS_SLACK, &mut near);
                let mut cur = Cursor::new(nb + nr);
                while let Some(leaf) = cur.next(&near) {
                    if leaf < nb {
                        let b = &self.bodies[leaf];
                        if b.pose.position().distance(c) > rad + b.bound_r {
                            continue;
                        }
                        let (n, dist) = robot_body(c, rad, b);
                        if dist < 0.0 {
                            c += n * dist;
                            moved |= dist < -SLOP;
                        }
                    } else if leaf - nb != ri {
                        let o = &self.robots[leaf - nb];
                        let d = o.pose.position() - c;
                        let len = d.length();
                        let dist = len - rad - o.spec.radius;
                        if dist < 0.0 {
                            // Each robot takes half; the other one moves its half on its own turn.
                            let n = if len > 1e-12 { d / len } else { DVec2::X };
                            c += n * (dist * 0.5 - 1e-9);
                            moved |= dist < -SLOP;
                        }
                    }
                    if c.distance(start) > PASS_SLACK || !self.broad.valid() {
                        cur.go_linear(leaf);
                    }
                }
                // The detection margin exceeds one substep of travel, so any wall this robot can
                // have reached is already in its contact list.
                let (a, z) = self.robots[ri].contacts;
                for ct in &self.contacts[a as usize..z as usize] {
                    if !matches!(ct.target, Target::Wall(_)) {
                        continue;
                    }
                    let (n, dist) = robot_seg(c, rad, &self.walls.segs[ct.seg as usize]);
                    if dist < 0.0 {
                        c += n * dist;
                        moved |= dist < -SLOP;
                    }
                }
                let r = &mut self.robots[ri];
                r.pose.x = c.x;
                r.pose.y = c.y;
                self.broad.moved(nb + ri, c);
            }
            if !moved {
                break;
            }
        }
        self.scratch_walls = walls;
        self.scratch_near = near;
    }

    /// Pushes body `bi` out of the walls it penetrates (if it is movable and moved); true if
    /// it was deeper than [`SLOP`] somewhere.
    fn body_out_of_walls(&mut self, bi: usize, nseg: usize, walls: &mut Vec<u32>) -> bool {
        let identity = parry2d::math::Pose::identity();
        let b = &mut self.bodies[bi];
        if b.fixed || !b.moved {
            return false;
        }
        let start = b.pose.position();
        self.walls.nearby(start, b.bound_r + PASS_SLACK, walls);
        let mut cur = Cursor::new(nseg);
        let mut deep = false;
        while let Some(si) = cur.next(walls) {
            let s = &self.walls.segs[si];
            if !s.near(b.pose.position(), b.bound_r) {
                continue;
            }
            if let Ok(Some(ct)) =
                parry2d::query::contact(&b.pose.to_parry(), b.geom.shape(), &identity, &s.seg, 0.0)
                && ct.dist < 0.0
            {
                let shift = v64(ct.normal1) * ct.dist as f64;
                b.pose.x += shift.x;
                b.pose.y += shift.y;
                deep |= (ct.dist as f64) < -SLOP;
                if b.pose.position().distance(start) > PASS_SLACK {
                    cur.go_linear(si);
                }
            }
        }
        self.broad.moved(bi, b.pose.position());
        deep
    }

    /// Separates bodies `i < j` if either moved and they overlap, sharing the correction by
    /// inverse mass; true if they were deeper than [`SLOP`].
    fn separate_bodies(&mut self, i: usize, j: usize) -> bool {
        let (lo, hi) = self.bodies.split_at_mut(j);
        let (bi, bj) = (&mut lo[i], &mut hi[0]);
        if !(bi.moved || bj.moved)
            || bi.pose.position().distance(bj.pose.position()) > bi.bound_r + bj.bound_r
        {
            return false;
        }
        let wi = if bi.fixed { 0.0 } else { 1.0 / bi.mass };
        let wj = if bj.fixed { 0.0 } else { 1.0 / bj.mass };
        if wi + wj == 0.0 {
            return false;
        }
        if let Ok(Some(ct)) = parry2d::query::contact(
            &bi.pose.to_parry(),
            bi.geom.shape(),
            &bj.pose.to_parry(),
            bj.geom.shape(),
            0.0,
        ) && ct.dist < 0.0
        {
            let n = v64(ct.normal1) * ct.dist as f64;
            let (fi, fj) = (wi / (wi + wj), wj / (wi + wj));
            bi.pose.x += n.x * fi;
            bi.pose.y += n.y * fi;
            bj.pose.x -= n.x * fj;
            bj.pose.y -= n.y * fj;
            bi.moved |= fi > 0.0;
            bj.moved |= fj > 0.0;
            let (pi, pj) = (bi.pose.position(), bj.pose.position());
            self.broad.moved(i, pi);
            self.broad.moved(j, pj);
            return (ct.dist as f64) < -SLOP;
        }
        false
    }
}

/// The pair after `(i, j)` in the lexicographic order of pairs `i < j < n`.
fn next_pair(i: usize, j: usize, n: usize) -> Option<(usize, usize)> {
    if j + 1 < n {
        Some((i, j + 1))
    } else if i + 2 < n {
        Some((i + 1, i + 2))
    } else {
        None
    }
}
