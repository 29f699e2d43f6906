//! Nordin & Banzhaf's two Khepera obstacle-avoidance experiments, run from experiment files.
//!
//! * [`control`]: Experiment 1, direct control (seed §7, Table 1; files keep the key
//!   `khepera-direct`) — 50 controllers f(s0..s7) = (m1, m2), each
//!   driving the real (simulated) robot for one 300 ms period when it is evaluated.
//! * [`memory`]: Experiment 2 (seed §8-9, Table 2) — a planning thread drives the robot with
//!   the best world model g(s, m1, m2, state) = (fitness, state'), a learning thread evolves
//!   that model by symbolic regression over a 50-event memory buffer.
//!
//! Shared here: the fitness of eq. (3), the Khepera's [`Sensor`] and [`Controller`] seams, the
//! per-period [`track::Sample`]s from which [`strategy`] and [`emergence`] read behaviour,
//! and [`family`]: both experiments as families of the generic lifecycle.
//!
//! Motor encoding: the robot is commanded in signed speed levels −7..=8 (7 backward, zero,
//! 8 forward), as the sim's `khepera` module defines them, and eq. (3) uses these signed
//! levels. A controller's motor output `v` (i32) maps to `level = v.rem_euclid(16) − 7`, so
//! every output value is a valid level. The world model's m1, m2 *inputs* are the paper's
//! 0..=15 (level + 7), see `buffer::motor_input`.

pub mod batch;
pub mod buffer;
pub mod config;
pub mod control;
pub mod emergence;
pub mod family;
pub mod learner;
pub mod memory;
pub mod planner;
pub mod render;
pub mod run;
pub mod strategy;
pub mod track;
pub mod view;

use evojit_sim::{ArenaConfig, RobotId, RobotSpec, World, khepera};

use config::{FitnessConfig, RobotConfig};

/// Reads the 8 IR proximity sensors (0..=1023, higher = closer).
pub trait Sensor {
    fn read(&mut self) -> [u16; 8];
}

/// Chooses motor levels from the sensors: an evolved program, or a planner over a model.
pub trait Controller {
    fn act(&mut self, sensors: &[u16; 8]) -> (i8, i8);
}

/// The simulated Khepera in its world.
pub struct Khepera<'w> {
    pub world: &'w mut World,
    pub id: RobotId,
}

impl Sensor for Khepera<'_> {
    fn read(&mut self) -> [u16; 8] {
        self.world.read_ir(self.id)
    }
}

/// Output value → motor level: `v.rem_euclid(16) − 7` (documented in the module doc).
pub fn level_of(v: i32) -> i8 {
    v.rem_euclid(khepera::NUM_LEVELS as i32) as i8 + khepera::MIN_LEVEL
}

/// Eq. (3) with signed levels: α(m1 + m2 − |m1 − m2|) − β Σ s_i. Signed, so that backing up
/// earns no pleasure (with 0..=15 indices, full reverse would count as half speed forward).
pub fn fitness(f: &FitnessConfig, m1: i8, m2: i8, s: &[u16; 8]) -> i32 {
    let (a, b) = (m1 as i32, m2 as i32);
    let pain: i32 = s.iter().map(|&v| v as i32).sum();
    f.alpha * (a + b - (a - b).abs()) - f.beta * pain
}

/// A Khepera with the configured noise.
pub fn robot_spec(r: &RobotConfig) -> RobotSpec {
    let mut spec = RobotSpec::khepera();
    spec.ir_model.noise_sigma = r.ir_noise;
    spec.motor_noise = r.motor_noise;
    spec.speed_per_level = r.speed_per_level;
    spec.ir_model.max_range = r.ir_range;
    spec
}

/// A fresh world from `seed` with one Khepera at a random free pose.
pub fn new_world(
    arena: &ArenaConfig,
    robot: &RobotConfig,
    seed: u64,
) -> anyhow::Result<(World, RobotId)> {
    let mut world = World::new(arena, seed)?;
    let id = world.add_robot_random(robot_spec(robot), robot.start_clearance)?;
    Ok((world, id))
}
