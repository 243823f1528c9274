//! Where the tool check holds the electrode: over the tumor, clear of the tissue, at the
//! cutting orientation, and the motions there and back.

use super::ToolModel;
use crate::cycle::{CellModel, transit};
use crate::tool::trachea_from_tool_rotation;
use crate::{PlannedPath, PlannerError, Result, TRANSIT_VELOCITY_SCALE};
use carina_core::Trajectory;
use nalgebra::{Isometry3, Point3, Translation3};

/// Least distance between the hovering tool and any tissue point seen (m; the issue's
/// 5 mm).
pub const TOOL_CHECK_MIN_CLEARANCE_M: f64 = 0.005;
/// Height of the hovering tip over the highest tissue seen under it (m): the least clearance
/// plus the largest tip error the check is there to catch (5 mm), so that a tip that far off
/// still stays clear.
pub const TOOL_CHECK_HOVER_M: f64 = 0.010;
/// Half width of the patch under the tip whose highest point sets the hover height (m).
const UNDER_TIP_M: f64 = 0.010;

/// The hover tip (trachea frame) over `(cx, cy)`: [`TOOL_CHECK_HOVER_M`] over the highest
/// tissue point within [`UNDER_TIP_M`] of it (and over the tumor's top), raised further while
/// the tool model at the cutting orientation comes closer than [`TOOL_CHECK_MIN_CLEARANCE_M`]
/// to a tissue point. `extent` is the extent of `tumor_in_trachea`.
pub fn hover_tip_in_trachea(
    (cx, cy): (f64, f64),
    extent: &crate::TumorExtent,
    tumor_in_trachea: &[Point3<f64>],
    tissue_in_trachea: &[Point3<f64>],
    model: &ToolModel,
    pitch_rad: f64,
) -> Result<Point3<f64>> {
    let top = tissue_in_trachea
        .iter()
        .chain(tumor_in_trachea)
        .filter(|p| (p.x - cx).abs() <= UNDER_TIP_M && (p.y - cy).abs() <= UNDER_TIP_M)
        .map(|p| p.z)
        .fold(extent.z_max_m, f64::max);
    let rot = trachea_from_tool_rotation(pitch_rad);
    let mut tip = Point3::new(cx, cy, top + TOOL_CHECK_HOVER_M);
    for _ in 0..20 {
        let trachea_from_tcp = Isometry3::from_parts(Translation3::from(tip.coords), rot);
        let clearance = tissue_in_trachea
            .iter()
            .chain(tumor_in_trachea)
            .map(|p| model.sdf_m(&trachea_from_tcp.inverse_transform_point(p)))
            .fold(f64::INFINITY, f64::min);
        if clearance >= TOOL_CHECK_MIN_CLEARANCE_M {
            return Ok(tip);
        }
        tip.z += TOOL_CHECK_MIN_CLEARANCE_M - clearance + 1e-4;
    }
    Err(PlannerError::invalid(
        "hover_tip_in_trachea",
        "tissue points",
        "no hover height keeps the tool clear of the tissue",
    ))
}

/// The two motions of a tool check: home → the tip at `tip_in_trachea` at the cutting
/// orientation, and back (joint-space transits checked against the standing camera arm, as
/// the cycle's; the hovering tool kept [`TOOL_CHECK_MIN_CLEARANCE_M`] from the gripper, as
/// from the tissue).
pub fn plan_tool_check(
    cell: &CellModel<'_>,
    tip_in_trachea: &Point3<f64>,
    pitch_rad: f64,
) -> Result<(Trajectory, Trajectory)> {
    let rot = trachea_from_tool_rotation(pitch_rad);
    let hold = PlannedPath {
        index: 0,
        x_m: tip_in_trachea.x,
        pass_x_m: Vec::new(),
        points_in_trachea: vec![*tip_in_trachea],
    };
    if let Some(c) = crate::first_collision(
        &hold,
        pitch_rad,
        cell.tool_solids,
        cell.obstacles_in_trachea,
        TOOL_CHECK_MIN_CLEARANCE_M,
    ) {
        return Err(PlannerError::Collision {
            index: 0,
            tool: c.tool,
            obstacle: c.obstacle,
            tip_m: [tip_in_trachea.x, tip_in_trachea.y, tip_in_trachea.z],
            distance_m: c.distance_m,
            margin_m: TOOL_CHECK_MIN_CLEARANCE_M,
        });
    }
    let q = cell
        .arm
        .ik_nearest(&cell.base_from_tcp(tip_in_trachea, &rot), &cell.home_q_rad)
        .map_err(|e| PlannerError::motion("tool check (hover pose unreachable)", e))?;
    let mut limits = cell.arm.limits().clone();
    for v in &mut limits.max_velocity_rad_per_s {
        *v *= TRANSIT_VELOCITY_SCALE;
    }
    let to = transit(cell, 0, "to the tool check", &cell.home_q_rad, &q, &limits)?;
    let back = transit(
        cell,
        0,
        "back from the tool check",
        &q,
        &cell.home_q_rad,
        &limits,
    )?;
    Ok((to, back))
}
