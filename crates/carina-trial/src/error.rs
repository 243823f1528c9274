//! Trial errors.

use std::path::PathBuf;
use thiserror::Error;

/// What can stop a trial from starting, or from writing its results.
#[derive(Debug, Error)]
pub enum TrialError {
    /// A scene or capture file is invalid.
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
    /// The simulated cell could not be built.
    #[error(transparent)]
    Sim(#[from] carina_sim::SimError),
    /// The real cell could not be configured or connected.
    #[error(transparent)]
    Ur(#[from] carina_ur::UrError),
    /// A backend call outside the workflow failed.
    #[error(transparent)]
    Hal(#[from] carina_hal::HalError),
    /// A robot description could not be loaded.
    #[error(transparent)]
    Kinematics(#[from] carina_kinematics::KinematicsError),
    /// The perception model could not be loaded.
    #[error(transparent)]
    Perception(#[from] carina_perception::PerceptionError),
    /// The workflow refused its configuration, or a result file could not be written.
    #[error(transparent)]
    Workflow(#[from] carina_workflow::WorkflowError),
    /// The planner could not load the cell geometry it checks cuts against.
    #[error(transparent)]
    Planner(#[from] carina_planner::PlannerError),
    /// The browser console could not start or keep its record.
    #[error(transparent)]
    Console(#[from] carina_console::ConsoleError),
    /// A folder could not be created.
    #[error("{}: {source}", path.display())]
    Io {
        /// The folder or file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The request cannot be run as asked (a missing section, a refused option).
    #[error("{0}")]
    Refused(String),
}

/// Result of a trial call.
pub type Result<T> = std::result::Result<T, TrialError>;
