//! What the robot did, one [`Sample`] per control period (or every few): pose, commanded
//! motors, the sensors it read afterwards, contact and cumulative collisions. Strategy
//! classification, emergence detection, collision plots and trajectory pictures all read it.

use evojit_sim::{RobotId, World};
use serde::{Deserialize, Serialize};

/// The state after one control period.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Simulated seconds.
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    /// Levels commanded during the period.
    pub m: [i8; 2],
    /// Sensors read at the end of the period.
    pub ir: [u16; 8],
    pub contact: bool,
    /// Cumulative collision onsets.
    pub collisions: u64,
}

impl Sample {
    pub fn of(world: &World, id: RobotId, m: (i8, i8), ir: [u16; 8]) -> Sample {
        let r = world.robot(id);
        let p = r.pose();
        Sample {
            t: world.time(),
            x: p.x,
            y: p.y,
            theta: p.theta,
            m: [m.0, m.1],
            ir,
            contact: r.in_contact(),
            collisions: r.collisions(),
        }
    }

    /// The strongest of the front-facing sensors (1..=4).
    pub fn front(&self) -> u16 {
        self.ir[1..=4].iter().copied().max().unwrap_or(0)
    }

    pub fn ir_max(&self) -> u16 {
        self.ir.iter().copied().max().unwrap_or(0)
    }
}

/// Samples of the last `seconds` (all of them if the track is shorter).
pub fn last(samples: &[Sample], seconds: f64) -> &[Sample] {
    let Some(end) = samples.last() else { return samples };
    let from = samples.partition_point(|s| s.t < end.t - seconds);
    &samples[from..]
}
