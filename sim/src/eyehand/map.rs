//! Initial positions of a trial ("maps", seed 001 §3.3.2 and §3.4.1): random poses of the
//! eye and the hand, random positions of the cylinder and the goal, none overlapping.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::{ARENA, CYLINDER_RADIUS, GOAL_AREA, ROBOT_RADIUS};
use crate::geometry::{DVec2, Pose};

/// The initial state of one trial.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Map {
    pub eye: Pose,
    pub hand: Pose,
    pub cylinder: DVec2,
    pub goal: DVec2,
}

/// Clearance kept between bodies and from the walls when placing them.
const CLEARANCE: f64 = 0.02;
/// The goal is at least this far from the cylinder, so a trial has something to carry.
const MIN_GOAL_DISTANCE: f64 = 2.0 * GOAL_AREA + 0.05;

impl Map {
    /// Uniformly random non-overlapping positions and headings (rejection sampling).
    pub fn random<R: rand::Rng + ?Sized>(rng: &mut R) -> Map {
        let point = |r: f64, rng: &mut R| {
            let m = r + CLEARANCE;
            DVec2::new(rng.random_range(m..ARENA - m), rng.random_range(m..ARENA - m))
        };
        loop {
            let e = point(ROBOT_RADIUS, rng);
            let h = point(ROBOT_RADIUS, rng);
            let c = point(CYLINDER_RADIUS, rng);
            let g = point(GOAL_AREA, rng);
            let apart = |a: DVec2, ra: f64, b: DVec2, rb: f64| a.distance(b) > ra + rb + CLEARANCE;
            if apart(e, ROBOT_RADIUS, h, ROBOT_RADIUS)
                && apart(e, ROBOT_RADIUS, c, CYLINDER_RADIUS)
                && apart(h, ROBOT_RADIUS, c, CYLINDER_RADIUS + 0.03)
                && c.distance(g) > MIN_GOAL_DISTANCE
            {
                let tau = std::f64::consts::TAU;
                let eye = Pose::new(e.x, e.y, rng.random_range(-0.5..0.5) * tau);
                let hand = Pose::new(h.x, h.y, rng.random_range(-0.5..0.5) * tau);
                return Map { eye, hand, cylinder: c, goal: g };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn random_maps_are_inside_and_apart() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        for _ in 0..500 {
            let m = Map::random(&mut rng);
            for (p, r) in [
                (m.eye.position(), ROBOT_RADIUS),
                (m.hand.position(), ROBOT_RADIUS),
                (m.cylinder, CYLINDER_RADIUS),
            ] {
                assert!(p.x > r && p.y > r && p.x < ARENA - r && p.y < ARENA - r);
            }
            assert!(m.eye.position().distance(m.hand.position()) > 2.0 * ROBOT_RADIUS);
            assert!(m.hand.position().distance(m.cylinder) > ROBOT_RADIUS + CYLINDER_RADIUS);
            assert!(m.cylinder.distance(m.goal) > 2.0 * GOAL_AREA);
        }
    }
}
