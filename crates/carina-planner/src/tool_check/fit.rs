//! Where the camera sees the electrode: a robust least-squares fit of the tool model's pose
//! to the tool's points, as a small rigid motion of the believed pose about the believed tip.
//!
//! The unknowns are the offset `d` (world frame) between the tip as the cell believes it
//! (`world_from_tcp` from the estimated calibration and the nominal tool) and the tip as seen,
//! and a small rotation `ω` (rotation vector, world frame) of the tool about that tip: the
//! points `p_i` should lie on the model's surface moved by `E = T(t + d) · R(ω) · T(−t)`, so
//! the fit minimizes `Σ ρ(sdf(tcp_from_world · E⁻¹ · p_i))` by iteratively reweighted
//! Gauss–Newton (Huber weights, scale from the residuals' median absolute deviation, a weak
//! prior on the rotation so that an axis the view hardly constrains stays put), started from
//! the offset between the points' centroid and the centroid of the model's surface that faces
//! the camera within the sphere the points came from. The covariance is `s² (JᵀWJ)⁻¹` with
//! `s²` the weighted residual variance.

use super::ToolModel;
use crate::{PlannerError, Result};
use carina_core::Pose;
use nalgebra::{Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6};

/// Fewest tool points a fit accepts.
pub const MIN_TIP_POINTS: usize = 40;
/// Residual scale floor (m): the sensor's depth noise at the working distance is about this.
const SCALE_FLOOR_M: f64 = 5e-5;
/// Points farther than this from the aligned model are not the tool (m).
const GROSS_OUTLIER_M: f64 = 0.003;
/// Gauss–Newton stops when a step moves the tip less than this (m).
const STEP_TOL_M: f64 = 1e-7;
/// Most Gauss–Newton iterations.
const MAX_ITERATIONS: usize = 50;
/// Finite-difference step of the Jacobian (m and rad: both far below the tool's sizes).
const JACOBIAN_STEP: f64 = 1e-6;
/// Damping relative to the largest diagonal of `JᵀWJ`.
const DAMPING: f64 = 1e-9;
/// Prior spread of the tool's rotation (rad, 0.57°): a rotation the points pin down (about
/// any axis across the electrode) is measured to a fraction of a milliradian and is not
/// affected; one they hardly see (about the electrode's own axis, where only the bend above
/// it tells) stays near zero instead of wandering and pulling the tip estimate with it.
const ROTATION_PRIOR_RAD: f64 = 0.01;

/// Where the tool's points were taken: the camera's position and the sphere the points were
/// kept in (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipView {
    /// Where the camera looked from.
    pub camera_in_world: Point3<f64>,
    /// Centre of the sphere of kept points.
    pub roi_center_in_world: Point3<f64>,
    /// Its radius (m).
    pub roi_radius_m: f64,
}

/// The measured tip offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipEstimate {
    /// Seen minus believed tip position (world, m).
    pub offset_world_m: Vector3<f64>,
    /// One standard deviation of each component (m).
    pub sigma_world_m: Vector3<f64>,
    /// Rotation of the tool as seen about the believed tip (rotation vector, world, rad).
    pub rotation_world_rad: Vector3<f64>,
    /// One standard deviation of each component (rad).
    pub sigma_rotation_rad: Vector3<f64>,
    /// Tool points fitted.
    pub points: usize,
    /// Of them, points with full weight (residual within the Huber threshold).
    pub inliers: usize,
    /// Weighted RMS distance of the points to the fitted model (m).
    pub rms_m: f64,
    /// Gauss–Newton iterations used.
    pub iterations: usize,
}

/// The motion `T(tip + d) · R(ω) · T(−tip)` of parameters `x = (d, ω)`.
fn motion(tip: &Point3<f64>, x: &Vector6<f64>) -> Pose {
    let d = x.fixed_rows::<3>(0).into_owned();
    let w = x.fixed_rows::<3>(3).into_owned();
    Translation3::from(tip.coords + d)
        * UnitQuaternion::from_scaled_axis(w)
        * Translation3::from(-tip.coords)
}

/// Fits the offset and rotation of the tool seen in `points_world` from the believed
/// `world_from_tcp` (see the module docs).
pub fn estimate_tip_offset(
    points_world: &[Point3<f64>],
    world_from_tcp: &Pose,
    model: &ToolModel,
    view: &TipView,
) -> Result<TipEstimate> {
    let finite: Vec<Point3<f64>> = points_world
        .iter()
        .copied()
        .filter(|p| p.coords.iter().all(|v| v.is_finite()))
        .collect();
    let too_few = |n: usize| PlannerError::TooFewPoints {
        what: "tool points in the tool-check capture".into(),
        points: n,
        min: MIN_TIP_POINTS,
    };
    if finite.len() < MIN_TIP_POINTS {
        return Err(too_few(finite.len()));
    }
    let visible: Vec<Point3<f64>> = model
        .surface_samples(2e-4)
        .into_iter()
        .map(|(p, n)| (world_from_tcp * p, world_from_tcp.rotation * n))
        .filter(|(p, n)| {
            n.dot(&(view.camera_in_world - p)) > 0.0
                && (p - view.roi_center_in_world).norm() <= view.roi_radius_m
        })
        .map(|(p, _)| p)
        .collect();
    let mean = |ps: &[Point3<f64>]| {
        ps.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / ps.len().max(1) as f64
    };
    let tip: Point3<f64> = world_from_tcp.translation.vector.into();
    let mut x = Vector6::zeros();
    x.fixed_rows_mut::<3>(0)
        .copy_from(&(mean(&finite) - mean(&visible)));
    let tcp_from_world = world_from_tcp.inverse();
    let residual = |x: &Vector6<f64>, p: &Point3<f64>| {
        model.sdf_m(&(tcp_from_world * motion(&tip, x).inverse_transform_point(p)))
    };
    // Drop what the coarse alignment leaves far from the model (the fit starts within a few
    // millimetres, so a true tool point is never that far).
    let kept: Vec<Point3<f64>> = finite
        .iter()
        .copied()
        .filter(|p| residual(&x, p).abs() < GROSS_OUTLIER_M * 2.0)
        .collect();
    if kept.len() < MIN_TIP_POINTS {
        return Err(too_few(kept.len()));
    }
    let mut iterations = 0;
    let (mut h, mut rs, mut ws) = (Matrix6::zeros(), Vec::new(), Vec::new());
    for it in 0..MAX_ITERATIONS {
        iterations = it + 1;
        let rj: Vec<(f64, Vector6<f64>)> = kept
            .iter()
            .map(|p| {
                let r = residual(&x, p);
                let j = Vector6::from_fn(|k, _| {
                    let mut e = Vector6::zeros();
                    e[k] = JACOBIAN_STEP;
                    (residual(&(x + e), p) - residual(&(x - e), p)) / (2.0 * JACOBIAN_STEP)
                });
                (r, j)
            })
            .collect();
        rs = rj.iter().map(|(r, _)| *r).collect();
        let scale = robust_scale(&rs).max(SCALE_FLOOR_M);
        let delta = 1.345 * scale;
        ws = rs
            .iter()
            .map(|r| {
                if r.abs() > GROSS_OUTLIER_M {
                    0.0
                } else if r.abs() <= delta {
                    1.0
                } else {
                    delta / r.abs()
                }
            })
            .collect();
        h = Matrix6::zeros();
        let mut g = Vector6::zeros();
        for ((r, j), w) in rj.iter().zip(&ws) {
            h += j * j.transpose() * *w;
            g += j * (*w * *r);
        }
        // The rotation prior, in the residuals' units (scale² / σ²).
        let prior = (scale / ROTATION_PRIOR_RAD).powi(2);
        for k in 3..6 {
            h[(k, k)] += prior;
            g[k] += prior * x[k];
        }
        let damping = DAMPING * h.diagonal().max();
        let Some(step) = (h + Matrix6::identity() * damping)
            .try_inverse()
            .map(|hi| -(hi * g))
        else {
            return Err(PlannerError::invalid(
                "estimate_tip_offset",
                "tool points",
                "do not constrain the tip in every direction",
            ));
        };
        x += step;
        if step.fixed_rows::<3>(0).norm() < STEP_TOL_M
            && step.fixed_rows::<3>(3).norm() * 0.05 < STEP_TOL_M
        {
            break;
        }
    }
    let wsum: f64 = ws.iter().sum();
    let wr2: f64 = rs.iter().zip(&ws).map(|(r, w)| w * r * r).sum();
    let dof = (wsum - 6.0).max(1.0);
    let damping = DAMPING * h.diagonal().max();
    let cov = (h + Matrix6::identity() * damping)
        .try_inverse()
        .map_or(Matrix6::from_diagonal_element(f64::INFINITY), |hi| {
            hi * (wr2 / dof)
        });
    let sigma = cov.diagonal().map(|v| v.max(0.0).sqrt());
    Ok(TipEstimate {
        offset_world_m: x.fixed_rows::<3>(0).into_owned(),
        sigma_world_m: sigma.fixed_rows::<3>(0).into_owned(),
        rotation_world_rad: x.fixed_rows::<3>(3).into_owned(),
        sigma_rotation_rad: sigma.fixed_rows::<3>(3).into_owned(),
        points: kept.len(),
        inliers: ws.iter().filter(|w| **w >= 1.0).count(),
        rms_m: (wr2 / wsum.max(1e-12)).sqrt(),
        iterations,
    })
}

/// 1.4826 × the median absolute residual.
fn robust_scale(r: &[f64]) -> f64 {
    let mut a: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    if a.is_empty() {
        return 0.0;
    }
    let mid = a.len() / 2;
    a.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * a[mid]
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_kinematics::UrdfShape;

    /// A 2 mm × 20 mm sheath with a 0.4 mm × 5 mm needle, tip at the tcp origin, sampled on
    /// the half that faces a camera straight above, shifted by `offset`.
    fn seen(offset: Vector3<f64>, world_from_tcp: &Pose, model: &ToolModel) -> Vec<Point3<f64>> {
        model
            .surface_samples(3e-4)
            .into_iter()
            .map(|(p, n)| (world_from_tcp * p, world_from_tcp.rotation * n))
            .filter(|(_, n)| n.z > 0.05)
            .map(|(p, _)| p + offset)
            .collect()
    }

    fn model() -> ToolModel {
        ToolModel {
            parts: vec![
                (
                    Pose::translation(0.0, 0.0, -0.015),
                    UrdfShape::Cylinder {
                        radius_m: 0.002,
                        length_m: 0.02,
                    },
                ),
                (
                    Pose::translation(0.0, 0.0, -0.0025),
                    UrdfShape::Cylinder {
                        radius_m: 0.0004,
                        length_m: 0.005,
                    },
                ),
            ],
            chroma: [0.2, 0.3, 0.5],
        }
    }

    #[test]
    fn recovers_a_known_offset_of_an_inclined_electrode() {
        let m = model();
        // The electrode pointing down and tilted 30° about y, tip 0.2 m below the camera.
        let world_from_tcp = Pose::from_parts(
            Vector3::new(0.0, 0.0, 0.0).into(),
            nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::PI - 0.5, 0.0, 0.0),
        );
        let camera = Point3::new(0.0, 0.0, 0.6);
        for offset in [
            Vector3::new(0.001, 0.0, 0.0),
            Vector3::new(0.0, -0.0007, 0.0005),
            Vector3::new(0.003, 0.002, -0.002),
        ] {
            let pts = seen(offset, &world_from_tcp, &m);
            let view = TipView {
                camera_in_world: camera,
                roi_center_in_world: Point3::origin(),
                roi_radius_m: 1.0,
            };
            let e = estimate_tip_offset(&pts, &world_from_tcp, &m, &view).unwrap();
            assert!(
                (e.offset_world_m - offset).norm() < 2e-5,
                "{offset} -> {} ({e:?})",
                e.offset_world_m
            );
        }
    }

    #[test]
    fn too_few_points_is_an_error_naming_them() {
        let m = model();
        let err = estimate_tip_offset(
            &[Point3::origin(); 5],
            &Pose::identity(),
            &m,
            &TipView {
                camera_in_world: Point3::new(0.0, 0.0, 1.0),
                roi_center_in_world: Point3::origin(),
                roi_radius_m: 1.0,
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("tool points"), "{err}");
    }
}
