//! Datasets for symbolic regression.
//!
//! - [`Dataset`]: column-major inputs plus a target, loaded from / written to CSV with one-line,
//!   located error messages ([`DataError`]).
//! - [`Expr`]: a small formula language (`+ - * / ^`, `sin cos tan exp log sqrt asinh abs sum_inv`)
//!   used to define benchmark targets.
//! - [`problems`]: the built-in benchmark problems (Koza, Nguyen, Keijzer, Pagie, Nordin; 16 Feynman
//!   equations of AI Feynman / SRBench) from the
//!   embedded `sr-benchmarks.toml` and `feynman.toml`, and deterministic, seeded generation of their train/test data.

pub mod dataset;
pub mod error;
pub mod expr;
pub mod problems;

pub use dataset::Dataset;
pub use error::{DataError, ParseError};
pub use expr::{Expr, Func};
pub use problems::{
    Problem, ProblemSummary, Range, Sampling, builtin, describe, find, parse_problems, try_builtin,
};
