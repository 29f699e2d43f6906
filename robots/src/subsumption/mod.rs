//! Liu & Iba's evolutionary subsumption (seed 001 §3): the eye and the hand Khepera learn to
//! bring a cylinder to a goal, with a controller in four levels, each built on the one below
//! (§3.3.2, Fig. 8):
//!
//! * [`level0`], image processing (fixed code): widths, offsets and presence of the hand and
//!   the object in the eye's scan line;
//! * [`level1`], distance assessing, by symbolic regression with the engine's tree GP over
//!   maps drawn afresh every generation;
//!   [`formula`] is level 1's fixed result in the form level 2 evaluates it in;
//! * [`level2`], path planning, by tree GP over level 1's outputs (valued control programs:
//!   IFLTE, PROG2, Data_req, IFV_hand, IFV_obj), with fitness cases rising from 1 to 10;
//! * [`level3`], scheduling (fixed code): when the hand picks the cylinder up and puts it down.
//!
//! [`trial`] is the world a level-2 program acts in; [`direct`] is the paper's baseline (one
//! GP over level 0's outputs, no levels); [`experiment`] and [`family`] put both under the
//! experiment lifecycle (`robots/experiments/subsumption*.toml`), [`plot`] draws Fig. 10, 12
//! and 13; [`bounds`] measures what an oracle and hand-written programs achieve under the
//! same rules (is a miss the world's or the search's?).

pub mod bounds;
pub mod config;
pub mod direct;
pub mod experiment;
pub mod family;
pub mod formula;
pub mod level0;
pub mod level1;
pub mod level2;
pub mod level3;
pub mod plot;
pub mod trial;
