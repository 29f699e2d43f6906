//! Kamio & Iba's box-pushing task (seed 001 §2, seed 004 §3): a robot, a box and a goal area
//! on an open plane, seen through a camera as coarse state classes.
//!
//! * [`geom`]: the plane (a small 2-vector) and a scene (robot pose, box, goal);
//! * [`view`]: the camera's state classes (direction sectors, distance bands, "straight"
//!   states in front of the legs, "lost" / "lost into left/right" with a memory);
//! * [`ideal`]: the GP stage's ideal simulator (a circle robot, ideal moves and turns, the
//!   seeds' two box-transfer rules);
//! * [`real`]: the "real" robots (AIBO-like, HOAP-1-like): non-ideal noisy actions, a box
//!   held between the front legs, contact that deflects a box hit off centre.
//!
//! This module knows nothing of programs or learning: it moves bodies and reports classes.

pub mod geom;
pub mod ideal;
pub mod real;
pub mod view;

pub use geom::{MAX_LENGTH, Scene, StartSpec, V2, check_length};
pub use ideal::{IdealParams, IdealSim, IdealState, Move};
pub use real::{LegPush, RealAction, RealBody, RealParams, RealRobot};
pub use view::{Camera, Dir, LostMemory, Seen, ViewSpec};
