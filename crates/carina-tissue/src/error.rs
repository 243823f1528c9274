//! The error type of `carina-tissue`.

use std::path::PathBuf;

/// Errors raised by the tissue model.
#[derive(Debug, thiserror::Error)]
pub enum TissueError {
    /// A scene or configuration value is out of range (the core validator's message).
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
    /// An argument is out of its valid range; `field` names it.
    #[error(transparent)]
    Invalid(#[from] carina_core::error::Invalid),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A saved tissue state is malformed.
    #[error("{path}: not a valid tissue state: {message}")]
    Format {
        /// The file (or `<bytes>`).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Result alias of `carina-tissue`.
pub type Result<T> = std::result::Result<T, TissueError>;

carina_core::impl_invalid!(TissueError);
