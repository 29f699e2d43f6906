//! Errors of the data module.
//!
//! Every message is a single line that names where the problem is: the file (or other source
//! name), the line (file line numbers as an editor shows them, the header being line 1), and the
//! column or field.

use std::path::PathBuf;

use thiserror::Error;

/// A syntax error in a formula, with its 1-based character position.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("formula '{formula}': position {position}: {message}")]
pub struct ParseError {
    /// The whole formula text.
    pub formula: String,
    /// 1-based character position of the offending token (`len + 1` for "at the end").
    pub position: usize,
    /// What is wrong there.
    pub message: String,
}

/// Everything that can go wrong loading, generating or writing a dataset.
#[derive(Debug, Error)]
pub enum DataError {
    /// A file could not be opened, read or written.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        /// "read", "create", "write", ...
        action: &'static str,
        #[source]
        source: std::io::Error,
    },

    /// A CSV-level error that is not one of the specific cases below (e.g. invalid UTF-8).
    #[error("{source_name}{}: {message}", fmt_line(*line))]
    Csv { source_name: String, line: Option<u64>, message: String },

    /// The file has no header row at all.
    #[error("{source_name}: empty file, expected a header row followed by data rows")]
    EmptyFile { source_name: String },

    /// The file has a header but no data rows.
    #[error("{source_name}: no data rows")]
    NoData { source_name: String },

    /// A header field is empty.
    #[error("{source_name} line 1: column {position} has an empty name")]
    EmptyColumnName { source_name: String, position: usize },

    /// Two header fields have the same name (positions are 1-based).
    #[error(
        "{source_name} line 1: duplicate column name '{column}' (columns {first} and {second})"
    )]
    DuplicateColumn { source_name: String, column: String, first: usize, second: usize },

    /// A requested column (target or selected input) is not in the header.
    #[error("{source_name}: no {role} column '{column}'; available columns: {available}")]
    MissingColumn { source_name: String, role: &'static str, column: String, available: String },

    /// The target is the only column (or the input selection is empty / names the target).
    #[error("{source_name}: {message}")]
    BadSelection { source_name: String, message: String },

    /// A data row has a different number of fields than the header.
    #[error("{source_name} line {line}: {found} fields, expected {expected}")]
    RaggedRow { source_name: String, line: u64, found: usize, expected: usize },

    /// A cell is empty.
    #[error("{source_name} line {line}, column '{column}': empty cell, expected a number")]
    EmptyCell { source_name: String, line: u64, column: String },

    /// A cell is not a number.
    #[error("{source_name} line {line}, column '{column}': '{value}' is not a number")]
    NotANumber { source_name: String, line: u64, column: String, value: String },

    /// A cell is NaN or infinite.
    #[error("{source_name} line {line}, column '{column}': '{value}' is not a finite number")]
    NonFinite { source_name: String, line: u64, column: String, value: String },

    /// A dataset's fields are inconsistent (column lengths, names).
    #[error("dataset: {0}")]
    Shape(String),

    /// An argument is out of its domain (e.g. a split fraction outside [0, 1]).
    #[error("{0}")]
    InvalidArgument(String),

    /// A formula does not parse.
    #[error(transparent)]
    Parse(#[from] ParseError),

    /// A problem file (TOML) is malformed.
    #[error("{source_name}{}: {message}", fmt_line(*line))]
    ProblemFile { source_name: String, line: Option<u64>, message: String },

    /// A problem definition is inconsistent (bad sampling, unknown variable, ...).
    #[error("problem '{problem}': {message}")]
    InvalidProblem { problem: String, message: String },

    /// No built-in problem has that name.
    #[error("unknown problem '{name}'; available problems: {available}")]
    UnknownProblem { name: String, available: String },

    /// Generating a problem's data produced a bad value (non-finite, or non-integer for an
    /// integer problem).
    #[error("problem '{problem}' ({set} set): {message}")]
    Generation { problem: String, set: &'static str, message: String },
}

fn fmt_line(line: Option<u64>) -> String {
    match line {
        Some(l) => format!(" line {l}"),
        None => String::new(),
    }
}
