//! The error type of `carina-tissue`.

use std::path::PathBuf;

/// Errors raised by the tissue model.
#[derive(Debug, thiserror::Error)]
pub enum TissueError {
    /// A scene or configuration value is out of range (the core validator's message).
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
    /// An argument is out of its valid range; `field` names it.
    #[error("{context}: field `{field}`: {message}")]
    Invalid {
        /// Where the value came from (a function or type name).
        context: String,
        /// The offending field or argument.
        field: String,
        /// What is wrong with it.
        message: String,
    },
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

impl TissueError {
    /// Shorthand for an [`TissueError::Invalid`] error.
    pub fn invalid(
        context: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            context: context.into(),
            field: field.into(),
            message: message.into(),
        }
    }
}
