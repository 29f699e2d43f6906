//! evojit-sim: a deterministic, headless 2D robot world with a Khepera model.
//!
//! The crate knows nothing of evolution: it offers an arena (walls, movable obstacles, pushable
//! boxes, point lights; all plain serde data), differential-drive robots with IR proximity and
//! ambient-light sensors, a quasi-static contact model built on parry2d queries, collision
//! counting, and trajectory recording. Same arena + seed + commands ⇒ bit-identical state.
//! [`sbot`] builds Van Lierde's s-bot simulator (coloured lights, LEDs, cameras, floor
//! friction areas, wheels with inertia) on the same world.
//!
//! ```
//! use evojit_sim::{ArenaConfig, RobotSpec, World, khepera};
//! let mut world = World::new(&ArenaConfig::default(), 42).unwrap();
//! let id = world.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
//! for _ in 0..10 {
//!     let ir = world.read_ir(id);
//!     let (l, r) = if ir[2].max(ir[3]) > 300 { (5, -5) } else { (8, 8) };
//!     world.control_step(id, l, r, khepera::CONTROL_PERIOD);
//! }
//! assert!(world.time() > 2.9);
//! ```
//!
//! Units: metres, seconds, radians (config files use degrees for angles).
//!
//! Files depend on each other in one direction only, lowest first: `error`, `geometry`, `ids`,
//! `kinematics`, `sensors` ← `arena`, `robot` ← `khepera`, `body`, `walls` ← `broad`,
//! `contact`, `record` ← `world` ← `step`, `snapshot` ← `sbot` (the s-bot simulator, built on
//! [`World`]).

#![forbid(unsafe_code)]

pub mod arena;
mod body;
pub mod boxpush;
mod broad;
mod bvh;
mod contact;
pub mod error;
#[cfg(test)]
mod exhaustive_tests;
pub mod eyehand;
pub mod geometry;
mod ids;
pub mod khepera;
pub mod kinematics;
pub mod record;
pub mod robot;
pub mod sbot;
pub mod sensors;
pub mod snapshot;
mod step;
mod walls;
pub mod world;

pub use arena::{ArenaConfig, BodyConfig, LightConfig, PhysicsConfig, ShapeConfig, WallConfig};
pub use body::BodyView;
pub use error::{ConfigError, SimError};
pub use geometry::{Bounds, DVec2, Pose, wrap_angle};
pub use ids::{BodyKind, ContactTarget, RobotId};
pub use record::{Frame, RecordEvery, RobotFrame, Trajectory};
pub use robot::{IrSensorSpec, Robot, RobotSpec};
pub use sensors::{IrModel, LightModel};
pub use snapshot::{BodyState, RobotState, WorldState};
pub use world::World;
