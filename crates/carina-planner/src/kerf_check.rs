//! Self-supervision that can see execution: the cut a cycle made, re-imaged on the next
//! snapshot, against the cut it planned.
//!
//! The planned cut removes the union of tubes of radius `r_k` (the kerf) around the tip path,
//! so the tissue it leaves — kerf floors and the scallop ridges between passes alike — lies at
//! exactly `r_k` from the nearest point of the path. For a re-imaged point under the path, the
//! *residual* is its distance to the path minus `r_k`: positive where the cut went deeper than
//! planned (toward the wall), negative where it left tissue the plan removes. The comparison is
//! made in the frame the camera sees, so whatever shifts the executed cut from the plan — a
//! hand-eye or arm-to-arm calibration error, a bent electrode, the correction missing — shows
//! as a residual; the plan compared with itself (the prediction RMSE) cannot see any of these.
//!
//! Both snapshots are read whole, not through the segmentation: the kerf floor is charred (or
//! bare wall), which the masks of trachea and tumor leave out, and under the path every valid
//! depth is tissue; the tool and the lifted flap lie above the path and are left out by that.
//!
//! Only tissue the plan actually cut counts: a stretch of the path is *engaged* when the
//! snapshot it was planned on showed tissue at or above the tip over that stretch. Where the
//! tip passed above the tissue nothing was cut, and the surface seen there later (below the
//! kerf floor) says nothing about the execution.
//!
//! The depth error it measures is the component along the kerf floor's normal; a shift along
//! a pass (in y) or of a band whose kerfs overlap into a flat floor (in x) leaves the floor's
//! shape the same and is seen only at its edges.

use crate::path::PlannedPath;
use carina_core::{Pose, RgbdFrame};
use nalgebra::{Point2, Point3};

/// Points below a path are compared up to this far beyond the kerf surface (m): twice the
/// paper's 1 mm clearance — a cut that much deeper than planned has gone through the margin
/// and is a perforation, reported as such by the trial; a point farther down is not kerf.
pub const KERF_WINDOW_M: f64 = 0.002;

/// Engagement looks for tissue up to this far above the path (m): well above any tumor the
/// clearance rule lets the tip cut under (the paper's tumors stand under 15 mm).
const ABOVE_PATH_M: f64 = 0.02;

/// Fewer re-imaged kerf points than this and the cut is not judged (a patch of kerf about a
/// millimetre square at the camera's sampling; fewer are noise).
pub const MIN_KERF_POINTS: usize = 30;

/// The cut a cycle executed, as the check needs it: the path and which of its segments cut
/// tissue.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutedCut {
    /// The tip path (trachea frame, m).
    pub points_in_trachea: Vec<Point3<f64>>,
    /// Kerf radius the cut was planned with (m).
    pub kerf_radius_m: f64,
    /// Per path point: the snapshot it was planned on had tissue at or above the tip there.
    pub engaged: Vec<bool>,
}

/// How a re-imaged cut compares with its plan.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct KerfCheck {
    /// Re-imaged points compared.
    pub points: usize,
    /// RMS residual (m).
    pub rmse_m: f64,
    /// Median residual (m; positive: deeper than planned, toward the wall).
    pub median_m: f64,
}

impl ExecutedCut {
    /// The cut `path` makes with kerf radius `kerf_radius_m`, engagement judged on `tissue`
    /// (the trachea and tumor points it was planned on, trachea frame): a path point is
    /// engaged when some tissue point within `r_k` of it across (x, y) lies at or above it.
    pub fn new(path: &PlannedPath, kerf_radius_m: f64, tissue: &[Point3<f64>]) -> Self {
        let pts = &path.points_in_trachea;
        let r2 = kerf_radius_m * kerf_radius_m;
        let (lo, hi) = bounds_xy(pts, kerf_radius_m);
        let near: Vec<&Point3<f64>> = tissue
            .iter()
            .filter(|q| q.x >= lo.x && q.x <= hi.x && q.y >= lo.y && q.y <= hi.y)
            .collect();
        let engaged = pts
            .iter()
            .map(|t| {
                near.iter()
                    .any(|q| q.z >= t.z && (q.x - t.x).powi(2) + (q.y - t.y).powi(2) <= r2)
            })
            .collect();
        Self {
            points_in_trachea: pts.clone(),
            kerf_radius_m,
            engaged,
        }
    }

    /// Points of the path that cut tissue.
    pub fn engaged_points(&self) -> usize {
        self.engaged.iter().filter(|e| **e).count()
    }

    /// Compares the re-imaged tissue (trachea frame) with the kerf surface. A point counts when
    /// its nearest point on the path lies on an engaged segment, it lies below that point and
    /// within `r_k` of it across (x, y), and its residual is under [`KERF_WINDOW_M`]. `None`
    /// when fewer than [`MIN_KERF_POINTS`] count.
    pub fn check(&self, tissue_after: &[Point3<f64>]) -> Option<KerfCheck> {
        let pts = &self.points_in_trachea;
        let r = self.kerf_radius_m;
        if pts.len() < 2 {
            return None;
        }
        let (lo, hi) = bounds_xy(pts, r);
        let mut residuals: Vec<f64> = tissue_after
            .iter()
            .filter(|p| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y)
            .filter_map(|p| {
                let (k, foot) = nearest_on_path(pts, p)?;
                let engaged = self.engaged[k] && self.engaged[k + 1];
                let across = Point2::new(p.x, p.y) - Point2::new(foot.x, foot.y);
                let residual = (p - foot).norm() - r;
                (engaged && p.z < foot.z && across.norm() <= r && residual <= KERF_WINDOW_M)
                    .then_some(residual)
            })
            .collect();
        if residuals.len() < MIN_KERF_POINTS {
            return None;
        }
        let n = residuals.len();
        let rmse_m = (residuals.iter().map(|d| d * d).sum::<f64>() / n as f64).sqrt();
        residuals.sort_by(f64::total_cmp);
        let median_m = if n % 2 == 1 {
            residuals[n / 2]
        } else {
            0.5 * (residuals[n / 2 - 1] + residuals[n / 2])
        };
        Some(KerfCheck {
            points: n,
            rmse_m,
            median_m,
        })
    }
}

/// The valid depth points of `frame` (trachea frame) over the path's (x, y) footprint grown
/// by `r_k`, from [`KERF_WINDOW_M`] below its kerf to [`ABOVE_PATH_M`] above it. Only the
/// pixels that box projects to are read.
pub fn points_over_path(
    frame: &RgbdFrame,
    trachea_from_world: &Pose,
    path: &[Point3<f64>],
    kerf_radius_m: f64,
) -> Vec<Point3<f64>> {
    if path.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = bounds_xy(path, kerf_radius_m);
    let z_lo =
        path.iter().map(|p| p.z).fold(f64::INFINITY, f64::min) - kerf_radius_m - KERF_WINDOW_M;
    let z_hi = path.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max) + ABOVE_PATH_M;
    let intr = &frame.intrinsics;
    let camera_from_trachea = frame.world_from_camera.inverse() * trachea_from_world.inverse();
    let (mut u0, mut v0, mut u1, mut v1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for k in 0..8 {
        let corner = Point3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { z_lo } else { z_hi },
        );
        let Some(px) = intr.project(&(camera_from_trachea * corner)) else {
            // A corner behind the camera: read the whole image.
            (u0, v0, u1, v1) = (
                0.0,
                0.0,
                f64::from(intr.width_px),
                f64::from(intr.height_px),
            );
            break;
        };
        (u0, v0, u1, v1) = (u0.min(px.x), v0.min(px.y), u1.max(px.x), v1.max(px.y));
    }
    let clamp = |x: f64, n: u32| x.floor().clamp(0.0, f64::from(n)) as u32;
    let (u0, u1) = (clamp(u0, intr.width_px), clamp(u1 + 1.0, intr.width_px));
    let (v0, v1) = (clamp(v0, intr.height_px), clamp(v1 + 1.0, intr.height_px));
    let trachea_from_camera = camera_from_trachea.inverse();
    let mut out = Vec::new();
    for v in v0..v1 {
        for u in u0..u1 {
            let Some(d) = frame.depth_at(u, v) else {
                continue;
            };
            let p =
                trachea_from_camera * intr.unproject(&Point2::new(f64::from(u), f64::from(v)), d);
            if p.x >= lo.x
                && p.x <= hi.x
                && p.y >= lo.y
                && p.y <= hi.y
                && p.z >= z_lo
                && p.z <= z_hi
            {
                out.push(p);
            }
        }
    }
    out
}

/// The path's (x, y) bounding box grown by `margin` on every side.
fn bounds_xy(pts: &[Point3<f64>], margin: f64) -> (Point2<f64>, Point2<f64>) {
    let mut lo = Point2::new(f64::INFINITY, f64::INFINITY);
    let mut hi = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in pts {
        lo.x = lo.x.min(p.x - margin);
        lo.y = lo.y.min(p.y - margin);
        hi.x = hi.x.max(p.x + margin);
        hi.y = hi.y.max(p.y + margin);
    }
    (lo, hi)
}

/// The segment of the path nearest to `p` (its first point's index) and the nearest point on
/// it.
fn nearest_on_path(pts: &[Point3<f64>], p: &Point3<f64>) -> Option<(usize, Point3<f64>)> {
    let mut best: Option<(f64, usize, Point3<f64>)> = None;
    for (k, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let ab = b - a;
        let len2 = ab.norm_squared();
        let t = if len2 > 0.0 {
            ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let foot = a + ab * t;
        let d2 = (p - foot).norm_squared();
        if best.is_none_or(|(bd, _, _)| d2 < bd) {
            best = Some((d2, k, foot));
        }
    }
    best.map(|(_, k, f)| (k, f))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const R_K: f64 = 0.001;

    /// Two passes across y at x = 0 and x = 1.2 mm, tip 2 mm above a flat wall at z = 0.
    fn band() -> PlannedPath {
        let mut pts: Vec<Point3<f64>> = (0..=20)
            .map(|i| Point3::new(0.0, -0.005 + i as f64 * 0.0005, 0.002))
            .collect();
        pts.extend(
            (0..=20)
                .rev()
                .map(|i| Point3::new(0.0012, -0.005 + i as f64 * 0.0005, 0.002)),
        );
        PlannedPath {
            index: 0,
            x_m: 0.0,
            pass_x_m: vec![0.0, 0.0012],
            points_in_trachea: pts,
        }
    }

    /// A grid of (x, y) over the band's footprint.
    fn grid() -> Vec<(f64, f64)> {
        let mut g = Vec::new();
        for i in 0..=40 {
            for j in 0..=80 {
                g.push((-0.001 + i as f64 * 0.0001, -0.004 + j as f64 * 0.0001));
            }
        }
        g
    }

    /// The kerf surface the plan leaves (the lower envelope of the tubes), lowered by
    /// `deeper_m`.
    fn kerf_floor(path: &PlannedPath, deeper_m: f64) -> Vec<Point3<f64>> {
        grid()
            .into_iter()
            .filter_map(|(x, y)| {
                path.points_in_trachea
                    .iter()
                    .filter_map(|t| {
                        let d2 = (x - t.x).powi(2) + (y - t.y).powi(2);
                        (d2 <= R_K * R_K).then(|| t.z - (R_K * R_K - d2).sqrt())
                    })
                    .min_by(f64::total_cmp)
                    .map(|z| Point3::new(x, y, z - deeper_m))
            })
            .collect()
    }

    /// Tumor 4 mm thick over the whole footprint (the tip is in tissue everywhere).
    fn tumor_top() -> Vec<Point3<f64>> {
        grid()
            .into_iter()
            .map(|(x, y)| Point3::new(x, y, 0.004))
            .collect()
    }

    #[test]
    fn a_cut_made_as_planned_leaves_the_kerf_surface() {
        let cut = ExecutedCut::new(&band(), R_K, &tumor_top());
        assert_eq!(cut.engaged_points(), cut.points_in_trachea.len());
        let c = cut.check(&kerf_floor(&band(), 0.0)).unwrap();
        assert!(c.points > 1000, "{c:?}");
        // The sampled envelope is the path's polyline envelope to within the grid's spacing.
        assert!(c.rmse_m < 2e-5, "{c:?}");
    }

    #[test]
    fn a_cut_one_millimetre_deeper_reads_one_millimetre() {
        let cut = ExecutedCut::new(&band(), R_K, &tumor_top());
        let c = cut.check(&kerf_floor(&band(), 0.001)).unwrap();
        assert!((c.median_m - 0.001).abs() < 5e-5, "{c:?}");
        assert!((c.rmse_m - 0.001).abs() < 1e-4, "{c:?}");
        // Shallower than planned: tissue left inside the kerf, a negative residual.
        let c = cut.check(&kerf_floor(&band(), -0.0004)).unwrap();
        assert!((c.median_m + 0.0004).abs() < 5e-5, "{c:?}");
    }

    #[test]
    fn where_the_tip_passed_over_the_tissue_nothing_is_judged() {
        // Tissue 1 mm thick: the tip (2 mm up) never touched it.
        let thin: Vec<Point3<f64>> = grid()
            .into_iter()
            .map(|(x, y)| Point3::new(x, y, 0.001))
            .collect();
        let cut = ExecutedCut::new(&band(), R_K, &thin);
        assert_eq!(cut.engaged_points(), 0);
        // Seen again after the cut, the untouched surface is no evidence of a deep cut.
        assert!(cut.check(&thin).is_none());
    }

    #[test]
    fn tissue_far_below_or_above_the_path_is_not_kerf() {
        let cut = ExecutedCut::new(&band(), R_K, &tumor_top());
        let far_below: Vec<Point3<f64>> = kerf_floor(&band(), 0.005);
        assert!(cut.check(&far_below).is_none());
        // The lifted flap above the path.
        let above: Vec<Point3<f64>> = tumor_top();
        assert!(cut.check(&above).is_none());
    }

    #[test]
    fn the_points_over_a_path_are_read_from_the_pixels_its_box_projects_to() {
        use carina_core::{CameraIntrinsics, RgbdFrame};
        use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
        // A camera 0.3 m above a flat tissue at z = 0, looking straight down.
        let intr = CameraIntrinsics::centered(240, 200, 1500.0);
        let world_from_camera = Isometry3::from_parts(
            Translation3::new(0.001, -0.002, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        let n = intr.pixel_count();
        let frame =
            RgbdFrame::new(vec![[0; 3]; n], vec![0.3; n], intr, world_from_camera, 0.0).unwrap();
        let path = band();
        let got = points_over_path(&frame, &Pose::identity(), &path.points_in_trachea, R_K);
        // Every pixel, unprojected, filtered by the same box.
        let (lo, hi) = bounds_xy(&path.points_in_trachea, R_K);
        let want = frame
            .to_organized_cloud()
            .valid_points()
            .map(|p| world_from_camera * p)
            .filter(|p| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y)
            .count();
        assert!(want > 500, "{want}");
        assert_eq!(got.len(), want);
        // (depth is stored as f32)
        assert!(got.iter().all(|p| p.z.abs() < 1e-6));
    }
}
