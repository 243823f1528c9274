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
    /// A planned cut breaks the clearance rule: its kerf comes closer to the fitted wall than
    /// the offset.
    #[error(
        "cut {index}: the kerf comes {clearance_mm:.2} mm from the fitted wall at (x, y) = ({x_mm:.1}, {y_mm:.1}) mm; the plan keeps at least {required_mm:.2} mm",
        clearance_mm = clearance_m * 1e3, x_mm = x_m * 1e3, y_mm = y_m * 1e3, required_mm = required_m * 1e3
    )]
    Clearance {
        /// Cycle (cut) index.
        index: usize,
        /// x of the closest sample (m).
        x_m: f64,
        /// y of the closest sample (m).
        y_m: f64,
        /// Kerf clearance there (m).
        clearance_m: f64,
        /// The offset the plan must keep (m).
        required_m: f64,
    },
    /// A planned cut would bring the tool into the cell's geometry.
    #[error(
        "cut {index}: the tool's `{tool}` would come within {distance_mm:.2} mm of `{obstacle}` at the tip ({x_mm:.1}, {y_mm:.1}, {z_mm:.1}) mm (trachea frame); the plan keeps {margin_mm:.2} mm",
        distance_mm = distance_m * 1e3, x_mm = tip_m[0] * 1e3, y_mm = tip_m[1] * 1e3, z_mm = tip_m[2] * 1e3, margin_mm = margin_m * 1e3
    )]
    Collision {
        /// Cycle (cut) index.
        index: usize,
        /// The tool solid.
        tool: String,
        /// The obstacle.
        obstacle: String,
        /// Where the tip was (trachea frame, m).
        tip_m: [f64; 3],
        /// Their separation (m).
        distance_m: f64,
        /// The margin the plan keeps (m).
        margin_m: f64,
    },
    /// Every transit tried between home and the cut would bring the arm too close to the
    /// standing geometry (the camera arm).
    #[error(
        "cut {index}: {stage}: no transit clears the standing cell; the route that got furthest first brings {link} within {distance_mm:.1} mm of {obstacle} at t = {time_s:.2} s (keeps {margin_mm:.0} mm)",
        distance_mm = distance_m * 1e3,
        margin_mm = margin_m * 1e3
    )]
    TransitCollision {
        /// Cycle (cut) index.
        index: usize,
        /// Which transit (reach-in or return home).
        stage: String,
        /// The arm's solid.
        link: String,
        /// The obstacle.
        obstacle: String,
        /// Time into the transit (s).
        time_s: f64,
        /// Their separation (m).
        distance_m: f64,
        /// The separation a transit keeps (m).
        margin_m: f64,
    },
    /// The tumor left is no higher than the kerf floor: the cut would remove nothing.
    #[error("cut {index} at x = {x_mm:.1} mm: no tumor above the kerf floor", x_mm = x_m * 1e3)]
    NothingToCut {
        /// Cycle (cut) index.
        index: usize,
        /// Where (m).
        x_m: f64,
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
    /// A URDF could not be read for its collision shapes.
    #[error(transparent)]
    Kinematics(#[from] carina_kinematics::KinematicsError),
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
