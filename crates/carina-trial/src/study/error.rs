//! Study errors.

use std::path::PathBuf;
use thiserror::Error;

/// What can stop a study (a failing trial does not: it becomes a row that says so).
#[derive(Debug, Error)]
pub enum StudyError {
    /// The template scene or a given scene could not be loaded, or a trial could not start.
    #[error(transparent)]
    Trial(#[from] crate::TrialError),
    /// A scene or the study's manifest could not be read or written.
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A study file is not what a study writes (a bad CSV line, a broken `study.json`).
    #[error("{}: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line where there is one.
        message: String,
    },
    /// The request cannot be run as asked (a bad `--shard`, shards of different studies).
    #[error("{0}")]
    Invalid(String),
}

impl StudyError {
    /// An IO error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }

    /// A format error in `path`.
    pub fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Self::Format {
            path: path.into(),
            message: message.into(),
        }
    }
}

/// Result of a study call.
pub type Result<T> = std::result::Result<T, StudyError>;
