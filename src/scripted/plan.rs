//! Cut-path planning for the scripted resection: `carina-planner` on the **ground-truth**
//! trachea surface, with the cut positions taken from the scene's nominal tumor (no perception).

use anyhow::{Context, Result};
use carina_core::scene::Scene;
use carina_hal::sequence::CutPlan;
use carina_planner::{CutSchedule, JAW_CLEARANCE_M, SIDE_MARGIN_M, plan_path_on};

pub use carina_planner::{CellModel, PlannedPath};

/// The scripted run's schedule from the scene's tumor parameters: `cuts` paths evenly spaced
/// from [`JAW_CLEARANCE_M`] inside the tumor's +x end (the gripper's jaws hold it) to half a
/// cut spacing inside its −x end, across the tumor's width plus [`SIDE_MARGIN_M`], at most
/// 0.85 of the lumen radius each side.
///
/// This is the scripted command's own, fixed rule (its outcomes are pinned by tests); the
/// perception-driven workflow uses [`carina_planner::cut_schedule`] on the perceived extent.
pub fn scene_schedule(scene: &Scene) -> CutSchedule {
    let t = &scene.tissue;
    let n = scene.planner.cuts as usize;
    let d = t.tumor.diameter_m;
    let half_width = (0.5 * d * (1.0 - t.tumor.eccentricity.powi(2)).sqrt() + SIDE_MARGIN_M)
        .min(0.85 * t.trachea.inner_radius_m);
    let x_max = 0.5 * d - JAW_CLEARANCE_M;
    let x_min = -0.5 * d + 0.5 * d / n as f64;
    let x_m = (0..n)
        .map(|i| {
            if n == 1 {
                x_max
            } else {
                x_max - (x_max - x_min) * i as f64 / (n - 1) as f64
            }
        })
        .collect();
    CutSchedule {
        x_m,
        y_min_m: -half_width,
        y_max_m: half_width,
    }
}

/// Where the cuts go ([`scene_schedule`]), each following `surface_z + offset`.
pub fn plan_paths(
    scene: &Scene,
    surface_z: &dyn Fn(f64, f64) -> Option<f64>,
) -> Result<Vec<PlannedPath>> {
    let schedule = scene_schedule(scene);
    (0..schedule.x_m.len())
        .map(|i| {
            plan_path_on(surface_z, &schedule, i, scene.planner.offset_m)
                .with_context(|| format!("planning cut {i} on the ground-truth surface"))
        })
        .collect()
}

/// One cycle's motions ([`carina_planner::plan_cycle`]) as the hal sequence's [`CutPlan`].
pub fn plan_cycle(
    cell: &CellModel<'_>,
    path: &PlannedPath,
    pitch_rad: f64,
    speed_m_per_s: f64,
    power_w: f64,
) -> Result<CutPlan> {
    let c = carina_planner::plan_cycle(cell, path, pitch_rad, speed_m_per_s)
        .with_context(|| format!("cut at x = {:.1} mm not executable", path.x_m * 1e3))?;
    Ok(CutPlan {
        reach_in: c.reach_in,
        cut: c.cut,
        retract: c.retract,
        power_w,
    })
}
