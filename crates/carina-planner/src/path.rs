//! Cut paths over the surface, the self-supervision RMSE and the review form of a path.

use crate::tool::trachea_from_tool_rotation;
use crate::{PlannerError, Result};
use carina_core::{CutPath, Frame, Pose};
use nalgebra::{Isometry3, Point3, Translation3};
use serde::{Deserialize, Serialize};

/// One cut path: electrode-tip positions in the trachea frame, left (−y) to right (+y).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedPath {
    /// Index of the cut in its [`CutSchedule`].
    pub index: usize,
    /// Position along the airway of the first pass (m).
    pub x_m: f64,
    /// Positions along the airway of every pass, in cutting order (m).
    #[serde(default)]
    pub pass_x_m: Vec<f64>,
    /// Tip positions in cutting order (trachea frame, m): one pass left to right, or the
    /// passes of a cycle joined end to end ([`crate::plan_band`]).
    pub points_in_trachea: Vec<Point3<f64>>,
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
