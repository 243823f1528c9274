//! URDF forward kinematics against an independent DH implementation, tool/mount frames,
//! the gripper's prismatic chain and the Jacobian.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::ForwardKinematics;
use carina_kinematics::{JointKind, UrDh, load_chain, load_fixed_transform};
use common::*;
use nalgebra::{Matrix4, Vector3};

/// Classic DH homogeneous matrix `Rz(θ) Tz(d) Tx(a) Rx(α)`, written out.
fn dh_matrix(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Independent DH chain from the facts table (not the crate's `UrDh::fk`).
fn dh_fk(d: [f64; 6], a: [f64; 6], q: &[f64; 6]) -> Matrix4<f64> {
    let alpha = [
        std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        0.0,
    ];
    (0..6).fold(Matrix4::identity(), |t, i| {
        t * dh_matrix(q[i], d[i], a[i], alpha[i])
    })
}

fn compare(arm: &carina_kinematics::ArmModel, d: [f64; 6], a: [f64; 6], seed: u64) -> f64 {
    let mut rng = rng(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        let q = random_q(&mut rng, arm);
        let m = arm.fk_flange(&q).to_homogeneous();
        let r = dh_fk(d, a, &q);
        let err = (m - r).abs().max();
        worst = worst.max(err);
        assert!(
            err < 1e-9,
            "q = {q:?}: URDF vs DH differ by {err:e}\n{m}\n{r}"
        );
    }
    worst
}

#[test]
fn ur10e_urdf_matches_dh_table() {
    let w = compare(
        &ur10e(),
        [0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655],
        [0.0, -0.6127, -0.57155, 0.0, 0.0, 0.0],
        1,
    );
    eprintln!("UR10e URDF vs DH: max matrix-entry difference {w:.2e}");
}

#[test]
fn ur5_urdf_matches_dh_table() {
    let w = compare(
        &ur5(),
        [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823],
        [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0],
        2,
    );
    eprintln!("UR5 URDF vs DH: max matrix-entry difference {w:.2e}");
}

#[test]
fn dh_parameters_are_read_from_the_urdf() {
    assert_eq!(ur10e().dh(), UrDh::UR10E);
    assert_eq!(ur5().dh(), UrDh::UR5);
    let arm = ur10e();
    assert_eq!(arm.joint_names()[2], "elbow_joint");
    let l = arm.limits();
    assert!((l.upper_rad[2] - std::f64::consts::PI).abs() < 1e-15);
    assert!((l.upper_rad[0] - 2.0 * std::f64::consts::PI).abs() < 1e-15);
    assert!((l.max_velocity_rad_per_s[0] - 120f64.to_radians()).abs() < 1e-12);
    assert_eq!(l.max_effort_nm, vec![330.0, 330.0, 150.0, 54.0, 54.0, 54.0]);
    assert!((l.max_acceleration_rad_per_s2[5] - 2.0 * std::f64::consts::PI).abs() < 1e-12);
    // Loading up to tool0 folds the fixed joint into the flange offset.
    let to_tool0 = carina_kinematics::ArmModel::load(
        urdf_dir().join("ur10e.urdf"),
        "base_link",
        "tool0",
        None,
    )
    .unwrap();
    assert_eq!(to_tool0.dh(), UrDh::UR10E);
}

#[test]
fn cautery_tcp_points_out_of_the_angled_tip() {
    let path = urdf_dir().join("cautery_tool.urdf");
    let flange_from_tcp = load_fixed_transform(&path, "flange", "tcp").unwrap();
    let bend = 20f64.to_radians();
    let expect = Vector3::new(0.025 * bend.sin(), 0.0, 0.25 + 0.025 * bend.cos());
    assert!((flange_from_tcp.translation.vector - expect).norm() < 1e-12);
    let z = flange_from_tcp.rotation * Vector3::z();
    assert!((z - Vector3::new(bend.sin(), 0.0, bend.cos())).norm() < 1e-12);
    // tip_bend → tcp is the 25 mm electrode along its own z; the reverse query inverts.
    let bend_from_tcp = load_fixed_transform(&path, "tip_bend", "tcp").unwrap();
    assert!((bend_from_tcp.translation.vector - Vector3::new(0.0, 0.0, 0.025)).norm() < 1e-12);
    let tcp_from_flange = load_fixed_transform(&path, "tcp", "flange").unwrap();
    assert!(
        (tcp_from_flange * flange_from_tcp)
            .translation
            .vector
            .norm()
            < 1e-12
    );
    // With the tool, the trait's base_from_tcp is the tool tip.
    let arm = ur10e_with_cautery();
    let q = [0.1, -1.2, 1.4, -1.5, -1.6, 0.3];
    let d = (arm.base_from_tcp(&q).translation.vector
        - (arm.fk_flange(&q) * flange_from_tcp).translation.vector)
        .norm();
    assert!(d < 1e-12);
}

#[test]
fn camera_optical_frame_looks_along_the_flange_axis() {
    let path = urdf_dir().join("camera_mount.urdf");
    let flange_from_cam = load_fixed_transform(&path, "flange", "camera_optical").unwrap();
    assert!((flange_from_cam.translation.vector - Vector3::new(-0.045, 0.0, 0.096)).norm() < 1e-12);
    assert!(flange_from_cam.rotation.angle() < 1e-12);
    let arm = carina_kinematics::ArmModel::ur5_from_urdf(urdf_dir().join("ur5.urdf"), Some(&path))
        .unwrap();
    assert_eq!(arm.flange_from_tcp(), flange_from_cam);
}

#[test]
fn gripper_stage_is_one_prismatic_joint() {
    let chain = load_chain(
        urdf_dir().join("gripper.urdf"),
        "gripper_base",
        "grip_point",
    )
    .unwrap();
    assert_eq!(chain.dof(), 1);
    let stage = chain.moving_joints().next().unwrap();
    assert_eq!(stage.kind, JointKind::Prismatic);
    let lim = stage.limit.unwrap();
    assert_eq!((lim.lower, lim.upper), (0.0, 0.04));
    let p0 = chain.fk(&[0.0]).translation.vector;
    let p1 = chain.fk(&[0.03]).translation.vector;
    assert!((p1 - p0 - Vector3::new(0.03, 0.0, 0.0)).norm() < 1e-15);
    let j = chain.jacobian(&[0.01]).unwrap();
    assert_eq!(j.ncols(), 1);
    assert!((j[(0, 0)] - 1.0).abs() < 1e-15);
    assert!(
        load_fixed_transform(
            urdf_dir().join("gripper.urdf"),
            "gripper_base",
            "grip_point"
        )
        .is_err()
    );
}

#[test]
fn jacobian_matches_finite_differences() {
    let arm = ur10e_with_cautery();
    let mut rng = rng(3);
    for _ in 0..50 {
        let q = random_q(&mut rng, &arm);
        let jac = arm.jacobian_tcp(&q).unwrap();
        let h = 1e-6;
        for k in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let (tp, tm) = (arm.fk(&qp), arm.fk(&qm));
            let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
            assert!(
                (jac.fixed_view::<3, 1>(0, k) - v).norm() < 1e-7,
                "linear column {k}"
            );
            assert!(
                (jac.fixed_view::<3, 1>(3, k) - w).norm() < 1e-7,
                "angular column {k}"
            );
        }
    }
}

#[test]
fn link_poses_follow_the_chain() {
    let arm = ur10e();
    let q = [0.3, -1.0, 1.2, 0.4, -0.8, 2.0];
    let poses = arm.chain().link_poses(&q).unwrap();
    let names = arm.chain().link_names();
    assert_eq!(names.len(), poses.len());
    assert_eq!(names[0], "base_link");
    assert_eq!(*names.last().unwrap(), "wrist_3_link");
    assert_eq!(*poses.last().unwrap(), arm.fk_flange(&q));
    // The shoulder sits d1 above the base whatever q1 is.
    assert!((poses[1].translation.vector - Vector3::new(0.0, 0.0, 0.1807)).norm() < 1e-15);
}
