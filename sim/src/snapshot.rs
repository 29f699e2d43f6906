//! Checkpointing a [`World`]: [`World::snapshot`] captures everything that evolves while a
//! world runs (robot poses, commanded levels and noisy wheel speeds, contact state, collision
//! counters, last IR readings, body poses, the RNG state, the step counter) as plain serde
//! data; [`World::restore`] rebuilds the world from its arena and a snapshot so that it
//! continues exactly as the original would. The contact list is not stored: it is a pure
//! function of the poses and is recomputed on the next step (the touching set's hysteresis
//! makes that recomputation idempotent). Recording is not part of the state.

use crate::arena::ArenaConfig;
use crate::error::{ConfigError, SimError};
use crate::geometry::{Pose, wrap_angle};
use crate::ids::{ContactTarget, RobotId, Target};
use crate::robot::RobotSpec;
use crate::world::World;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// The changing state of one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotState {
    pub spec: RobotSpec,
    pub pose: Pose,
    pub levels: [i8; 2],
    /// Actual wheel speeds (m/s) after motor noise.
    pub wheel: [f64; 2],
    pub touching: Vec<ContactTarget>,
    pub collisions: u64,
    pub added_at: f64,
    pub last_ir: Vec<u16>,
}

/// The changing state of one obstacle or box (arena order: obstacles, then boxes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyState {
    pub pose: Pose,
    /// The body was placed (built or teleported) since the last substep, so the next substep
    /// checks it for overlaps.
    pub moved: bool,
}

/// Everything needed, together with the arena, to continue a world exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldState {
    pub steps: u64,
    /// xoshiro256++ state as four little-endian words.
    pub rng: [u64; 4],
    pub robots: Vec<RobotState>,
    pub bodies: Vec<BodyState>,
}

impl World {
    /// The world's current state (see the module doc).
    pub fn snapshot(&self) -> WorldState {
        let bytes = self.rng.state();
        let mut rng = [0u64; 4];
        for (k, w) in rng.iter_mut().enumerate() {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[8 * k..8 * k + 8]);
            *w = u64::from_le_bytes(b);
        }
        WorldState {
            steps: self.steps,
            rng,
            robots: self
                .robots
                .iter()
                .map(|r| RobotState {
                    spec: r.spec.clone(),
                    pose: r.pose,
                    levels: r.levels,
                    wheel: r.wheel,
                    touching: r.touching.iter().map(|t| self.public_target(*t)).collect(),
                    collisions: r.collisions,
                    added_at: r.added_at,
                    last_ir: r.last_ir.clone(),
                })
                .collect(),
            bodies: self
                .bodies
                .iter()
                .map(|b| BodyState { pose: b.pose, moved: b.pending })
                .collect(),
        }
    }

    /// Rebuilds a world from `arena` (the one it was created with) and a snapshot.
    pub fn restore(arena: &ArenaConfig, state: &WorldState) -> Result<World, SimError> {
        let mut world = World::new(arena, 0)?;
        if state.bodies.len() != world.bodies.len() {
            return Err(ConfigError::new(
                "snapshot.bodies",
                state.bodies.len(),
                format!("the arena has {} obstacles and boxes", world.bodies.len()),
            )
            .into());
        }
        let n_obstacles = arena.obstacles.len();
        let n_bodies = world.bodies.len();
        let n_robots = state.robots.len();
        for (i, r) in state.robots.iter().enumerate() {
            let id = world.add_robot(r.spec.clone(), r.pose)?;
            let n_ir = world.robots[id.index()].last_ir.len();
            if r.last_ir.len() != n_ir {
                return Err(ConfigError::new(
                    format!("snapshot.robots[{i}].last_ir"),
                    r.last_ir.len(),
                    format!("the robot has {n_ir} IR sensors"),
                )
                .into());
            }
            let mut touching = Vec::with_capacity(r.touching.len());
            for t in &r.touching {
                let target = match *t {
                    ContactTarget::Wall(w) if w < arena.walls.len() => Target::Wall(w as u32),
                    ContactTarget::Obstacle(o) if o < n_obstacles => Target::Body(o as u32),
                    ContactTarget::Box(b) if n_obstacles + b < n_bodies => {
                        Target::Body((n_obstacles + b) as u32)
                    }
                    ContactTarget::Robot(RobotId(j)) if (j as usize) < n_robots => Target::Robot(j),
                    other => {
                        return Err(ConfigError::new(
                            format!("snapshot.robots[{i}].touching"),
                            other,
                            "no such wall, body or robot",
                        )
                        .into());
                    }
                };
                touching.push(target);
            }
            touching.sort_unstable();
            let robot = &mut world.robots[id.index()];
            robot.pose = Pose { theta: wrap_angle(r.pose.theta), ..r.pose };
            robot.levels = r.levels;
            robot.wheel = r.wheel;
            robot.touching = touching;
            robot.collisions = r.collisions;
            robot.added_at = r.added_at;
            robot.last_ir = r.last_ir.clone();
        }
        for (b, s) in world.bodies.iter_mut().zip(&state.bodies) {
            b.pose = s.pose;
            b.pending = s.moved;
        }
        let mut seed = [0u8; 32];
        for (k, w) in state.rng.iter().enumerate() {
            seed[8 * k..8 * k + 8].copy_from_slice(&w.to_le_bytes());
        }
        world.rng = Xoshiro256PlusPlus::from_seed(seed);
        world.steps = state.steps;
        world.broad.rebuild(&world.bodies, &world.robots);
        world.contacts_dirty = true;
        Ok(world)
    }
}
