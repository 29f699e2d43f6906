//! Symbolic regression as a library: load a problem, configure a run, evolve, get a result.
//!
//! The command line (`evojit regress`), the no-argument demo and, later, a Python package all
//! call this API; they choose the evaluation backend (an `Arc<dyn Evaluator<T>>`, so that this
//! crate needs no code generator) and handle files and printing.
//!
//! * [`problem`]: where the data comes from (a built-in benchmark or CSV files).
//! * [`config`]: the user's choices ([`RegressOptions`]) resolved against the data into the
//!   full [`RegressConfig`] that a results header echoes.
//! * [`search`]: the seam for representations: a [`Search`] advances one generation
//!   equivalent at a time and reports its best model as a [`Fitted`]. [`LinearSearch`] is
//!   linear GP on the register machine; [`TreeSearch`] (in [`tree_search`]) is tree GP
//!   on expression trees, the same trait.
//! * [`driver`]: the loop with its stopping rules (budget, time, target R², interrupt) and
//!   the [`RegressResult`].

pub mod config;
pub mod driver;
pub mod problem;
pub mod prune;
pub mod search;
pub mod tree_search;

pub use config::{
    CONSTANT_RANGE, CONSTANTS, DEFAULT_FLOAT_OPS, DEFAULT_GENERATIONS, DEFAULT_POPULATION,
    DEFAULT_TREE_OPS, RegressConfig, RegressOptions, Representation, TARGET_R2, TREE_MAX_DEPTH,
    TREE_MAX_SIZE, TREE_POPULATION, TREE_TOURNAMENT, TreeRun,
};
pub use driver::{Observer, RegressResult, Stop, drive, drive_since, run_linear, run_tree};
pub use problem::{Problem, ProblemSource};
pub use search::{Fitted, FrontPoint, LinearSearch, Search};
pub use tree_search::TreeSearch;

/// Why a regression cannot run. `Input` errors are the caller's to fix (a bad file, name or
/// value) and name what is wrong; `Internal` ones are not.
#[derive(Debug, thiserror::Error)]
pub enum RegressError {
    #[error("{0}")]
    Input(String),
    #[error("{0}")]
    Internal(String),
}

impl RegressError {
    pub fn input(message: impl std::fmt::Display) -> RegressError {
        RegressError::Input(message.to_string())
    }
}
