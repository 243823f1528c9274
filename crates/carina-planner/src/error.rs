//! The error type of `carina-planner`.

/// Errors raised while planning cut paths and cycle trajectories.
#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    /// A point cloud has too few usable (finite) points.
    #[error("{what}: {points} usable points, need at least {min}")]
    TooFewPoints {
        /// Which cloud (e.g. `tumor cloud`).
        what: String,
        /// Finite points found.
        points: usize,
        /// Minimum required.
        min: usize,
    },
    /// A caller-supplied value is invalid; `field` names it.
    #[error(transparent)]
    Invalid(#[from] carina_core::error::Invalid),
    /// A cut lies outside the (x, y) domain of the fitted surface.
    #[error(
        "cut {index} at x = {x_m:.4} m lies outside the fitted surface's x domain [{lo_m:.4}, {hi_m:.4}] m"
    )]
    OutsideDomain {
        /// Cut index.
        index: usize,
        /// Its x (m).
        x_m: f64,
        /// Domain lower bound (m).
        lo_m: f64,
        /// Domain upper bound (m).
        hi_m: f64,
    },
    /// The surface has no (finite) height under a path sample.
    #[error("no trachea surface under ({x_m:.4}, {y_m:.4}) m")]
    NoSurface {
        /// x of the sample (m).
        x_m: f64,
        /// y of the sample (m).
        y_m: f64,
    },
    /// Two paths compared by [`crate::path_rmse_m`] share no common y range.
    #[error("paths {predicted} (predicted) and {planned} (planned) do not overlap in y: {message}")]
    NoOverlap {
        /// Index of the predicted path.
        predicted: usize,
        /// Index of the planned path.
        planned: usize,
        /// The two y ranges.
        message: String,
    },
    /// A motion of the cycle cannot be planned (IK or trajectory limits).
    #[error("{stage}: {source}")]
    Motion {
        /// Which motion (e.g. `cut at x = 6.0 mm`).
        stage: String,
        /// The kinematics error (boxed: it is large).
        source: Box<carina_kinematics::KinematicsError>,
    },
    /// The surface fit failed.
    #[error(transparent)]
    Surface(#[from] carina_surface::SurfaceError),
    /// A shared core type rejected a value.
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
}

/// Result alias of `carina-planner`.
pub type Result<T> = std::result::Result<T, PlannerError>;

impl PlannerError {
    /// Wraps a kinematics error with the motion it belongs to.
    pub fn motion(stage: impl Into<String>, source: carina_kinematics::KinematicsError) -> Self {
        Self::Motion {
            stage: stage.into(),
            source: Box::new(source),
        }
    }
}

carina_core::impl_invalid!(PlannerError);
