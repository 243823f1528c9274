//! Accuracy check of the moment/Cholesky solver against a Householder QR of the full design
//! matrix (nalgebra), at degree 10 and for every degree pair on a trachea-like cloud.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::nalgebra::{DMatrix, DVector, Point3};
use carina_surface::synthetic::SyntheticTrachea;
use carina_surface::{FitOptions, SurfaceModel, fit};

/// Least squares by Householder QR on the design of monomials in the same normalized (u, v).
fn qr_fit(pts: &[Point3<f64>], model: SurfaceModel, c: [f64; 2], s: [f64; 2]) -> Vec<f64> {
    let mono = model.monomials();
    let a = DMatrix::from_fn(pts.len(), mono.len(), |r, k| {
        let u = (pts[r].x - c[0]) / s[0];
        let v = (pts[r].y - c[1]) / s[1];
        u.powi(i32::from(mono[k].0)) * v.powi(i32::from(mono[k].1))
    });
    let z = DVector::from_iterator(pts.len(), pts.iter().map(|p| p.z));
    let qr = a.qr();
    let qtz = qr.q().transpose() * z;
    qr.r()
        .solve_upper_triangular(&qtz)
        .unwrap()
        .iter()
        .copied()
        .collect()
}

#[test]
fn matches_householder_qr_on_the_design_matrix() {
    let cloud = SyntheticTrachea {
        spacing_m: 0.001,
        ..SyntheticTrachea::default()
    }
    .generate();
    let pts: Vec<Point3<f64>> = cloud.valid_points().copied().collect();
    let mut worst_fit = 0.0f64;
    for model in [
        "poly1010", "poly55", "poly101", "poly110", "poly37", "poly91",
    ] {
        let model = SurfaceModel::parse(model).unwrap();
        let f = fit(&pts, model, &FitOptions::default()).unwrap();
        let q = qr_fit(&pts, model, f.centre(), f.half_extent());
        let ours = f.normalized_coefficients();
        let scale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let coef_err = ours
            .iter()
            .zip(&q)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale;
        // Compare the fitted surfaces on the points (what the planner uses).
        let mono = model.monomials();
        let zq = |p: &Point3<f64>| -> f64 {
            let u = (p.x - f.centre()[0]) / f.half_extent()[0];
            let v = (p.y - f.centre()[1]) / f.half_extent()[1];
            mono.iter()
                .zip(&q)
                .map(|(&(i, j), c)| c * u.powi(i32::from(i)) * v.powi(i32::from(j)))
                .sum()
        };
        let fit_err = pts
            .iter()
            .map(|p| (f.eval(p.x, p.y) - zq(p)).abs())
            .fold(0.0f64, f64::max);
        worst_fit = worst_fit.max(fit_err);
        println!(
            "{model}: {} coefficients, condition estimate {:.2e}, max coefficient diff vs QR {coef_err:.2e} (relative), \
             max surface diff {fit_err:.2e} m, RMSE {:.4} mm",
            mono.len(),
            f.condition_estimate,
            f.fit_rmse_m * 1e3
        );
        assert!(
            f.condition_estimate < 1e3,
            "{model}: condition {}",
            f.condition_estimate
        );
        assert!(fit_err < 1e-11, "{model}: surfaces differ by {fit_err} m");
        assert!(
            coef_err < 1e-6,
            "{model}: coefficients differ by {coef_err} relative"
        );
    }
    assert!(worst_fit < 1e-11);
}
