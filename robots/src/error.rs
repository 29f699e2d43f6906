//! The library's error type: what went wrong, and whose it is to fix.
//!
//! [`Error::User`] is the user's (a bad file, flag or value; the message names the file and
//! field), [`Error::Interrupted`] means a run stopped on request after writing its
//! checkpoint, anything else is [`Error::Internal`]. The `evojit` binary maps these to exit
//! codes; the library never exits or prints.

use std::fmt;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a malformed file, an unknown name, an out-of-range value.
    #[error("{0}")]
    User(String),
    /// A failure that is not the user's doing (I/O on our own output, a bug).
    #[error("{0:#}")]
    Internal(anyhow::Error),
    /// An experiment stopped by its interrupt flag after writing its checkpoint.
    #[error("interrupted (checkpoint written)")]
    Interrupted,
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn user(message: impl fmt::Display) -> Error {
        Error::User(message.to_string())
    }

    /// True when stdout was closed under us (a pipe into `head`, say).
    pub fn is_broken_pipe(&self) -> bool {
        match self {
            Error::Internal(e) => e
                .downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe),
            _ => false,
        }
    }
}

impl From<anyhow::Error> for Error {
    fn from(e: anyhow::Error) -> Error {
        Error::Internal(e)
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Error {
        Error::Internal(e.into())
    }
}

impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Error {
        Error::Internal(e.into())
    }
}

impl From<evojit_engine::regress::RegressError> for Error {
    fn from(e: evojit_engine::regress::RegressError) -> Error {
        match e {
            evojit_engine::regress::RegressError::Input(m) => Error::User(m),
            other => Error::Internal(anyhow::anyhow!("{other}")),
        }
    }
}

/// Marks an error as the user's: `result.user_err()?`.
pub trait UserErr<T> {
    fn user_err(self) -> Result<T>;
}

impl<T, E: fmt::Display> UserErr<T> for std::result::Result<T, E> {
    fn user_err(self) -> Result<T> {
        self.map_err(Error::user)
    }
}
