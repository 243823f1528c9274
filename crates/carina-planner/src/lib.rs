//! `carina-planner`: cut paths over the fitted trachea surface, the self-supervision RMSE, the
//! motions of one resection cycle, and the tool pitch from demonstrations.
//!
//! The chain, as in the paper (subsection "Electrocautery Pitch Angle and Trajectories"), all in
//! the trachea frame (+x along the airway, +y across, +z up out of the lumen surface), SI units:
//!
//! 1. [`tumor_extent`] of the perceived tumor cloud and [`fit_trachea`] (`poly55`) to the
//!    trachea cloud — the fit fills the hole the tumor leaves;
//! 2. [`cycle_schedule`]: the passes of this cycle, re-planned every cycle from the tumor as
//!    it is re-imaged: from the last pass already cut (the first one [`JAW_CLEARANCE_M`] inside
//!    the gripper-side end) toward the tumor's −x end, [`pass_spacing_m`] apart (from the kerf
//!    radius and the allowed scallop), this cycle's share of the passes left;
//! 3. [`plan_band`]: every pass with its tip `offset + r_k` out along the fitted surface's
//!    normal, so the kerf floor keeps the offset from the wall, joined end to end and checked
//!    whole ([`check_clearance`]); the next cycle's first pass is predicted now and compared
//!    with the same pass planned on the next snapshot ([`path_rmse_m`], the self-supervision
//!    check);
//! 4. [`plan_cycle`]: reach in from home, cut along the joined passes at the cutting speed
//!    with the tool pitched ([`trachea_from_tool_rotation`]), retract home, via the
//!    UR10e's closed-form IK and Cartesian lines;
//! 5. [`estimate_pitch_rad`]: the pitch (28.3° in the paper) from tool points of a
//!    demonstration, by a line fit in the x–z plane.
//!
//! ```
//! use carina_planner::{
//!     CutTool, FitTrust, cycle_schedule, fit_trachea, pass_spacing_m, plan_band, tumor_extent,
//! };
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
//! let tool = CutTool { kerf_radius_m: 0.00095, active_length_m: 0.005, pitch_rad: 0.494 };
//! let spacing = pass_spacing_m(tool.kerf_radius_m, 1e-4)?;
//! let schedule = cycle_schedule(&extent, None, None, 6, spacing)?.expect("tumor to cut");
//! assert!((schedule.x_m[0] - (0.006 - 0.004)).abs() < 1e-9); // next to the jaws
//! let trust = FitTrust::new(&surface, &floor);
//! let cut = plan_band(&surface, &trust, &schedule, 0.001, &tool, 0)?;
//! assert_eq!(cut.pass_x_m, schedule.x_m);
//! # Ok::<(), carina_planner::PlannerError>(())
//! ```

mod band;
mod collision;
mod cycle;
mod error;
mod extent;
mod fit;
mod kerf_check;
mod lumen;
mod path;
mod reach;
mod tool;
mod tool_check;

pub use band::{
    CutSchedule, CutTool, FIT_TRUST_SHARE, FitTrust, JAW_CLEARANCE_M, PASS_STEP_M, SIDE_MARGIN_M,
    check_clearance, cycle_schedule, pass_spacing_m, plan_band, plan_pass, surface_distance_m,
    tip_over,
};
pub use collision::{Collision, MeshLookup, Solid, first_collision, tool_solids, urdf_solids};
pub use cycle::{
    APPROACH_DISTANCE_M, APPROACH_SPEED_M_PER_S, CellModel, CycleTrajectories,
    TRANSIT_VELOCITY_SCALE, plan_cycle,
};
pub use error::{PlannerError, Result};
pub use extent::{
    EXTREME_TRIM, MIN_COMPONENT_FRACTION, MIN_TUMOR_POINTS, TumorExtent, Z_MAX_PERCENTILE,
    tumor_extent,
};
pub use fit::{fit_trachea, surface_domain};
pub use kerf_check::{ExecutedCut, KERF_WINDOW_M, KerfCheck, MIN_KERF_POINTS, points_over_path};
pub use lumen::{LUMEN_STRIP_M, lumen_points};
pub use path::{PlannedPath, path_rmse_m, to_cut_path};
pub use reach::{
    ArmCollision, ArmSolids, CHECK_STEP_RAD, TRANSIT_CLEARANCE_M, first_arm_collision,
    standing_arm_solids,
};
pub use tool::{MIN_TOOL_POINTS, estimate_pitch_rad, trachea_from_tool_rotation};
pub use tool_check::{
    MIN_TIP_POINTS, TOOL_CHECK_HOVER_M, TOOL_CHECK_MIN_CLEARANCE_M, TipEstimate, TipView,
    ToolModel, estimate_tip_offset, hover_tip_in_trachea, plan_tool_check,
};
