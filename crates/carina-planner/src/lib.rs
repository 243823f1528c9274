//! `carina-planner`: cut paths over the fitted trachea surface, the self-supervision RMSE, the
//! motions of one resection cycle, and the tool pitch from demonstrations.
//!
//! The chain, as in the paper (subsection "Electrocautery Pitch Angle and Trajectories"), all in
//! the trachea frame (+x along the airway, +y across, +z up out of the lumen surface), SI units:
//!
//! 1. [`tumor_extent`] of the perceived tumor cloud and [`fit_trachea`] (`poly55`) to the
//!    trachea cloud — the fit fills the hole the tumor leaves;
//! 2. [`cut_schedule`]: `cuts` paths shifted by L/cuts, the first next to the gripper that
//!    holds the tumor's +x end, across the tumor's width plus a margin;
//! 3. [`plan_path`]: path *i* at `z = P(x, y) + offset` (1 mm above the surface), left to right;
//!    next cycle, [`path_rmse_m`] compares path *i* as predicted then with path *i* planned on
//!    the new data (the self-supervision check);
//! 4. [`plan_cycle`]: reach in from home, cut left→right and retrace right→left at the cutting
//!    speed with the tool pitched ([`trachea_from_tool_rotation`]), retract home, via the
//!    UR10e's closed-form IK and Cartesian lines;
//! 5. [`estimate_pitch_rad`]: the pitch (28.3° in the paper) from tool points of a
//!    demonstration, by a line fit in the x–z plane.
//!
//! ```
//! use carina_planner::{cut_schedule, fit_trachea, plan_path, tumor_extent};
//! use carina_core::nalgebra::Point3;
//! // A gently curved floor and a 12 × 8 mm tumor on it.
//! let floor: Vec<Point3<f64>> = (0..41 * 41)
//!     .map(|k| {
//!         let (x, y) = ((k % 41) as f64 * 1e-3 - 0.02, (k / 41) as f64 * 1e-3 - 0.02);
//!         Point3::new(x, y, -0.01 + 2.0 * y * y)
//!     })
//!     .collect();
//! let tumor: Vec<Point3<f64>> = (0..13 * 9)
//!     .map(|k| Point3::new((k % 13) as f64 * 1e-3 - 0.006, (k / 13) as f64 * 1e-3 - 0.004, -0.005))
//!     .collect();
//! let surface = fit_trachea(&floor, "poly55", true)?;
//! let extent = tumor_extent(&tumor)?;
//! let schedule = cut_schedule(&extent, 6, &surface)?;
//! assert!((schedule.x_m[0] - (0.006 - 0.004)).abs() < 1e-9); // next to the jaws
//! let path = plan_path(&surface, &schedule, 0, 0.001)?;
//! let p = path.points_in_trachea[0];
//! assert!((p.z - (-0.01 + 2.0 * p.y * p.y + 0.001)).abs() < 1e-9);
//! # Ok::<(), carina_planner::PlannerError>(())
//! ```

mod cycle;
mod error;
mod extent;
mod fit;
mod lumen;
mod path;
mod schedule;
mod tool;

pub use cycle::{
    APPROACH_HEIGHT_M, APPROACH_SPEED_M_PER_S, CellModel, CycleTrajectories,
    TRANSIT_VELOCITY_SCALE, plan_cycle,
};
pub use error::{PlannerError, Result};
pub use extent::{
    EXTREME_TRIM, MIN_COMPONENT_FRACTION, MIN_TUMOR_POINTS, TumorExtent, Z_MAX_PERCENTILE,
    tumor_extent,
};
pub use fit::{fit_trachea, surface_domain};
pub use lumen::{LUMEN_STRIP_M, lumen_points};
pub use path::{PATH_STEP_M, PlannedPath, path_rmse_m, plan_path, plan_path_on, to_cut_path};
pub use schedule::{CutSchedule, JAW_CLEARANCE_M, MAX_CROSS_SLOPE, SIDE_MARGIN_M, cut_schedule};
pub use tool::{MIN_TOOL_POINTS, estimate_pitch_rad, trachea_from_tool_rotation};
