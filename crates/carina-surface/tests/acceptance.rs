//! The acceptance checks of the surface crate: exact recovery, noise level, robust fitting,
//! bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::nalgebra::Point3;
use carina_core::{Frame, PointCloud};
use carina_surface::{FitOptions, Robust, SurfaceError, SurfaceModel, fit, fit_cloud};
use common::{eval_raw, sample, true_poly55};

fn poly55() -> SurfaceModel {
    SurfaceModel::parse("poly55").unwrap()
}

#[test]
fn poly55_recovers_a_noise_free_degree5_polynomial() {
    let (mono, a) = true_poly55(7);
    let pts = sample(&mono, &a, 5_000, 0.0, 8);
    let f = fit(&pts, poly55(), &FitOptions::default()).unwrap();
    assert_eq!(f.monomials(), mono.as_slice());
    let worst = a
        .iter()
        .zip(f.coefficients())
        .map(|(t, e)| ((t - e) / t).abs())
        .fold(0.0, f64::max);
    println!(
        "poly55 noise-free: worst relative coefficient error {worst:.2e}, RMSE {:.2e} m",
        f.fit_rmse_m
    );
    assert!(worst < 1e-9, "worst relative coefficient error {worst:e}");
    assert!(f.fit_rmse_m < 1e-9, "RMSE {:e}", f.fit_rmse_m);
    // The fit is z: check a value, the gradient and the normal against the truth off the samples.
    let (x, y) = (0.05, 0.004);
    assert!((f.eval(x, y) - eval_raw(&mono, &a, x, y)).abs() < 1e-12);
    let h = 1e-6;
    let gx = (eval_raw(&mono, &a, x + h, y) - eval_raw(&mono, &a, x - h, y)) / (2.0 * h);
    let gy = (eval_raw(&mono, &a, x, y + h) - eval_raw(&mono, &a, x, y - h)) / (2.0 * h);
    let g = f.gradient(x, y);
    assert!(
        (g[0] - gx).abs() < 1e-6 * (1.0 + gx.abs()) && (g[1] - gy).abs() < 1e-6 * (1.0 + gy.abs()),
        "{g:?} vs {gx} {gy}"
    );
    let nrm = f.normal(x, y);
    assert!((nrm.norm() - 1.0).abs() < 1e-12 && nrm.z > 0.0);
    assert!((nrm.x / nrm.z + gx).abs() < 1e-6 * (1.0 + gx.abs()));
}

#[test]
fn rmse_with_gaussian_noise_is_sigma_within_5_percent() {
    let (mono, a) = true_poly55(3);
    for (k, sigma) in [1e-5, 2e-4, 1e-3].into_iter().enumerate() {
        let pts = sample(&mono, &a, 20_000, sigma, 100 + k as u64);
        let f = fit(&pts, poly55(), &FitOptions::default()).unwrap();
        let ratio = f.fit_rmse_m / sigma;
        println!("sigma {sigma:e}: RMSE/sigma = {ratio:.4}");
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "sigma {sigma}: RMSE {} ratio {ratio}",
            f.fit_rmse_m
        );
        assert!((f.rmse_m(&pts) / f.fit_rmse_m - 1.0).abs() < 1e-6);
    }
}

#[test]
fn robust_fit_resists_a_gripper_blob_and_plain_fit_does_not() {
    let (mono, a) = true_poly55(11);
    let sigma = 1e-4;
    let inliers = sample(&mono, &a, 19_000, sigma, 12);
    // 5 % of the cloud: a blob of radius 5 mm, 10 mm above the surface, near one end.
    let blob: Vec<Point3<f64>> = sample(&mono, &a, 40_000, sigma, 13)
        .into_iter()
        .filter(|p| (p.x - 0.075).hypot(p.y - 0.01) < 0.005)
        .take(1_000)
        .map(|p| Point3::new(p.x, p.y, p.z + 0.010))
        .collect();
    assert_eq!(blob.len(), 1_000);
    let mut all = inliers.clone();
    all.extend_from_slice(&blob);
    let clean = fit(&inliers, poly55(), &FitOptions::default())
        .unwrap()
        .rmse_m(&inliers);
    let plain = fit(&all, poly55(), &FitOptions::default())
        .unwrap()
        .rmse_m(&inliers);
    for robust in [Robust::tukey(), Robust::huber()] {
        let rf = fit(
            &all,
            poly55(),
            &FitOptions {
                robust: Some(robust),
            },
        )
        .unwrap();
        let rr = rf.rmse_m(&inliers);
        let flagged_blob = rf.outliers.iter().filter(|&&i| i >= inliers.len()).count();
        let flagged_in = rf.outliers.len() - flagged_blob;
        println!(
            "{:?}: inlier RMSE clean {:.4} mm, plain {:.4} mm ({:+.1} %), robust {:.4} mm ({:+.1} %), \
             {} iterations, outliers reported: {flagged_blob}/1000 blob + {flagged_in} inliers",
            robust.loss,
            clean * 1e3,
            plain * 1e3,
            (plain / clean - 1.0) * 100.0,
            rr * 1e3,
            (rr / clean - 1.0) * 100.0,
            rf.iterations
        );
        if robust.loss == carina_surface::Loss::Tukey {
            assert!(
                (rr / clean - 1.0).abs() < 0.10,
                "robust {rr} vs clean {clean}"
            );
            assert!(
                flagged_blob >= 990,
                "only {flagged_blob} blob points reported"
            );
            assert!(
                flagged_in < 100,
                "{flagged_in} inliers reported as outliers"
            );
            assert!(rf.outliers.windows(2).all(|w| w[0] < w[1]));
        }
    }
    assert!(
        plain / clean > 1.10,
        "plain fit {plain} should be pulled by the blob (clean {clean})"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let m = poly55();
    let o = FitOptions::default();
    let e = fit(&[], m, &o).unwrap_err();
    assert!(matches!(e, SurfaceError::EmptyCloud { .. }), "{e}");
    let few: Vec<Point3<f64>> = (0..20)
        .map(|i| Point3::new(f64::from(i), f64::from(i * i % 7), 0.0))
        .collect();
    let e = fit(&few, m, &o).unwrap_err();
    assert!(
        e.to_string()
            .contains("20 points cannot determine the 21 coefficients"),
        "{e}"
    );
    let (mono, a) = true_poly55(1);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut pts = sample(&mono, &a, 500, 0.0, 2);
        pts[123].z = bad;
        let e = fit(&pts, m, &o).unwrap_err();
        assert!(
            matches!(e, SurfaceError::NonFinite { index: 123, .. }),
            "{e}"
        );
    }
    // Collinear in (x, y): every point on one line.
    let line: Vec<Point3<f64>> = (0..1000)
        .map(|i| {
            let t = f64::from(i) * 1e-4;
            Point3::new(t, 0.5 * t + 0.01, t * t)
        })
        .collect();
    let e = fit(&line, m, &o).unwrap_err();
    assert!(matches!(e, SurfaceError::Degenerate { .. }), "{e}");
    println!("collinear: {e}");
    // All points share one x.
    let wall: Vec<Point3<f64>> = (0..100)
        .map(|i| Point3::new(0.02, f64::from(i) * 1e-3, 0.0))
        .collect();
    assert!(matches!(
        fit(&wall, m, &o).unwrap_err(),
        SurfaceError::Degenerate { .. }
    ));
    // Only 5 distinct (x, y) positions, repeated: rank deficient although n ≥ 21.
    let rep: Vec<Point3<f64>> = (0..100)
        .map(|i| Point3::new(f64::from(i % 5), f64::from((i % 5) * (i % 5)), 1.0))
        .collect();
    assert!(matches!(
        fit(&rep, m, &o).unwrap_err(),
        SurfaceError::Degenerate { .. }
    ));
}

#[test]
fn organized_cloud_nan_entries_are_skipped_and_indices_map_back() {
    let (mono, a) = true_poly55(5);
    let mut pts = sample(&mono, &a, 2_000, 0.0, 6);
    for i in (0..2_000).step_by(7) {
        pts[i] = Point3::new(f64::NAN, f64::NAN, f64::NAN);
    }
    pts[1] = Point3::new(pts[1].x, pts[1].y, pts[1].z + 0.01); // one gross outlier
    let cloud = PointCloud {
        frame: Frame::Trachea,
        points_m: pts.clone(),
        colors: None,
        organized: Some((40, 50)),
    };
    let f = fit_cloud(
        &cloud,
        poly55(),
        &FitOptions {
            robust: Some(Robust::tukey()),
        },
    )
    .unwrap();
    assert_eq!(f.outliers, vec![1]);
    assert_eq!(f.n_points, 2_000 - 286);
    // The same NaN in an unorganized cloud violates its invariant: an error naming the entry.
    let bad = PointCloud::new(Frame::Trachea, pts);
    let e = fit_cloud(&bad, poly55(), &FitOptions::default()).unwrap_err();
    assert!(matches!(e, SurfaceError::NonFinite { index: 0, .. }), "{e}");
}
