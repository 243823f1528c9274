//! Tool orientation and the pitch estimate from demonstrations (the paper's Fig. cautery-pitch).

use crate::{PlannerError, Result};
use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

/// Fewest tool points [`estimate_pitch_rad`] accepts.
pub const MIN_TOOL_POINTS: usize = 3;

/// Tool orientation in the trachea frame: electrode (+z of tcp, pointing out of the tip) down
/// into the tissue, pitched by `pitch_rad` along the airway so the handle leans away from the
/// gripper (toward −x) and clears it; tcp +x runs across the airway (+y).
pub fn trachea_from_tool_rotation(pitch_rad: f64) -> UnitQuaternion<f64> {
    let z = Vector3::new(pitch_rad.sin(), 0.0, -pitch_rad.cos());
    let x = Vector3::y();
    let y = z.cross(&x);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

/// The tool's pitch from points along it (a demonstration snapshot, trachea frame), as the
/// paper measured it: a straight line fitted to the points viewed in the x–z plane (total least
/// squares, so a vertical tool is no special case), its angle from vertical. Positive when the
/// handle leans toward −x, the convention of [`trachea_from_tool_rotation`]; in (−π/2, π/2].
///
/// Non-finite points are skipped. Errors with fewer than [`MIN_TOOL_POINTS`] points or when
/// they do not spread along a line in x–z.
pub fn estimate_pitch_rad(tool_points_in_trachea: &[Point3<f64>]) -> Result<f64> {
    let pts: Vec<[f64; 2]> = tool_points_in_trachea
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .map(|p| [p.x, p.z])
        .collect();
    if pts.len() < MIN_TOOL_POINTS {
        return Err(PlannerError::TooFewPoints {
            what: "tool points".into(),
            points: pts.len(),
            min: MIN_TOOL_POINTS,
        });
    }
    let n = pts.len() as f64;
    let (mx, mz) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
    for p in &pts {
        let (dx, dz) = (p[0] - mx, p[1] - mz);
        sxx += dx * dx;
        sxz += dx * dz;
        szz += dz * dz;
    }
    // Principal axis of the 2×2 scatter [[sxx, sxz], [sxz, szz]]: angle from vertical
    // θ with tan 2θ = −2 sxz / (szz − sxx) (θ = 0 along z, positive toward −x going up).
    let spread = sxx + szz;
    let anisotropy = ((szz - sxx).powi(2) + 4.0 * sxz * sxz).sqrt();
    if !(spread > 0.0 && anisotropy > 0.5 * spread) {
        return Err(PlannerError::invalid(
            "estimate_pitch_rad",
            "tool_points_in_trachea",
            "points do not lie along a line in the x–z plane",
        ));
    }
    let theta = 0.5 * (-2.0 * sxz).atan2(szz - sxx);
    Ok(if theta <= -std::f64::consts::FRAC_PI_2 {
        theta + std::f64::consts::PI
    } else {
        theta
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tool_axis_points_down_and_leans_toward_minus_x_upward() {
        let p = 28.3_f64.to_radians();
        let r = trachea_from_tool_rotation(p);
        let z = r * Vector3::z();
        assert!((z - Vector3::new(p.sin(), 0.0, -p.cos())).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn pitch_of_a_noisy_tool_line_is_recovered() {
        for deg in [-10.0_f64, 0.0, 28.3, 45.0, 80.0] {
            let p = deg.to_radians();
            // Up the handle: (−sin p, ·, cos p); ±0.1 mm deterministic scatter across it.
            let pts: Vec<Point3<f64>> = (0..60)
                .map(|k| {
                    let s = k as f64 * 1e-3;
                    let e = if k % 2 == 0 { 1e-4 } else { -1e-4 };
                    Point3::new(
                        -p.sin() * s + p.cos() * e,
                        0.003 * (k % 5) as f64,
                        p.cos() * s + p.sin() * e,
                    )
                })
                .collect();
            let est = estimate_pitch_rad(&pts).unwrap();
            assert!(
                (est - p).abs() < 0.2_f64.to_radians(),
                "{deg}°: {}",
                est.to_degrees()
            );
            // The pose built from the estimate has the handle along the fitted line.
            let up = -(trachea_from_tool_rotation(est) * Vector3::z());
            let d = (pts[59] - pts[0]).normalize();
            assert!((up.x * d.z - up.z * d.x).abs() < 0.01);
        }
        let blob = [
            Point3::origin(),
            Point3::new(1e-3, 0.0, 0.0),
            Point3::new(0.0, 0.0, 1e-3),
            Point3::new(1e-3, 0.0, 1e-3),
        ];
        assert!(estimate_pitch_rad(&blob).is_err());
        assert!(estimate_pitch_rad(&blob[..2]).is_err());
    }
}
