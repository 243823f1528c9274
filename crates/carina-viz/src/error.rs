//! The crate's error type.

use std::path::PathBuf;

/// What can go wrong while recording.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The rerun recording stream could not be created (file sink, gRPC address).
    #[error("cannot start the rerun recording ({target}): {message}")]
    Start {
        /// The file or address the recording was meant to go to.
        target: String,
        /// The SDK's message.
        message: String,
    },
    /// The recording file's folder does not exist or cannot be created.
    #[error("cannot create the folder for the recording {path}: {source}")]
    Folder {
        /// The recording's path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An archetype could not be serialized or logged.
    #[error("cannot log {entity}: {message}")]
    Log {
        /// The entity path.
        entity: String,
        /// The SDK's message.
        message: String,
    },
    /// Encoding an image (JPEG colour, PNG depth) failed.
    #[error("cannot encode the {what} image: {message}")]
    Encode {
        /// Which image.
        what: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// A buffer does not match the size it claims.
    #[error("{what}: expected {expected} values, got {actual}")]
    SizeMismatch {
        /// Which buffer.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        actual: usize,
    },
    /// A robot description could not be read for drawing.
    #[error("cannot draw the robot of {path}: {message}")]
    Robot {
        /// The URDF.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Flushing the recording to its sink failed (file write, unreachable viewer).
    #[error("cannot flush the rerun recording: {0}")]
    Flush(String),
}

/// Result with [`VizError`].
pub type Result<T> = std::result::Result<T, VizError>;
