//! Errors as the command line reports them: one line on stderr and an exit code.
//!
//! A [`CliError::User`] is the user's to fix (a bad file, flag or value): exit code 2, as
//! clap uses for bad flags. Anything else is ours: exit code 1.

use std::fmt;

pub enum CliError {
    /// Bad input: a malformed file, an unknown name, an out-of-range value.
    User(String),
    /// A failure that is not the user's doing (I/O on our own output, a bug).
    Internal(anyhow::Error),
    /// An experiment stopped by Ctrl-C after writing its checkpoint: exit code 130.
    Interrupted,
}

pub type CliResult<T> = Result<T, CliError>;

impl CliError {
    pub fn user(message: impl fmt::Display) -> CliError {
        CliError::User(message.to_string())
    }

    /// True when stdout was closed under us (a pipe into `head`, say).
    pub fn is_broken_pipe(&self) -> bool {
        match self {
            CliError::Internal(e) => e
                .downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe),
            _ => false,
        }
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::User(_) => 2,
            CliError::Internal(_) => 1,
            CliError::Interrupted => 130,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::User(m) => f.write_str(m),
            // `{:#}` prints the whole context chain on one line.
            CliError::Internal(e) => write!(f, "{e:#}"),
            CliError::Interrupted => f.write_str("interrupted (checkpoint written)"),
        }
    }
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> CliError {
        CliError::Internal(e)
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> CliError {
        CliError::Internal(e.into())
    }
}

/// Marks an error as the user's: `result.user_err()?`.
pub trait UserErr<T> {
    fn user_err(self) -> CliResult<T>;
}

impl<T, E: fmt::Display> UserErr<T> for Result<T, E> {
    fn user_err(self) -> CliResult<T> {
        self.map_err(CliError::user)
    }
}
