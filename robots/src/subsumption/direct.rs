//! The baseline (seed 001 §3.4.2): direct GP of the whole behaviour with no levels above
//! level 0 — one program over level 0's outputs with the control functions, arithmetic to
//! do level 1's work, and the same actions; same fitness, same parameters, same maps, the
//! same number of generations as level 2 (so the same number of trials; level 1's
//! evaluations are formulas on 10 cases, not trials).

pub use super::level2::direct_set as primitive_set;
