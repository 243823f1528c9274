//! Tracking accuracy of the physical UR10e and the effect of injected calibration errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_core::Pose;
use carina_core::scene::{JointModel, PoseError, Scene};
use carina_hal::MotionStatus;
use carina_kinematics::{CartesianLineSpec, cartesian_line, joint_trajectory};
use carina_sim::{ArmId, SimCell};
use nalgebra::{Point3, Translation3, Vector3};

use carina_kinematics::q6;

/// Steps until the motion is terminal (bounded); returns its status.
fn run(cell: &mut SimCell, id: carina_hal::MotionId, max_s: f64) -> MotionStatus {
    let n = (max_s / cell.dt_s()) as u64;
    for _ in 0..n {
        cell.step().unwrap();
        let st = cell.motion_status(ArmId::Ur10e, id).unwrap();
        if st.is_terminal() {
            return st;
        }
    }
    cell.motion_status(ArmId::Ur10e, id).unwrap()
}

fn distance_to_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let s = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * s)).norm()
}

/// A settled model_1 cell and the UR10e's tcp line of `length_m` along world +y from where it
/// stands (the default Cartesian spec: 2 mm/s): `(cell, start, end, trajectory)`, the poses
/// in the arm's base frame.
fn line_along_y(scene: &Scene, length_m: f64) -> (SimCell, Pose, Pose, carina_core::Trajectory) {
    let mut cell = SimCell::from_scene(scene).unwrap();
    cell.step_n(24).unwrap();
    let kin = cell.kinematics(ArmId::Ur10e).clone();
    let q0 = q6(cell.actual_q(ArmId::Ur10e));
    let start = kin.fk(&q0);
    let d_base = cell
        .world_from_base(ArmId::Ur10e)
        .inverse_transform_vector(&(Vector3::y() * length_m));
    let end = Translation3::from(d_base) * start;
    let traj = cartesian_line(&kin, &start, &end, &q0, &CartesianLineSpec::default()).unwrap();
    (cell, start, end, traj)
}

/// The tip's worst perpendicular deviation from the 20 mm line at 2 mm/s and its final error
/// (m), with the joints moved by `joints`.
fn line_errors(joints: JointModel) -> (f64, f64) {
    let mut scene = common::scene("model_1");
    scene.sim.joints = joints;
    let (mut cell, start, end, traj) = line_along_y(&scene, 0.020);
    let world_from_base = cell.world_from_base(ArmId::Ur10e);
    assert!(
        (traj.duration_s() - 10.0).abs() < 0.05,
        "{}",
        traj.duration_s()
    );
    let a: Point3<f64> = (world_from_base * start).translation.vector.into();
    let b: Point3<f64> = (world_from_base * end).translation.vector.into();
    cell.record_tip_track(true);
    let id = cell.send_trajectory(ArmId::Ur10e, &traj).unwrap();
    let st = run(&mut cell, id, 15.0);
    assert_eq!(st, MotionStatus::Succeeded);
    let track = cell.tip_track();
    assert!(track.len() > 2000);
    let max_dev = track
        .iter()
        .map(|(_, p)| distance_to_segment(p, &a, &b))
        .fold(0.0, f64::max);
    let end_err = (track.last().unwrap().1 - b).norm();
    println!(
        "FIGURE tracking: {joints:?} joints, 20 mm line at 2 mm/s, dt {:.5} s, {} substeps: max perpendicular deviation {:.4} mm, final error {:.4} mm over {} samples",
        cell.dt_s(),
        scene.sim.substeps,
        max_dev * 1e3,
        end_err * 1e3,
        track.len()
    );
    assert!(cell.events().is_empty(), "{:?}", cell.events());
    (max_dev, end_err)
}

/// #17's fidelity bound: the tip within 0.02 mm of the 2 mm/s line under both joint models.
#[test]
fn cartesian_line_at_2_mm_per_s_stays_within_0_02_mm() {
    for joints in [JointModel::Kinematic, JointModel::Dynamic] {
        let (max_dev, end_err) = line_errors(joints);
        assert!(
            max_dev < 2e-5,
            "{joints:?}: max deviation {:.4} mm",
            max_dev * 1e3
        );
        assert!(
            end_err < 2e-5,
            "{joints:?}: final error {:.4} mm",
            end_err * 1e3
        );
        if joints == JointModel::Dynamic {
            // Tracking error exists (the multibody is physical, not placed).
            assert!(max_dev > 1e-8);
        }
    }
}

/// The workflow's bookkeeping: the camera sees a world point `p` in its true optical frame;
/// the workflow maps it back with the *estimated* `world_from_camera` (estimated calibration,
/// measured UR5 joints) and sends the UR10e there. Returns (miss vector = actual tip − p,
/// expected miss direction × 1 mm).
fn reach_seen_point(scene: &Scene) -> (Vector3<f64>, Vector3<f64>) {
    let mut cell = SimCell::from_scene(scene).unwrap();
    cell.step_n(24).unwrap();
    let kin = cell.kinematics(ArmId::Ur10e).clone();
    let q0 = q6(cell.actual_q(ArmId::Ur10e));
    let world_from_base = cell.world_from_base(ArmId::Ur10e);
    let tip0 = world_from_base * kin.fk(&q0);
    // The point: 10 mm beside the current tip.
    let p: Point3<f64> = (tip0.translation.vector + Vector3::new(0.0, 0.01, -0.005)).into();
    let p_in_camera = cell.actual_world_from_camera().inverse_transform_point(&p);
    let p_est = cell.estimated_world_from_camera() * p_in_camera;
    let calib = cell.estimated_calibration();
    let target_world = Pose::from_parts(Translation3::from(p_est.coords), tip0.rotation);
    let target_base = calib.world_from_ur10e_base.inverse() * target_world;
    let q1 = kin.ik_nearest(&target_base, &q0).unwrap();
    let limits = cell.joint_limits(ArmId::Ur10e).clone();
    let traj = joint_trajectory(&[q0.to_vec(), q1.to_vec()], &limits, 0.008).unwrap();
    let id = cell.send_trajectory(ArmId::Ur10e, &traj).unwrap();
    assert_eq!(run(&mut cell, id, 10.0), MotionStatus::Succeeded);
    let tip: Point3<f64> = cell.tip_world().translation.vector.into();
    let t = cell.true_calibration();
    let e = &scene.errors;
    let expected = t.world_from_ur5_base.rotation * Vector3::from(e.ur5_from_ur10e.translation_m)
        + cell.actual_world_from_camera().rotation * Vector3::from(e.hand_eye.translation_m);
    (tip - p, expected)
}

#[test]
fn a_1_mm_calibration_error_moves_the_tip_1_mm_in_its_direction() {
    let base = common::scene("model_1");
    let (miss0, _) = reach_seen_point(&base);
    println!(
        "FIGURE calibration: no error: miss {:.4} mm",
        miss0.norm() * 1e3
    );
    assert!(miss0.norm() < 1e-4, "{miss0:?}");

    let mut reg = base.clone();
    reg.errors.ur5_from_ur10e = PoseError {
        translation_m: [0.001, 0.0, 0.0],
        rotation_rad: [0.0; 3],
    };
    let (miss, expected) = reach_seen_point(&reg);
    println!(
        "FIGURE calibration: ur5_from_ur10e +1 mm x (UR5 base frame): miss {:.4} mm along [{:.3}, {:.3}, {:.3}], expected [{:.3}, {:.3}, {:.3}] mm",
        miss.norm() * 1e3,
        miss.x * 1e3,
        miss.y * 1e3,
        miss.z * 1e3,
        expected.x * 1e3,
        expected.y * 1e3,
        expected.z * 1e3
    );
    assert!((miss.norm() - 1e-3).abs() < 1e-4, "{miss:?}");
    assert!((miss - expected).norm() < 1e-4, "{miss:?} vs {expected:?}");

    let mut he = base.clone();
    he.errors.hand_eye = PoseError {
        translation_m: [0.0, 0.001, 0.0],
        rotation_rad: [0.0; 3],
    };
    let (miss, expected) = reach_seen_point(&he);
    println!(
        "FIGURE calibration: hand-eye +1 mm y (camera frame): miss {:.4} mm along [{:.3}, {:.3}, {:.3}], expected [{:.3}, {:.3}, {:.3}] mm",
        miss.norm() * 1e3,
        miss.x * 1e3,
        miss.y * 1e3,
        miss.z * 1e3,
        expected.x * 1e3,
        expected.y * 1e3,
        expected.z * 1e3
    );
    assert!((miss.norm() - 1e-3).abs() < 1e-4, "{miss:?}");
    assert!((miss - expected).norm() < 1e-4, "{miss:?} vs {expected:?}");
}

/// Tip positions, one per step, of the UR10e following `traj`: as a trajectory, or servoed
/// every step to its next sample with (or without) the sample's velocity as feed-forward.
fn follow(scene: &Scene, traj: &carina_core::Trajectory, servo: Option<bool>) -> Vec<Point3<f64>> {
    let mut cell = SimCell::from_scene(scene).unwrap();
    cell.step_n(24).unwrap();
    cell.record_tip_track(true);
    let dt = cell.dt_s();
    let n = (traj.duration_s() / dt).ceil() as u64 + 24;
    match servo {
        None => {
            cell.send_trajectory(ArmId::Ur10e, traj).unwrap();
            cell.step_n(n).unwrap();
        }
        Some(feed_forward) => {
            for k in 1..=n {
                let (q, qd) = traj.sample_state(k as f64 * dt).unwrap();
                let qd = if feed_forward { qd } else { vec![0.0; 6] };
                cell.servo(ArmId::Ur10e, &q, &qd).unwrap();
                cell.step().unwrap();
            }
        }
    }
    cell.tip_track().iter().map(|(_, p)| *p).collect()
}

/// How far (m) the tip servoed every step to the trajectory's next sample strays from the
/// tip following the trajectory itself, with and without velocity feed-forward.
fn servo_vs_trajectory(joints: JointModel) -> (f64, f64) {
    let mut scene = common::scene("model_1");
    scene.sim.joints = joints;
    let (_, _, _, traj) = line_along_y(&scene, 0.010);
    let reference = follow(&scene, &traj, None);
    let worst = |track: &[Point3<f64>]| {
        track
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    };
    let with_ff = worst(&follow(&scene, &traj, Some(true)));
    let without = worst(&follow(&scene, &traj, Some(false)));
    eprintln!(
        "{joints:?} joints: servoed tip vs trajectory tip, worst over the move: {:.4} mm with velocity feed-forward, {:.4} mm without",
        with_ff * 1e3,
        without * 1e3
    );
    (with_ff, without)
}

#[test]
fn a_servoed_arm_with_velocity_feed_forward_follows_as_a_trajectory_does() {
    // Feed-forward is a property of the dynamic joint servo.
    let (with_ff, without) = servo_vs_trajectory(JointModel::Dynamic);
    assert!(with_ff < 0.01e-3, "{with_ff} m");
    assert!(with_ff < without, "{with_ff} vs {without} m");
    // The kinematic joints take each set-point itself: servoed or not, the same tip.
    let (with_ff, without) = servo_vs_trajectory(JointModel::Kinematic);
    assert!(
        with_ff < 0.01e-3 && without < 0.01e-3,
        "{with_ff} / {without} m"
    );
}
