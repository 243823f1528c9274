//! The error type of `carina-sim`.

use std::path::PathBuf;

/// Errors building or running the simulated cell.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A scene value the simulator cannot use; names the scene file and the field.
    #[error("{path}: field `{field}`: {message}")]
    Scene {
        /// The scene file.
        path: PathBuf,
        /// Dotted field name.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A URDF file the simulator cannot use; names the file and the element.
    #[error("{path}: {element}: {message}")]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// The offending element (`link`, `joint` name, …).
        element: String,
        /// What is wrong.
        message: String,
    },
    /// Kinematics (URDF chain, IK) failed.
    #[error(transparent)]
    Kinematics(#[from] carina_kinematics::KinematicsError),
    /// The tissue model failed.
    #[error(transparent)]
    Tissue(#[from] carina_tissue::TissueError),
    /// A core type (scene, trajectory) was invalid.
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
    /// The physics world is in a state the simulator does not expect.
    #[error("physics: {0}")]
    Physics(String),
}

/// Result alias of `carina-sim`.
pub type Result<T> = std::result::Result<T, SimError>;

impl From<SimError> for carina_hal::HalError {
    fn from(e: SimError) -> Self {
        carina_hal::HalError::Backend(e.to_string())
    }
}
