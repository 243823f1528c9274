//! Singular and boundary configurations: wrist (sin q5 = 0), shoulder (wrist point on the
//! shoulder cylinder), elbow at full extension, and unreachable poses.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::pose::pose_distance;
use carina_kinematics::{ArmModel, KinematicsError};
use common::*;
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, PI};

fn all_reproduce(arm: &ArmModel, q: &[f64; 6]) -> Vec<[f64; 6]> {
    let pose = arm.fk_flange(q);
    let sols = arm.ik_all_near_flange(&pose, q);
    assert!(!sols.is_empty(), "no solution for {q:?}");
    for s in &sols {
        assert!(s.iter().all(|v| v.is_finite()), "{s:?}");
        let (dt, dr) = pose_distance(&arm.fk_flange(s), &pose);
        assert!(dt < 1e-9 && dr < 1e-9, "{q:?} → {s:?}: {dt:e} m {dr:e} rad");
    }
    sols
}

#[test]
fn wrist_singularity_takes_q6_from_the_current_joints() {
    for arm in [ur10e(), ur5()] {
        for q5 in [0.0, PI, -PI] {
            let q = [0.4, -1.1, 1.3, -0.7, q5, 1.9];
            let sols = all_reproduce(&arm, &q);
            // On the singular shoulder branch both wrist branches coincide and q6 is the hint.
            let singular: Vec<_> = sols.iter().filter(|s| s[4].sin().abs() < 1e-9).collect();
            assert!(!singular.is_empty() && singular.len() <= 2, "{sols:?}");
            assert!(
                singular.iter().all(|s| (s[5] - q[5]).abs() < 1e-12),
                "{sols:?}"
            );
            let near = arm.ik_nearest_flange(&arm.fk_flange(&q), &q).unwrap();
            assert!(max_angle_diff(&near, &q) < 1e-9, "{near:?} vs {q:?}");
            // Another current q6 gives a different but equally valid solution.
            let mut other = q;
            other[5] = -0.5;
            let s = arm.ik_nearest_flange(&arm.fk_flange(&q), &other).unwrap();
            assert!((s[5] + 0.5).abs() < 1e-12);
            let (dt, dr) = pose_distance(&arm.fk_flange(&s), &arm.fk_flange(&q));
            assert!(dt < 1e-9 && dr < 1e-9);
        }
    }
}

#[test]
fn elbow_at_full_extension_gives_merged_branches() {
    let arm = ur10e();
    let q = [0.2, -0.6, 0.0, 0.9, 1.1, -0.3];
    let sols = all_reproduce(&arm, &q);
    assert!(
        sols.iter().any(|s| max_angle_diff(s, &q) < 1e-6),
        "{sols:?}"
    );
    let same_branch = |s: &&[f64; 6]| (s[0] - q[0]).abs() < 1e-3 && (s[4] - q[4]).abs() < 1e-3;
    // The two elbow branches of this shoulder/wrist branch merged into one.
    assert_eq!(sols.iter().filter(same_branch).count(), 1, "{sols:?}");
    // Push the flange 1 mm further out along the stretched arm: this branch can no longer
    // reach it (other branches place the elbow elsewhere and may).
    let mut pose = arm.fk_flange(&q);
    let links = arm.chain().link_poses(&q).unwrap();
    let dir = (links[4].translation.vector - links[2].translation.vector).normalize();
    pose.translation.vector += dir * 1e-3;
    let sols = arm.ik_all_near_flange(&pose, &q);
    assert_eq!(sols.iter().filter(same_branch).count(), 0, "{sols:?}");
    for s in &sols {
        let (dt, dr) = pose_distance(&arm.fk_flange(s), &pose);
        assert!(dt < 1e-9 && dr < 1e-9);
    }
    // Far beyond the reach of every branch: an Unreachable error.
    let far = carina_core::Pose::translation(2.0, 0.0, 0.5);
    let e = arm.ik_nearest_flange(&far, &q).unwrap_err();
    assert!(matches!(e, KinematicsError::Unreachable { .. }), "{e}");
}

#[test]
fn shoulder_boundary_and_inside_the_shoulder_cylinder() {
    for arm in [ur10e(), ur5()] {
        let dh = arm.dh();
        // q2..q4 chosen so that the wrist point lies in the plane of joints 1 and 2: ρ = d4.
        let q3: f64 = 0.8;
        let q2 = ((dh.a2 + dh.a3 * q3.cos()) / (dh.a3 * q3.sin())).atan();
        let q = [0.3, q2, q3, -q2 - q3, 0.7, 0.2];
        let sols = all_reproduce(&arm, &q);
        assert!(
            sols.iter().any(|s| max_angle_diff(s, &q) < 1e-6),
            "{sols:?}"
        );
        // A flange pose whose wrist point is on the base axis is unreachable (ρ < d4).
        let pose = carina_core::Pose::translation(0.0, 0.0, 0.5 + dh.d6);
        let e = arm
            .ik_nearest_flange(&pose, &[0.0; 6])
            .unwrap_err()
            .to_string();
        assert!(e.contains("shoulder cylinder"), "{e}");
    }
}

#[test]
fn far_and_non_finite_poses_are_unreachable() {
    let arm = ur5();
    let far = carina_core::Pose::translation(3.0, 0.0, 0.0);
    let e = arm
        .ik_nearest_flange(&far, &[0.0; 6])
        .unwrap_err()
        .to_string();
    assert!(e.contains("beyond the elbow's reach"), "{e}");
    let nan = carina_core::Pose::translation(f64::NAN, 0.0, 0.0);
    assert!(arm.ik_all_flange(&nan).is_empty());
    assert!(arm.ik_nearest_flange(&nan, &[0.0; 6]).is_err());
    // A current configuration outside the limits is rejected, naming the joint.
    let e = arm
        .ik_nearest_flange(&arm.fk_flange(&[0.0; 6]), &[0.0, 0.0, 4.0, 0.0, 0.0, 0.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("elbow_joint"), "{e}");
}

#[test]
fn nearest_branch_prefers_the_current_turn() {
    let arm = ur10e();
    // The same pose reached with q1 and q1 + 2π: the nearest keeps the caller's turn.
    let q = [5.5, -1.2, 1.4, -1.5, -1.6, -5.9];
    let near = arm.ik_nearest_flange(&arm.fk_flange(&q), &q).unwrap();
    assert!(
        (near[0] - 5.5).abs() < 1e-9 && (near[5] + 5.9).abs() < 1e-9,
        "{near:?}"
    );
    let all = arm.ik_all_flange(&arm.fk_flange(&q));
    assert!(all.iter().all(|s| s.iter().all(|v| v.abs() <= PI + 1e-12)));
    // Weighted selection: shifting the weights never returns a non-solution.
    let mut arm = arm;
    arm.set_ik_weights([10.0, 10.0, 1.0, 0.1, 0.1, 0.1])
        .unwrap();
    let s = arm
        .ik_nearest_flange(&arm.fk_flange(&q), &[0.0, -FRAC_PI_2, 0.0, 0.0, 0.0, 0.0])
        .unwrap();
    let (dt, _) = pose_distance(&arm.fk_flange(&s), &arm.fk_flange(&q));
    assert!(dt < 1e-9);
    assert!(arm.set_ik_weights([0.0; 6]).is_err());
    let _ = Vector3::<f64>::zeros();
}
