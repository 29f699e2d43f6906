//! Handles and contact targets shared by the world, its robots and snapshots. They live apart
//! from [`crate::World`] so that robot state can name what it touches without depending on the
//! world that owns it.

use serde::{Deserialize, Serialize};

/// Handle of a robot in a [`crate::World`] (its insertion index). Methods taking a `RobotId`
/// panic if it was not returned by the same world (a programming error, not a data error).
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
