//! Joint-space and Cartesian trajectory parameterization.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::{Pose, Trajectory};
use carina_kinematics::{CartesianLineSpec, cartesian_line, joint_trajectory};
use common::*;
use nalgebra::{Translation3, UnitQuaternion, Vector3};

/// Max |velocity| / limit and max |Δvelocity/Δt| / limit over all samples and joints.
fn limit_ratios(t: &Trajectory, vmax: &[f64], amax: &[f64]) -> (f64, f64) {
    let mut rv: f64 = 0.0;
    let mut ra: f64 = 0.0;
    for (i, p) in t.points.iter().enumerate() {
        for j in 0..vmax.len() {
            rv = rv.max(p.velocities_rad_per_s[j].abs() / vmax[j]);
            if i > 0 {
                let prev = &t.points[i - 1];
                let dt = p.time_from_start_s - prev.time_from_start_s;
                ra = ra.max(
                    (p.velocities_rad_per_s[j] - prev.velocities_rad_per_s[j]).abs() / dt / amax[j],
                );
            }
        }
    }
    (rv, ra)
}

#[test]
fn joint_trajectory_respects_limits_and_visits_waypoints() {
    let arm = ur10e();
    let l = arm.limits().clone();
    let w = vec![
        vec![0.0, -1.5, 1.5, -1.5, -1.5, 0.0],
        vec![1.0, -1.0, 2.0, -1.0, -1.2, 0.5],
        vec![1.0, -1.0, 2.0, -1.0, -1.2, 0.5],
        vec![-0.5, -2.0, 1.0, -2.5, -1.0, 3.0],
    ];
    let dt = 0.002;
    let t = joint_trajectory(&w, &l, dt).unwrap();
    t.validate(6).unwrap();
    let (rv, ra) = limit_ratios(
        &t,
        &l.max_velocity_rad_per_s,
        &l.max_acceleration_rad_per_s2,
    );
    assert!(
        rv <= 1.0 + 1e-9 && ra <= 1.0 + 1e-6,
        "velocity ratio {rv}, acceleration ratio {ra}"
    );
    // Some joint saturates its velocity or acceleration (time-optimal for the straight lines).
    assert!(rv > 0.99 || ra > 0.99, "{rv} {ra}");
    let first = &t.points[0];
    let last = t.points.last().unwrap();
    assert_eq!(first.positions_rad, w[0]);
    assert!(
        last.positions_rad
            .iter()
            .zip(&w[3])
            .all(|(a, b)| (a - b).abs() < 1e-12)
    );
    assert!(
        first
            .velocities_rad_per_s
            .iter()
            .chain(&last.velocities_rad_per_s)
            .all(|v| v.abs() < 1e-12)
    );
    // The arm stops at waypoint 1: a sample lies within ½ a dt² of it.
    let closest = t
        .points
        .iter()
        .map(|p| {
            p.positions_rad
                .iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest < 0.5 * 2.0 * std::f64::consts::PI * dt * dt + 1e-12,
        "{closest}"
    );
    // Samples are all within the position limits.
    assert!(
        t.points
            .iter()
            .all(|p| l.position_violation(&p.positions_rad).is_none())
    );
}

#[test]
fn single_joint_move_has_the_trapezoid_duration() {
    let arm = ur10e();
    let l = arm.limits().clone();
    let (v, a) = (
        l.max_velocity_rad_per_s[0],
        l.max_acceleration_rad_per_s2[0],
    );
    // 3 rad on the base joint: cruise phase reached (v²/a = 1.047 rad < 3 rad).
    let t = joint_trajectory(
        &[vec![0.0; 6], vec![3.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
        &l,
        0.01,
    )
    .unwrap();
    let expect = 3.0 / v + v / a;
    assert!(
        (t.duration_s() - expect).abs() < 1e-12,
        "{} vs {expect}",
        t.duration_s()
    );
    // 0.5 rad: triangular, 2 √(d/a).
    let t = joint_trajectory(
        &[vec![0.0; 6], vec![0.5, 0.0, 0.0, 0.0, 0.0, 0.0]],
        &l,
        0.01,
    )
    .unwrap();
    assert!((t.duration_s() - 2.0 * (0.5 / a).sqrt()).abs() < 1e-12);
    // Synchronized: joints move proportionally (a straight line in joint space).
    let t = joint_trajectory(
        &[vec![0.0; 6], vec![1.0, 0.5, 0.0, 0.0, 0.0, -2.0]],
        &l,
        0.01,
    )
    .unwrap();
    for p in &t.points {
        assert!((p.positions_rad[1] - 0.5 * p.positions_rad[0]).abs() < 1e-12);
        assert!((p.positions_rad[5] + 2.0 * p.positions_rad[0]).abs() < 1e-12);
    }
    // The Arm convenience wrapper uses the arm's limits.
    let t2 = arm
        .joint_trajectory(&[[0.0; 6], [3.0, 0.0, 0.0, 0.0, 0.0, 0.0]], 0.01)
        .unwrap();
    assert!((t2.duration_s() - expect).abs() < 1e-12);
    // One waypoint: a single sample at rest.
    let t = joint_trajectory(&[vec![0.0; 6]], &l, 0.01).unwrap();
    assert_eq!(t.points.len(), 1);
}

#[test]
fn joint_trajectory_rejects_bad_waypoints() {
    let l = ur5().limits().clone();
    let e = joint_trajectory(
        &[vec![0.0; 6], vec![0.0, 0.0, 3.5, 0.0, 0.0, 0.0]],
        &l,
        0.01,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sample 1") && e.contains("elbow_joint"), "{e}");
    let e = joint_trajectory(&[vec![0.0; 5]], &l, 0.01)
        .unwrap_err()
        .to_string();
    assert!(e.contains("waypoints[0]"), "{e}");
    assert!(joint_trajectory(&[], &l, 0.01).is_err());
    assert!(joint_trajectory(&[vec![0.0; 6]], &l, -1.0).is_err());
}

fn start_q() -> [f64; 6] {
    [0.0, -1.3, 1.6, -1.9, -1.5, 0.3]
}

fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let s = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (a + s * ab - p).norm()
}

#[test]
fn cartesian_line_is_straight_at_the_commanded_speed() {
    let arm = ur10e_with_cautery();
    let q0 = start_q();
    let a = arm.fk(&q0);
    let b = Translation3::new(0.02, 0.005, -0.003) * a;
    let spec = CartesianLineSpec {
        speed_m_per_s: 0.002,
        dt_s: 0.008,
        ..Default::default()
    };
    let t = cartesian_line(&arm, &a, &b, &q0, &spec).unwrap();
    let length = (b.translation.vector - a.translation.vector).norm();
    assert!(
        (t.duration_s() - length / 0.002).abs() < 1e-12,
        "{}",
        t.duration_s()
    );
    assert_eq!(t.points.len(), (t.duration_s() / 0.008).ceil() as usize + 1);
    assert!(
        t.points[0]
            .positions_rad
            .iter()
            .zip(&q0)
            .all(|(x, y)| (x - y).abs() < 1e-9)
    );
    let (pa, pb) = (a.translation.vector, b.translation.vector);
    let mut worst_dev: f64 = 0.0;
    let mut worst_rot: f64 = 0.0;
    let mut worst_speed_err: f64 = 0.0;
    let mut worst_qd_err: f64 = 0.0;
    for (i, p) in t.points.iter().enumerate() {
        let q: [f64; 6] = p.positions_rad.clone().try_into().unwrap();
        let pose = arm.fk(&q);
        worst_dev = worst_dev.max(distance_to_segment(&pose.translation.vector, &pa, &pb));
        worst_rot = worst_rot.max(pose.rotation.angle_to(&a.rotation));
        // Along-line progress = speed × time.
        let s = (pose.translation.vector - pa).norm();
        worst_speed_err = worst_speed_err.max((s - 0.002 * p.time_from_start_s).abs());
        if i > 0 {
            let prev = &t.points[i - 1];
            let dt = p.time_from_start_s - prev.time_from_start_s;
            for j in 0..6 {
                let fd = (p.positions_rad[j] - prev.positions_rad[j]) / dt;
                let mid = 0.5 * (p.velocities_rad_per_s[j] + prev.velocities_rad_per_s[j]);
                worst_qd_err = worst_qd_err.max((fd - mid).abs());
            }
        }
    }
    eprintln!(
        "line: deviation {worst_dev:.2e} m, rotation {worst_rot:.2e} rad, progress {worst_speed_err:.2e} m, qd vs FD {worst_qd_err:.2e} rad/s"
    );
    assert!(worst_dev < 1e-9, "{worst_dev}");
    assert!(worst_rot < 1e-9, "{worst_rot}");
    assert!(worst_speed_err < 1e-9, "{worst_speed_err}");
    assert!(worst_qd_err < 1e-6, "{worst_qd_err}");
    let l = arm.limits();
    let (rv, _) = limit_ratios(
        &t,
        &l.max_velocity_rad_per_s,
        &l.max_acceleration_rad_per_s2,
    );
    assert!(rv < 1.0);
}

#[test]
fn cartesian_line_slerps_orientation() {
    let arm = ur10e_with_cautery();
    let q0 = start_q();
    let a = arm.fk(&q0);
    let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3);
    let b = Pose::from_parts(
        Translation3::from(a.translation.vector + Vector3::new(0.0, 0.004, 0.0)),
        rot * a.rotation,
    );
    let spec = CartesianLineSpec {
        speed_m_per_s: 0.002,
        max_angular_speed_rad_per_s: 0.1,
        dt_s: 0.01,
        ..Default::default()
    };
    let t = cartesian_line(&arm, &a, &b, &q0, &spec).unwrap();
    // 0.3 rad at 0.1 rad/s dominates 4 mm at 2 mm/s.
    assert!((t.duration_s() - 3.0).abs() < 1e-12);
    let mid = t
        .points
        .iter()
        .find(|p| (p.time_from_start_s - 1.5).abs() < 1e-9)
        .unwrap();
    let q: [f64; 6] = mid.positions_rad.clone().try_into().unwrap();
    let expect = a.rotation.slerp(&b.rotation, 0.5);
    assert!(arm.fk(&q).rotation.angle_to(&expect) < 1e-9);
}

#[test]
fn cartesian_line_failures_name_the_sample() {
    let mut arm = ur10e_with_cautery();
    let q0 = start_q();
    let a = arm.fk(&q0);
    let spec = CartesianLineSpec {
        dt_s: 0.05,
        ..Default::default()
    };
    // Unreachable: 3 m away.
    let far = Translation3::new(3.0, 0.0, 0.0) * a;
    let fast = CartesianLineSpec {
        speed_m_per_s: 0.5,
        dt_s: 2.0,
        max_joint_step_rad: 100.0,
        ..spec
    };
    let e = cartesian_line(&arm, &a, &far, &q0, &fast)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sample") && e.contains("unreachable"), "{e}");
    // Branch jump guard.
    let b = Translation3::new(0.01, 0.0, 0.0) * a;
    let tight = CartesianLineSpec {
        max_joint_step_rad: 1e-7,
        ..spec
    };
    let e = cartesian_line(&arm, &a, &b, &q0, &tight)
        .unwrap_err()
        .to_string();
    assert!(e.contains("branch jump") && e.contains("sample 1"), "{e}");
    // Velocity limits (scaled down).
    arm.set_velocity_limits([1e-4; 6]).unwrap();
    let e = cartesian_line(&arm, &a, &b, &q0, &spec)
        .unwrap_err()
        .to_string();
    assert!(e.contains("exceeds the limit"), "{e}");
    assert!(arm.set_velocity_limits([100.0; 6]).is_err());
    // q_start that does not realize the start pose.
    let e = cartesian_line(&arm, &b, &a, &q0, &spec)
        .unwrap_err()
        .to_string();
    assert!(e.contains("q_start"), "{e}");
    // Bad speed.
    let e = cartesian_line(
        &arm,
        &a,
        &b,
        &q0,
        &CartesianLineSpec {
            speed_m_per_s: 0.0,
            ..spec
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("speed_m_per_s"), "{e}");
}
