//! Workflow errors.

use thiserror::Error;

/// What can stop the procedure before it starts, or a stage within it.
#[derive(Debug, Error)]
pub enum WorkflowError {
    /// A procedure parameter is out of range.
    #[error("procedure config: `{field}` {message}")]
    Config {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A backend call failed (the cautery was switched off and the arm stopped).
    #[error(transparent)]
    Hal(#[from] carina_hal::HalError),
    /// Detection or segmentation failed.
    #[error(transparent)]
    Perception(#[from] carina_perception::PerceptionError),
    /// Fitting or planning failed.
    #[error(transparent)]
    Planner(#[from] carina_planner::PlannerError),
    /// A run's output file could not be written.
    #[error("{}: {message}", path.display())]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// Result of a workflow stage.
pub type Result<T> = std::result::Result<T, WorkflowError>;
