//! Liu & Iba's eye-hand world (seed 001 §3.2, §3.4.1): a 100 × 100 cm arena with white
//! walls, two Kheperas — the "eye" with a camera turret (one colour scan line) and the
//! "hand" with a gripper — a cylinder and a goal of distinct colours.
//!
//! The paper's robots act in discrete macro actions (§3.4.1: move forward, move backward,
//! turn about 30° left or right and move forward), so this world moves bodies kinematically
//! by whole actions instead of integrating wheel speeds: a move advances in small sub-steps
//! and stops at the first one that would overlap a wall or another body (the quasi-static
//! contact of a Khepera, which does not push other robots). That keeps one action a few
//! hundred floating-point operations, which matters at 2000 programs × 10 maps × dozens of
//! actions per generation. Files, lowest first: `map` (random initial positions) ←
//! `camera` (the scan line, by ray casting) ← `world` (actions, the gripper).
//!
//! ```
//! use evojit_sim::eyehand::{Action, EyeHand, Map, Robot};
//! use rand::SeedableRng;
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! let mut w = EyeHand::new(Map::random(&mut rng));
//! let before = w.hand_to_cylinder();
//! w.act(Robot::Hand, Action::Forward);
//! assert!(w.hand_to_cylinder() != before || w.can_grip());
//! let line = w.scan();
//! assert_eq!(line.len(), w.camera.pixels);
//! ```

pub mod camera;
pub mod map;
pub mod world;

pub use camera::{Blob, Camera, Colour, Lens};

/// [`crate::geometry::wrap_angle`], bit for bit, without its `fmod` for the angles a trial
/// produces (within a turn of the range): `a % TAU` is `a` itself when `|a| < TAU`.
pub fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut r = if a.abs() < TAU { a } else { a % TAU };
    if r <= -PI {
        r += TAU;
    } else if r > PI {
        r -= TAU;
    }
    r
}
pub use map::Map;
pub use world::{Action, EyeHand, Robot};

/// Side of the square arena (m).
pub const ARENA: f64 = 1.0;
/// Radius of both Kheperas (55 mm body).
pub const ROBOT_RADIUS: f64 = crate::khepera::RADIUS;
/// Radius of the cylinder the gripper can hold (the Khepera gripper takes objects of a few
/// centimetres).
pub const CYLINDER_RADIUS: f64 = 0.015;
/// Radius of the goal: a coloured post the eye can see, standing in a goal area of
/// [`GOAL_AREA`]; the post does not block the robots (it marks a place on the floor).
pub const GOAL_RADIUS: f64 = 0.015;
/// The cylinder counts as delivered when put down within this distance of the goal.
pub const GOAL_AREA: f64 = 0.06;
/// Length of one forward or backward move.
pub const STEP: f64 = 0.04;
/// Turn of the turning actions (§3.4.1: about 30 degrees).
pub const TURN: f64 = std::f64::consts::PI / 6.0;
/// The gripper's reach: the cylinder can be gripped when its centre is this close to the
/// gripper point (just in front of the hand's body).
pub const GRIP_RANGE: f64 = 0.04;
/// Distance of the gripper point in front of the hand's centre.
pub const GRIP_OFFSET: f64 = ROBOT_RADIUS + 0.01;

#[cfg(test)]
mod tests {
    #[test]
    fn wrap_is_wrap_angle_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let tau = std::f64::consts::TAU;
        let edges = [0.0, -0.0, tau, -tau, 0.5 * tau, -0.5 * tau, 1.5 * tau, 2.0 * tau, 1e9];
        let random = (0..100_000).map(|_| rng.random_range(-3.0 * tau..3.0 * tau));
        for a in edges.into_iter().chain(random) {
            let want = crate::geometry::wrap_angle(a);
            assert_eq!(super::wrap(a).to_bits(), want.to_bits(), "{a}");
        }
    }
}
