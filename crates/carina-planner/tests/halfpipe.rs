//! Paths planned on a poly55 fitted to a synthetic half-pipe trachea (with the hole the tumor
//! leaves and a few leaked points) sit `offset` above the true surface; the self-supervision
//! RMSE measures what it says.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::nalgebra::{Point3, Vector3};
use carina_planner::{
    PlannedPath, PlannerError, TumorExtent, cut_schedule, fit_trachea, path_rmse_m, plan_path,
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

fn extent() -> TumorExtent {
    TumorExtent {
        x_min_m: -0.010,
        x_max_m: 0.010,
        y_min_m: -0.010,
        y_max_m: 0.010,
        z_max_m: -0.002,
        points: 1000,
    }
}

#[test]
fn paths_sit_offset_above_the_true_half_pipe() {
    let surface = fit_trachea(&trachea_cloud(3), "poly55", true).unwrap();
    assert!(
        !surface.outliers.is_empty(),
        "the robust fit rejects the leaked points"
    );
    let schedule = cut_schedule(&extent(), 6, &surface).unwrap();
    // The walls limit the width (slope ≤ tan 50° at y = ±r sin 50° = ±7.66 mm on the true
    // pipe), not the tumor's ±12 mm with margin.
    assert!(
        schedule.y_min_m < -0.007 && schedule.y_max_m > 0.007,
        "{schedule:?}"
    );
    assert!(
        schedule.y_min_m > -0.0085 && schedule.y_max_m < 0.0085,
        "{schedule:?}"
    );
    let mut worst: f64 = 0.0;
    for i in 0..schedule.x_m.len() {
        let path = plan_path(&surface, &schedule, i, OFFSET_M).unwrap();
        assert_eq!(path.index, i);
        let pts = &path.points_in_trachea;
        assert!((pts[0].y - schedule.y_min_m).abs() < 1e-12);
        assert!((pts[pts.len() - 1].y - schedule.y_max_m).abs() < 1e-12);
        for w in pts.windows(2) {
            let dy = w[1].y - w[0].y;
            assert!(
                dy > 0.0 && dy <= 0.001 + 1e-12,
                "left to right, ≤ 1 mm apart"
            );
        }
        for p in pts {
            assert_eq!(p.x, schedule.x_m[i]);
            let err = p.z - (halfpipe_z(R, p.y).unwrap() + OFFSET_M);
            worst = worst.max(err.abs());
            assert!(
                err.abs() < 1e-4,
                "cut {i} at y = {:.2} mm: {:.3} mm",
                p.y * 1e3,
                err * 1e3
            );
        }
    }
    eprintln!("worst height error {:.4} mm", worst * 1e3);
}

#[test]
fn a_plain_least_squares_fit_follows_the_leaked_points() {
    // The check above can fail: without the robust fit the leaked gripper points lift the
    // surface near the gripper by more than the tolerance.
    let surface = fit_trachea(&trachea_cloud(3), "poly55", false).unwrap();
    let schedule = cut_schedule(&extent(), 6, &surface).unwrap();
    let path = plan_path(&surface, &schedule, 0, OFFSET_M).unwrap();
    let worst = path
        .points_in_trachea
        .iter()
        .map(|p| (p.z - halfpipe_z(R, p.y).unwrap() - OFFSET_M).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-4, "{:.3} mm", worst * 1e3);
}

fn path(index: usize, ys: impl Iterator<Item = f64>, dz: f64) -> PlannedPath {
    PlannedPath {
        index,
        x_m: 0.002,
        points_in_trachea: ys
            .map(|y| Point3::new(0.002, y, halfpipe_z(R, y).unwrap() + dz))
            .collect(),
    }
}

#[test]
fn self_supervision_rmse() {
    let surface = fit_trachea(&trachea_cloud(5), "poly55", true).unwrap();
    let schedule = cut_schedule(&extent(), 6, &surface).unwrap();
    let a = plan_path(&surface, &schedule, 1, OFFSET_M).unwrap();
    assert_eq!(path_rmse_m(&a, &a).unwrap(), 0.0);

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
    let b = plan_path(&surface6, &schedule, 1, OFFSET_M).unwrap();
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
