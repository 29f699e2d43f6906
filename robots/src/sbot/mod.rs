//! Van Lierde's s-bot experiments (seed 003, §4), run from parameter files with the thesis'
//! names (§3.5, Tables 2-6): light finding (and chasing a light-carrying remote-controlled
//! robot), obstacle avoiding, collaborative undirected box pushing with two robots, directed
//! box pushing with the minimal and the designed fitness, and incremental box pushing over the
//! environment levels 0-6. Controllers are [`evojit_engine::neural`] networks evolved by
//! Tuci's GA ([`evojit_engine::ga`]) in the s-bot simulator ([`evojit_sim::sbot`]).
//!
//! * [`config`]: the parameter file; [`scenario`]: set-ups, fitness and success per type;
//! * [`brain`]: the controllers on the chosen backend; [`evaluate`]: evaluations in lockstep;
//! * [`run`]: the GA run and its log; [`family`]: it inside the lifecycle;
//! * [`view`] and [`plot`]: the pictures.

pub mod brain;
pub mod config;
pub mod evaluate;
pub mod family;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod view;
