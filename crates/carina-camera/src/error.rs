//! The error type of `carina-camera`.

use std::path::PathBuf;

/// Errors raised by the synthetic camera and the dataset generator.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// An error from the shared core types or file I/O helpers.
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
    /// An error loading the UR5 or camera-mount URDF or solving kinematics.
    #[error(transparent)]
    Kinematics(#[from] carina_kinematics::KinematicsError),
    /// An error building or editing the tissue model.
    #[error(transparent)]
    Tissue(#[from] carina_tissue::TissueError),
    /// A configuration value is out of range; `field` names it.
    #[error(transparent)]
    Invalid(#[from] carina_core::error::Invalid),
    /// A file or folder could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// Result alias of `carina-camera`.
pub type Result<T> = std::result::Result<T, CameraError>;

impl CameraError {
    /// Wraps an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

carina_core::impl_invalid!(CameraError);
