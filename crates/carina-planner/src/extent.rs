//! The tumor's extent in the trachea frame, robust to stray points.
//!
//! Segmentation leaks and depth noise put isolated points far from the tumor; a bare min/max
//! would follow them, and percentiles alone pull the edge of a round tumor inward (the 2 %
//! quantile of a 20 mm disk sits 1 mm inside its rim). So the points are binned on an (x, y)
//! grid a few point spacings wide, the occupied cells are grouped into 8-connected components,
//! and only the substantial components (at least [`MIN_COMPONENT_FRACTION`] of the largest's
//! points: the bulk, and pieces of it an occluding gripper may have cut off) are kept. Their
//! extreme points, bar the [`EXTREME_TRIM`] outermost on each side (strays right next to the
//! tumor join its component), give the x and y extent; the height is a high percentile, so
//! that a few stray points above the tumor do not raise it.

use crate::{PlannerError, Result};
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// Fewest finite tumor points [`tumor_extent`] accepts.
pub const MIN_TUMOR_POINTS: usize = 20;
/// A connected component is kept when it holds at least this fraction of the largest one's points.
pub const MIN_COMPONENT_FRACTION: f64 = 0.1;
/// Percentile (0..1) of the kept points' z reported as the tumor's top.
pub const Z_MAX_PERCENTILE: f64 = 0.98;
/// The x and y extent ignore this many most extreme kept points on each side (fewer for clouds
/// under 150 points): a stray point right next to the tumor joins its component, and two of
/// them at the same side are rare.
pub const EXTREME_TRIM: usize = 2;
/// Grid cell size in estimated point spacings.
const CELL_SPACINGS: f64 = 3.0;
/// Bounds on the grid cell size (m).
const CELL_MIN_M: f64 = 2e-4;
const CELL_MAX_M: f64 = 3e-3;

/// Tumor extent in the trachea frame (+x along the airway, +y across, +z up), metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TumorExtent {
    /// Smallest x of the tumor (far from the gripper).
    pub x_min_m: f64,
    /// Largest x of the tumor (the gripper holds this end).
    pub x_max_m: f64,
    /// Smallest y.
    pub y_min_m: f64,
    /// Largest y.
    pub y_max_m: f64,
    /// Top of the tumor ([`Z_MAX_PERCENTILE`] of the kept points' z).
    pub z_max_m: f64,
    /// Points the extent was taken from (after dropping non-finite and stray points).
    pub points: usize,
}

impl TumorExtent {
    /// Length along the airway, `x_max − x_min` (the paper's L).
    pub fn length_m(&self) -> f64 {
        self.x_max_m - self.x_min_m
    }

    /// Width across the airway, `y_max − y_min`.
    pub fn width_m(&self) -> f64 {
        self.y_max_m - self.y_min_m
    }
}

/// Linear-interpolated percentile `p` (0..1) of `v` (sorted in place); `v` must not be empty.
pub(crate) fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let pos = p.clamp(0.0, 1.0) * (v.len().saturating_sub(1)) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    let f = pos - lo as f64;
    v[lo] + f * (v[hi] - v[lo])
}

/// The tumor's extent from its cloud in the trachea frame (see the module docs for the method).
/// Non-finite points are skipped; fewer than [`MIN_TUMOR_POINTS`] finite points is an error.
pub fn tumor_extent(tumor_in_trachea: &[Point3<f64>]) -> Result<TumorExtent> {
    let pts: Vec<Point3<f64>> = tumor_in_trachea
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .copied()
        .collect();
    if pts.len() < MIN_TUMOR_POINTS {
        return Err(PlannerError::TooFewPoints {
            what: "tumor cloud".into(),
            points: pts.len(),
            min: MIN_TUMOR_POINTS,
        });
    }
    let cell = cell_size(&pts);
    let kept = substantial_points(&pts, cell);
    let mut ext = TumorExtent {
        x_min_m: 0.0,
        x_max_m: 0.0,
        y_min_m: 0.0,
        y_max_m: 0.0,
        z_max_m: 0.0,
        points: kept.len(),
    };
    if kept.len() < MIN_TUMOR_POINTS {
        return Err(PlannerError::TooFewPoints {
            what: "tumor cloud after dropping stray points".into(),
            points: kept.len(),
            min: MIN_TUMOR_POINTS,
        });
    }
    let n = kept.len();
    let trim = EXTREME_TRIM.min((n - 1) / 50);
    let mut x: Vec<f64> = kept.iter().map(|p| p.x).collect();
    let mut y: Vec<f64> = kept.iter().map(|p| p.y).collect();
    let mut z: Vec<f64> = kept.iter().map(|p| p.z).collect();
    x.sort_by(f64::total_cmp);
    y.sort_by(f64::total_cmp);
    (ext.x_min_m, ext.x_max_m) = (x[trim], x[n - 1 - trim]);
    (ext.y_min_m, ext.y_max_m) = (y[trim], y[n - 1 - trim]);
    ext.z_max_m = percentile(&mut z, Z_MAX_PERCENTILE);
    Ok(ext)
}

/// Grid cell size: a few times the mean point spacing over the bulk's (5–95 %) (x, y) box.
fn cell_size(pts: &[Point3<f64>]) -> f64 {
    let mut xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
    let mut ys: Vec<f64> = pts.iter().map(|p| p.y).collect();
    let dx = percentile(&mut xs, 0.95) - percentile(&mut xs, 0.05);
    let dy = percentile(&mut ys, 0.95) - percentile(&mut ys, 0.05);
    let spacing = (dx.max(0.0) * dy.max(0.0) / pts.len() as f64).sqrt();
    (CELL_SPACINGS * spacing).clamp(CELL_MIN_M, CELL_MAX_M)
}

/// The points of the substantial 8-connected components of the occupied grid cells.
fn substantial_points(pts: &[Point3<f64>], cell: f64) -> Vec<Point3<f64>> {
    let key = |p: &Point3<f64>| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut keyed: Vec<((i64, i64), usize)> =
        pts.iter().enumerate().map(|(i, p)| (key(p), i)).collect();
    keyed.sort_unstable();
    // Occupied cells (sorted) with the range of `keyed` they own.
    let mut cells: Vec<((i64, i64), usize, usize)> = Vec::new();
    for (k, &(c, _)) in keyed.iter().enumerate() {
        match cells.last_mut() {
            Some(last) if last.0 == c => last.2 = k + 1,
            _ => cells.push((c, k, k + 1)),
        }
    }
    // Label the components by flood fill (deterministic: cells in sorted order).
    let mut label = vec![usize::MAX; cells.len()];
    let mut counts: Vec<usize> = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..cells.len() {
        if label[seed] != usize::MAX {
            continue;
        }
        let id = counts.len();
        counts.push(0);
        label[seed] = id;
        stack.push(seed);
        while let Some(c) = stack.pop() {
            let ((cx, cy), a, b) = cells[c];
            counts[id] += b - a;
            for nx in cx - 1..=cx + 1 {
                for ny in cy - 1..=cy + 1 {
                    if let Ok(n) = cells.binary_search_by(|e| e.0.cmp(&(nx, ny)))
                        && label[n] == usize::MAX
                    {
                        label[n] = id;
                        stack.push(n);
                    }
                }
            }
        }
    }
    let largest = counts.iter().copied().max().unwrap_or(0);
    let min_count = (MIN_COMPONENT_FRACTION * largest as f64).ceil() as usize;
    let mut kept = Vec::new();
    for (c, &(_, a, b)) in cells.iter().enumerate() {
        if counts[label[c]] >= min_count {
            kept.extend(keyed[a..b].iter().map(|&(_, i)| pts[i]));
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_interpolates() {
        let mut v = vec![3.0, 1.0, 2.0, 4.0];
        assert_eq!(percentile(&mut v, 0.0), 1.0);
        assert_eq!(percentile(&mut v, 1.0), 4.0);
        assert!((percentile(&mut v, 0.5) - 2.5).abs() < 1e-12);
    }

    #[test]
    fn too_few_points_is_an_error() {
        let pts = vec![Point3::new(0.0, 0.0, 0.0); MIN_TUMOR_POINTS - 1];
        assert!(matches!(
            tumor_extent(&pts),
            Err(PlannerError::TooFewPoints { .. })
        ));
        let mut pts = vec![Point3::new(f64::NAN, 0.0, 0.0); 100];
        pts.push(Point3::origin());
        assert!(tumor_extent(&pts).is_err());
    }
}
