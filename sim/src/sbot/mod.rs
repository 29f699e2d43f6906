//! The s-bot simulator of Van Lierde's thesis (§3.3): a rectangular arena with bricks, boxes
//! and light-boxes, floor-friction sub-areas, coloured lights, and s-bots with 15 IR slots, 8
//! ambient-light slots, sectored (colour, monochrome, proximity) cameras, wheels driven by
//! inputs in [0, 1] with inertia, and an LED.
//!
//! ```
//! use evojit_sim::sbot::{SbotConfig, SbotWorld};
//! let cfg = SbotConfig { arena_num_lights: 1, ..SbotConfig::default() };
//! let mut w = SbotWorld::new(&cfg, 7).unwrap();
//! let id = w.robot_ids().next().unwrap();
//! for _ in 0..10 {
//!     let s = w.read_sensors(id);
//!     let turn = if s.al[1] > s.al[7] { 0.3 } else { 0.0 };
//!     w.set_wheels(id, 0.8 - turn, 0.8 + turn / 2.0);
//!     w.step(0.1);
//! }
//! assert!((w.time() - 1.0).abs() < 1e-9);
//! ```

mod config;
mod response;
mod world;

pub use config::{Colour, SbotConfig};
pub use response::{IR_ANGLES, IR_DISTANCES, IR_TABLE, al_response, ir_response};
pub use world::{SbotLight, SbotSensors, SbotWorld, sector};
