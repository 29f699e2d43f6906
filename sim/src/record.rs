//! Trajectory recording: snapshots of robots and bodies taken every N substeps into a plain
//! serde struct that the CLI writes out and renders. Recording never draws random numbers, so
//! switching it on does not change a run.

use crate::arena::ArenaConfig;
use crate::geometry::Pose;
use serde::{Deserialize, Serialize};

/// How often to take a snapshot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordEvery {
    /// Every N physics substeps (N ≥ 1; 0 is treated as 1).
    Steps(u32),
    /// Every T seconds of simulated time, rounded to whole substeps (at least one).
    Seconds(f64),
}

/// One robot in one snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotFrame {
    pub pose: Pose,
    /// Last IR values the controller read (the recorder does not read sensors itself).
    pub ir: Vec<u16>,
    /// Commanded (left, right) motor levels.
    pub motors: [i8; 2],
    pub in_contact: bool,
    /// Cumulative collision count.
    pub collisions: u64,
}

/// State of the world at time `t`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    pub t: f64,
    pub robots: Vec<RobotFrame>,
    /// Poses of obstacles then boxes, in arena order.
    pub bodies: Vec<Pose>,
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// The arena the run happened in, so a trajectory file renders on its own.
    pub arena: ArenaConfig,
    /// Substeps between frames.
    pub every_steps: u32,
    pub time_step: f64,
    pub frames: Vec<Frame>,
}

impl Trajectory {
    /// Path of one robot as (x, y) points, for plotting.
    pub fn robot_path(&self, robot: usize) -> Vec<(f64, f64)> {
        self.frames
            .iter()
            .filter_map(|f| f.robots.get(robot))
            .map(|r| (r.pose.x, r.pose.y))
            .collect()
    }
}

#[derive(Clone, Debug)]
pub(crate) struct Recorder {
    pub every: u64,
    pub traj: Trajectory,
}
