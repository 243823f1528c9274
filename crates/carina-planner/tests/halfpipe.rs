//! Passes planned on a poly55 fitted to a synthetic half-pipe trachea (with the hole the tumor
//! leaves and a few leaked points) keep their kerf floor `offset` from the true wall along its
//! normal; the clearance rule refuses a pass that does not; the self-supervision RMSE measures
//! what it says.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::nalgebra::{Point3, Vector3};
use carina_planner::{
    CutTool, FitTrust, PlannedPath, PlannerError, check_clearance, fit_trachea, path_rmse_m,
    plan_pass,
};
use common::{Rng, halfpipe_cloud, halfpipe_z};

/// Lumen radius (m), as in scenes/model_1.toml.
const R: f64 = 0.010;
const OFFSET_M: f64 = 0.001;

/// The trachea as the camera sees it: the floor up to 0.95 r across, 75 mm long, 50 µm noise,
/// no points under the 20 mm tumor, and 1 % gripper points leaked 3–8 mm above the floor.
fn trachea_cloud(seed: u64) -> Vec<Point3<f64>> {
    let mut rng = Rng::new(seed);
    let mut cloud = halfpipe_cloud(R, 0.0375, 0.95 * R, 5e-4, 0.010, 5e-5, &mut rng);
    let leaks = cloud.len() / 100;
    for _ in 0..leaks {
        let (x, y) = (rng.uniform(0.010, 0.020), rng.uniform(-0.006, 0.006));
        let z = halfpipe_z(R, y).unwrap() + rng.uniform(0.003, 0.008);
        cloud.push(Point3::new(x, y, z));
    }
    cloud
}

/// The cell's electrode at the paper's 24 W and 2 mm/s: kerf radius 0.95 mm, 5 mm active,
/// pitched 28.3° with the handle toward −x.
fn tool() -> CutTool {
    CutTool {
        kerf_radius_m: 0.000_945,
        active_length_m: 0.005,
        pitch_rad: 28.3_f64.to_radians(),
    }
}

/// The tumor's top: passes need not climb higher.
const Z_TOP_M: f64 = -0.002;

#[test]
fn passes_keep_the_kerf_floor_offset_from_the_true_wall_along_its_normal() {
    let cloud = trachea_cloud(3);
    let surface = fit_trachea(&cloud, "poly55", true).unwrap();
    assert!(
        !surface.outliers.is_empty(),
        "the robust fit rejects the leaked points"
    );
    let trust = FitTrust::new(&surface, &cloud);
    let t = tool();
    let mut worst: f64 = 0.0;
    for (i, x) in [0.006, 0.002, -0.004].into_iter().enumerate() {
        let pass = plan_pass(
            &surface,
            &trust,
            x,
            (-0.012, 0.012),
            Z_TOP_M,
            OFFSET_M,
            &t,
            i,
        )
        .unwrap();
        let pts = &pass.points_in_trachea;
        assert!(pts.windows(2).all(|w| w[1].y > w[0].y), "left to right");
        for p in pts {
            // Distance from the true half-pipe (its axis is the x axis): r − ρ.
            let wall = R - (p.y * p.y + p.z * p.z).sqrt();
            let err = wall - (OFFSET_M + t.kerf_radius_m);
            worst = worst.max(err.abs());
            // Exact where the fit is (≤ 0.05 mm on the floor); near the rims the fit bends
            // away from the steepening wall, and the pass stops where that bias would take
            // more than a quarter of the offset.
            let tol = if p.y.abs() < 0.7 * R {
                5e-5
            } else {
                0.25 * OFFSET_M
            };
            assert!(
                err.abs() < tol,
                "pass {i} at y = {:.2} mm: {:.3} mm",
                p.y * 1e3,
                err * 1e3
            );
            assert!(p.z <= Z_TOP_M);
        }
        // The pass climbs the walls until the tip would rise above the tumor's top: the width
        // follows from the geometry, not a slope limit.
        let (y0, y1) = (pts[0].y, pts[pts.len() - 1].y);
        assert!(y0 < -0.005 && y1 > 0.005, "{y0} … {y1}");
        assert!(pts[0].z > Z_TOP_M - 0.001 && pts[pts.len() - 1].z > Z_TOP_M - 0.001);
        let c = check_clearance(&surface, &pass, OFFSET_M, &t).unwrap();
        assert!((c - OFFSET_M).abs() < 1e-5, "kerf clearance {c}");
    }
    eprintln!("worst clearance error {:.4} mm", worst * 1e3);
}

#[test]
fn a_plain_least_squares_fit_follows_the_leaked_points() {
    // The check above can fail: without the robust fit the leaked gripper points lift the
    // surface near the gripper by more than the tolerance.
    let surface = fit_trachea(&trachea_cloud(3), "poly55", false).unwrap();
    let trust = FitTrust::new(&surface, &[]);
    let pass = plan_pass(
        &surface,
        &trust,
        0.006,
        (-0.006, 0.006),
        Z_TOP_M,
        OFFSET_M,
        &tool(),
        0,
    )
    .unwrap();
    let worst = pass
        .points_in_trachea
        .iter()
        .map(|p| (R - (p.y * p.y + p.z * p.z).sqrt() - OFFSET_M - tool().kerf_radius_m).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-4, "{:.3} mm", worst * 1e3);
}

#[test]
fn on_a_sloped_wall_the_clearance_is_measured_along_the_normal() {
    // A wall sloping 40° across the airway: a tip the clearance above it *vertically* is only
    // clearance · cos 40° from it, and the rule refuses it, naming where.
    let slope = 40_f64.to_radians().tan();
    let wall: Vec<Point3<f64>> = (0..41 * 41)
        .map(|k| {
            let (x, y) = ((k % 41) as f64 * 1e-3 - 0.02, (k / 41) as f64 * 1e-3 - 0.02);
            Point3::new(x, y, -0.01 + slope * y)
        })
        .collect();
    let surface = fit_trachea(&wall, "poly11", false).unwrap();
    let t = tool();
    let pass = plan_pass(
        &surface,
        &FitTrust::new(&surface, &wall),
        0.0,
        (-0.005, 0.005),
        0.05,
        OFFSET_M,
        &t,
        3,
    )
    .unwrap();
    let n = Vector3::new(0.0, -slope, 1.0).normalize();
    for p in &pass.points_in_trachea {
        let d = (p - Point3::new(p.x, 0.0, -0.01)).dot(&n);
        assert!((d - (OFFSET_M + t.kerf_radius_m)).abs() < 1e-9, "{d}");
    }
    let mut vertical = pass.clone();
    for p in &mut vertical.points_in_trachea {
        p.z = -0.01 + slope * p.y + OFFSET_M + t.kerf_radius_m;
    }
    let e = check_clearance(&surface, &vertical, OFFSET_M, &t).unwrap_err();
    let PlannerError::Clearance {
        index,
        clearance_m,
        required_m,
        ..
    } = e
    else {
        panic!("{e}");
    };
    assert_eq!(index, 3);
    let expect = (OFFSET_M + t.kerf_radius_m) * 40_f64.to_radians().cos() - t.kerf_radius_m;
    assert!(
        (clearance_m - expect).abs() < 1e-5,
        "{clearance_m} vs {expect}"
    );
    assert_eq!(required_m, OFFSET_M);
    assert!(
        e.to_string().contains("kerf comes") && e.to_string().contains("at (x, y)"),
        "{e}"
    );
}

fn path(index: usize, ys: impl Iterator<Item = f64>, dz: f64) -> PlannedPath {
    PlannedPath {
        index,
        x_m: 0.002,
        pass_x_m: vec![0.002],
        points_in_trachea: ys
            .map(|y| Point3::new(0.002, y, halfpipe_z(R, y).unwrap() + dz))
            .collect(),
    }
}

#[test]
fn self_supervision_rmse() {
    let surface = fit_trachea(&trachea_cloud(5), "poly55", true).unwrap();
    let plan = |s: &carina_surface::FittedSurface| {
        plan_pass(
            s,
            &FitTrust::new(s, &[]),
            0.002,
            (-0.006, 0.006),
            Z_TOP_M,
            OFFSET_M,
            &tool(),
            1,
        )
        .unwrap()
    };
    let a = plan(&surface);
    assert!(path_rmse_m(&a, &a).unwrap() < 1e-15);

    let mut up = a.clone();
    for p in &mut up.points_in_trachea {
        *p += Vector3::new(0.0, 0.0, 0.001);
    }
    assert!((path_rmse_m(&a, &up).unwrap() - 0.001).abs() < 1e-12);

    // Different sampling: the prediction is resampled at the planned path's y.
    let fine = path(1, (0..=140).map(|k| -0.007 + k as f64 * 1e-4), 0.0);
    let coarse = path(1, (0..=6).map(|k| -0.006 + k as f64 * 2e-3), 0.0015);
    let rmse = path_rmse_m(&fine, &coarse).unwrap();
    assert!((rmse - 0.0015).abs() < 2e-5, "{rmse}");
    // A second path elsewhere: the new data planned with a fresh fit (seed 6) against the
    // prediction from seed 5 — noise-level disagreement only.
    let surface6 = fit_trachea(&trachea_cloud(6), "poly55", true).unwrap();
    let b = plan(&surface6);
    let r = path_rmse_m(&a, &b).unwrap();
    assert!(r > 0.0 && r < 5e-5, "{r}");

    let left = path(1, (0..5).map(|k| -0.008 + k as f64 * 1e-3), 0.0);
    let right = path(2, (0..5).map(|k| 0.001 + k as f64 * 1e-3), 0.0);
    assert!(matches!(
        path_rmse_m(&left, &right),
        Err(PlannerError::NoOverlap {
            predicted: 1,
            planned: 2,
            ..
        })
    ));
    let mut backwards = left.clone();
    backwards.points_in_trachea.reverse();
    assert!(path_rmse_m(&backwards, &left).is_err());
}
