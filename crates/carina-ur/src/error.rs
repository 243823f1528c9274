//! The error type of `carina-ur`.

use std::path::PathBuf;

/// Errors of the UR backend: protocol, connection, controller state, configuration, captures.
#[derive(Debug, thiserror::Error)]
pub enum UrError {
    /// A socket operation failed (connect, read, write); `what` says which endpoint and step.
    #[error("{what}: {source}")]
    Io {
        /// Endpoint and step (`rtde 127.0.0.1:30004: read header`).
        what: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// No answer within the deadline.
    #[error("timeout: {0}")]
    Timeout(String),
    /// A packet or reply that breaks the protocol (short, oversized, unknown type, bad field).
    #[error("protocol: {0}")]
    Protocol(String),
    /// The controller refused a request (recipe field `NOT_FOUND`/`IN_USE`, version, play).
    #[error("controller refused: {0}")]
    Refused(String),
    /// The robot is not in a state that allows the request, or faulted while executing.
    #[error("robot fault: {0}")]
    Fault(String),
    /// A configuration file is malformed; names the file and the field.
    #[error("{path}: field `{field}`: {message}")]
    Config {
        /// The file.
        path: PathBuf,
        /// Dotted field path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A capture file is missing or malformed; names the file and the element.
    #[error("{path}: {message}")]
    Capture {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A core-type error (point-cloud reader, intrinsics).
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
    /// A guard or hal error.
    #[error(transparent)]
    Hal(#[from] carina_hal::HalError),
}

/// Result alias of `carina-ur`.
pub type Result<T> = std::result::Result<T, UrError>;

impl UrError {
    /// Wraps an I/O error, turning read/write timeouts into [`UrError::Timeout`].
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        let what = what.into();
        match source.kind() {
            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut => {
                UrError::Timeout(format!("{what}: no data within the read timeout"))
            }
            _ => UrError::Io { what, source },
        }
    }
}

impl From<UrError> for carina_hal::HalError {
    fn from(e: UrError) -> Self {
        use carina_hal::HalError;
        match e {
            UrError::Timeout(m) => HalError::Timeout(m),
            UrError::Fault(m) => HalError::Fault(m),
            UrError::Hal(h) => h,
            other => HalError::Backend(other.to_string()),
        }
    }
}
