//! Cut paths over the surface, the self-supervision RMSE and the review form of a path.

use crate::tool::trachea_from_tool_rotation;
use crate::{CutSchedule, PlannerError, Result};
use carina_core::{CutPath, Frame, Pose};
use carina_surface::FittedSurface;
use nalgebra::{Isometry3, Point3, Translation3};
use serde::{Deserialize, Serialize};

/// Spacing of the path polyline across the airway (m).
pub const PATH_STEP_M: f64 = 0.001;

/// One cut path: electrode-tip positions in the trachea frame, left (−y) to right (+y).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedPath {
    /// Index of the cut in its [`CutSchedule`].
    pub index: usize,
    /// Position along the airway (m).
    pub x_m: f64,
    /// Tip positions, left to right (trachea frame, m).
    pub points_in_trachea: Vec<Point3<f64>>,
}

/// Path `index` of `schedule` at `z = surface(x, y) + offset_m`, sampled across y at most
/// [`PATH_STEP_M`] apart (both ends included).
pub fn plan_path(
    surface: &FittedSurface,
    schedule: &CutSchedule,
    index: usize,
    offset_m: f64,
) -> Result<PlannedPath> {
    plan_path_on(&|x, y| Some(surface.eval(x, y)), schedule, index, offset_m)
}

/// [`plan_path`] on any height field `surface_z(x, y)` (e.g. the simulator's ground-truth
/// trachea); `None` or a non-finite height under a sample is an error.
pub fn plan_path_on(
    surface_z: &dyn Fn(f64, f64) -> Option<f64>,
    schedule: &CutSchedule,
    index: usize,
    offset_m: f64,
) -> Result<PlannedPath> {
    const CTX: &str = "plan_path";
    let x_m = *schedule.x_m.get(index).ok_or_else(|| {
        PlannerError::invalid(
            CTX,
            "index",
            format!("{index} but the schedule has {} cuts", schedule.x_m.len()),
        )
    })?;
    if !offset_m.is_finite() {
        return Err(PlannerError::invalid(CTX, "offset_m", "must be finite"));
    }
    let (y0, y1) = (schedule.y_min_m, schedule.y_max_m);
    if !(y0.is_finite() && y1.is_finite() && y1 > y0 && x_m.is_finite()) {
        return Err(PlannerError::invalid(
            CTX,
            "schedule",
            format!("needs finite x and y_min < y_max, got x = {x_m}, y in [{y0}, {y1}]"),
        ));
    }
    let steps = ((y1 - y0) / PATH_STEP_M).ceil().max(1.0) as usize;
    let mut points = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let y = y0 + (y1 - y0) * k as f64 / steps as f64;
        let z = surface_z(x_m, y)
            .filter(|z| z.is_finite())
            .ok_or(PlannerError::NoSurface { x_m, y_m: y })?;
        points.push(Point3::new(x_m, y, z + offset_m));
    }
    Ok(PlannedPath {
        index,
        x_m,
        points_in_trachea: points,
    })
}

/// The point of `path` at `y` by linear interpolation between its neighbouring samples
/// (`path` strictly increasing in y, `y` inside its range).
fn at_y(path: &[Point3<f64>], y: f64) -> Option<Point3<f64>> {
    let k = path.partition_point(|p| p.y < y);
    if k == 0 {
        return (path.first()?.y == y).then(|| path[0]);
    }
    let (a, b) = (path[k - 1], *path.get(k)?);
    let t = (y - a.y) / (b.y - a.y);
    Some(a + (b - a) * t)
}

fn increasing_in_y(p: &PlannedPath) -> bool {
    p.points_in_trachea.windows(2).all(|w| w[1].y > w[0].y)
        && p.points_in_trachea
            .iter()
            .all(|q| q.iter().all(|c| c.is_finite()))
}

/// The self-supervision RMSE (m) between a path as predicted last cycle and as planned now:
/// at each sample of `planned` inside the common y range, the 3-D distance to `predicted`
/// interpolated at the same y; the RMSE of those distances.
///
/// Errors when a path is not strictly increasing in y (or not finite), or when fewer than two
/// samples of `planned` fall into the common y range.
pub fn path_rmse_m(predicted: &PlannedPath, planned: &PlannedPath) -> Result<f64> {
    for (name, p) in [("predicted", predicted), ("planned", planned)] {
        if !increasing_in_y(p) {
            return Err(PlannerError::invalid(
                "path_rmse_m",
                name,
                format!(
                    "path {} must be finite and strictly increasing in y",
                    p.index
                ),
            ));
        }
    }
    let range = |p: &PlannedPath| {
        let v = &p.points_in_trachea;
        v.first().zip(v.last()).map(|(a, b)| (a.y, b.y))
    };
    let no_overlap = |message: String| PlannerError::NoOverlap {
        predicted: predicted.index,
        planned: planned.index,
        message,
    };
    let (Some((a0, a1)), Some((b0, b1))) = (range(predicted), range(planned)) else {
        return Err(no_overlap("a path is empty".into()));
    };
    let (lo, hi) = (a0.max(b0), a1.min(b1));
    let (mut sum, mut n) = (0.0, 0usize);
    for q in planned
        .points_in_trachea
        .iter()
        .filter(|q| q.y >= lo && q.y <= hi)
    {
        if let Some(p) = at_y(&predicted.points_in_trachea, q.y) {
            sum += (q - p).norm_squared();
            n += 1;
        }
    }
    if n < 2 {
        return Err(no_overlap(format!(
            "y in [{a0:.4}, {a1:.4}] m vs [{b0:.4}, {b1:.4}] m ({n} common samples)"
        )));
    }
    Ok((sum / n as f64).sqrt())
}

/// The path as a [`CutPath`] in the world frame: tool poses with the pitch of
/// [`trachea_from_tool_rotation`], for review and logging.
pub fn to_cut_path(
    path: &PlannedPath,
    world_from_trachea: &Pose,
    pitch_rad: f64,
    speed_m_per_s: f64,
    power_w: f64,
) -> CutPath {
    let rot = trachea_from_tool_rotation(pitch_rad);
    CutPath {
        frame: Frame::World,
        frame_from_tip: path
            .points_in_trachea
            .iter()
            .map(|p| world_from_trachea * Isometry3::from_parts(Translation3::from(p.coords), rot))
            .collect(),
        speed_m_per_s,
        power_w,
    }
}
