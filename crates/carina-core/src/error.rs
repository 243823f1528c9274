//! The error type of `carina-core`.

use std::path::PathBuf;

/// Errors raised by core types and the scene loader.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A file could not be read.
    #[error("{path}: cannot read file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A file was read but its content is malformed; `field` names the offending element.
    #[error("{path}: field `{field}`: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Dotted path of the field or element (e.g. `tissue.tumor.diameter_m`).
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A value is out of its valid range; `field` names it.
    #[error("{context}: field `{field}`: {message}")]
    Invalid {
        /// Where the value came from (a file path or a type name).
        context: String,
        /// The offending field.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// Two buffers that must agree in size do not.
    #[error("size mismatch in {what}: expected {expected}, got {actual}")]
    SizeMismatch {
        /// What was being built.
        what: &'static str,
        /// The expected number of elements.
        expected: usize,
        /// The number of elements found.
        actual: usize,
    },
}

/// Result alias of `carina-core`.
pub type Result<T> = std::result::Result<T, CoreError>;

impl CoreError {
    /// Shorthand for an [`CoreError::Invalid`] error.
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
