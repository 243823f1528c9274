//! A UR arm's own calibration (a controller's DH table or a ROS-description calibration YAML)
//! moves the host's FK onto the controller's and the IK follows it; a calibration for another
//! arm, or a malformed file, is refused with the file and field named.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::pose::pose_distance;
use carina_kinematics::calibration::{DhTable, MAX_CALIBRATION_SHIFT_M, flange_shift_m};
use carina_kinematics::{ArmCalibration, ArmModel, KinematicsError, UrDh};
use common::*;
use std::path::Path;

/// Corrections of the size a factory calibration has: tenths of a millimetre and of a
/// milliradian on most parameters, and the large, cancelling `d` offsets of the three parallel
/// axes (joints 2–4) that UR's calibrations are known for.
fn deltas() -> DhTable {
    DhTable {
        theta_rad: [1.3e-4, -2.1e-4, 3.0e-4, -1.7e-4, 2.4e-4, -0.9e-4],
        a_m: [2.0e-5, 3.1e-4, -2.6e-4, 1.5e-5, -2.2e-5, 0.0],
        d_m: [4.0e-5, 0.1172, -0.2491, 0.1318, 1.1e-4, -7.0e-5],
        alpha_rad: [-1.4e-4, 3.3e-4, -2.7e-4, 1.9e-4, -1.1e-4, 0.0],
    }
}

fn calibrated_table(dh: &UrDh) -> DhTable {
    DhTable::nominal(dh).plus(&deltas())
}

#[test]
fn calibrated_fk_is_the_controllers_dh_product_over_10000_joint_vectors() {
    for (arm, dh) in [(ur10e(), UrDh::UR10E), (ur5(), UrDh::UR5)] {
        let table = calibrated_table(&dh);
        let cal = arm.with_dh_calibration(&table, [1, 2, 3, 4, 5, 6]).unwrap();
        let mut r = rng(7);
        let (mut worst, mut moved) = (0.0_f64, 0.0_f64);
        for _ in 0..10_000 {
            let q = random_q(&mut r, &arm);
            let (dt, dr) = pose_distance(&cal.fk_flange(&q), &table.fk(&q));
            worst = worst.max(dt).max(dr);
            moved = moved.max(
                (cal.fk_flange(&q).translation.vector - arm.fk_flange(&q).translation.vector)
                    .norm(),
            );
        }
        eprintln!(
            "{}: calibrated FK vs the DH product: worst {worst:.2e} m|rad over 10,000; the \
             calibration moves the flange up to {:.3} mm",
            arm.chain().source,
            moved * 1e3
        );
        assert!(worst < 1e-9, "calibrated FK deviates by {worst:e}");
        // The corrections are not nothing: the nominal arm is off by more than 0.1 mm.
        assert!(
            moved > 1e-4,
            "calibration moved the flange only {moved:e} m"
        );
        assert!(moved < MAX_CALIBRATION_SHIFT_M, "{moved}");
        // The nominal arm is recovered exactly.
        let back = cal.nominal();
        assert_eq!(back.chain(), arm.chain());
        assert!(back.calibration().is_none());
    }
}

#[test]
fn the_ros_industrial_description_takes_the_same_calibration() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ur10e_ros_industrial.urdf");
    let ros = ArmModel::ur10e_from_urdf(&data, None).unwrap();
    let table = calibrated_table(&UrDh::UR10E);
    let own = ur10e().with_dh_calibration(&table, [0; 6]).unwrap();
    let ros = ros.with_dh_calibration(&table, [0; 6]).unwrap();
    let mut r = rng(8);
    for _ in 0..2_000 {
        let q = random_q(&mut r, &ros);
        let (dt, dr) = pose_distance(&ros.fk_flange(&q), &own.fk_flange(&q));
        assert!(dt < 1e-9 && dr < 1e-9, "{dt:e} {dr:e}");
    }
}

#[test]
fn ik_of_a_calibrated_arm_lands_on_the_calibrated_pose() {
    let arm = ur10e_with_cautery()
        .with_dh_calibration(&calibrated_table(&UrDh::UR10E), [0; 6])
        .unwrap();
    let nominal = arm.nominal();
    let mut r = rng(9);
    let (mut found, mut nominal_miss, mut at_boundary, mut near_singular) = (0, 0.0_f64, 0, 0);
    let n_samples = 2_000;
    for _ in 0..n_samples {
        let q = random_q(&mut r, &arm);
        let target = arm.fk(&q);
        let flange = target * arm.flange_from_tcp().inverse();
        // The hint is the joints a planner would pass: those of the waypoint before, close by.
        let hint: [f64; 6] = std::array::from_fn(|i| q[i] + 0.01);
        let all = arm.ik_all_near_flange(&flange, &hint);
        if arm.ur_ik().solve(&flange, &hint).is_empty() {
            // The pose lies just across a boundary of the nominal closed form (the shoulder
            // cylinder, the elbow's reach): the solution comes from the hint.
            at_boundary += 1;
        }
        assert!(!all.is_empty(), "no solution for {q:?}");
        for s in &all {
            let (dt, dr) = pose_distance(&arm.fk(s), &target);
            assert!(
                dt < 1e-9 && dr < 1e-9,
                "solution {s:?} misses by {dt:e} m {dr:e} rad"
            );
        }
        // Near a singularity (the flange Jacobian's smallest singular value below
        // NEAR_SINGULAR) solutions of the nominal closed form sit next to each other, and a
        // millimetre of calibration may merge or split them: every solution found is exact
        // (above), but the generating one may be missing.
        let sigma_min = arm
            .chain()
            .jacobian(&q)
            .unwrap()
            .svd(false, false)
            .singular_values
            .min();
        if sigma_min < NEAR_SINGULAR {
            near_singular += 1;
            continue;
        }
        if all.iter().any(|s| max_angle_diff(s, &q) < 1e-6) {
            found += 1;
        }
        let near = arm.ik_nearest(&target, &hint).unwrap();
        assert!(max_angle_diff(&near, &q) < 1e-6, "{near:?} vs {q:?}");
        // The nominal IK would have put the tip elsewhere.
        let Ok(n) = nominal.ik_nearest(&target, &hint) else {
            continue;
        };
        nominal_miss =
            nominal_miss.max((arm.fk(&n).translation.vector - target.translation.vector).norm());
    }
    eprintln!(
        "{at_boundary} of {n_samples} poses across a boundary of the nominal closed form, \
         {near_singular} near a singularity"
    );
    assert!(
        found + near_singular == n_samples,
        "the generating joints were among the solutions {found}/{n_samples} times"
    );
    assert!(
        nominal_miss > 1e-4,
        "nominal IK missed by only {nominal_miss:e} m"
    );
}

/// Smallest singular value of the flange Jacobian (m or rad per rad) below which a joint
/// vector counts as near a singularity.
const NEAR_SINGULAR: f64 = 0.02;

/// The ROS description's nominal `default_kinematics.yaml` for the UR10e, in its format.
fn nominal_yaml() -> String {
    let dh = UrDh::UR10E;
    format!(
        "kinematics:\n\
         \x20 shoulder: {{x: 0, y: 0, z: {d1}, roll: 0, pitch: 0, yaw: 0}}\n\
         \x20 upper_arm: {{x: 0, y: 0, z: 0, roll: 1.570796327, pitch: 0, yaw: 0}}\n\
         \x20 forearm: {{x: {a2}, y: 0, z: 0, roll: 0, pitch: 0, yaw: 0}}\n\
         \x20 wrist_1:\n    x: {a3}\n    y: 0\n    z: {d4}\n    roll: 0\n    pitch: 0\n    yaw: 0\n\
         \x20 wrist_2: {{x: 0, y: {md5}, z: -2.458164590756244e-11, roll: 1.570796327, pitch: 0, yaw: 0}}\n\
         \x20 wrist_3: {{x: 0, y: {d6}, z: -2.390480459346185e-11, roll: 1.570796326589793, pitch: 3.141592653589793, yaw: 3.141592653589793}}\n\
         \x20 hash: calib_12788084448423163542\n",
        d1 = dh.d1,
        a2 = dh.a2,
        a3 = dh.a3,
        d4 = dh.d4,
        md5 = -dh.d5,
        d6 = dh.d6
    )
}

#[test]
fn a_ros_calibration_yaml_is_read_and_applied() {
    let arm = ur10e();
    let path = Path::new("ur10e_kinematics.yaml");
    let cal = ArmCalibration::from_yaml_str(&nominal_yaml(), path).unwrap();
    assert!(
        cal.source
            .to_string()
            .contains("calib_12788084448423163542")
    );
    let c = arm.with_calibration(cal).unwrap();
    // The nominal file reproduces the nominal arm (to its 1e-9-rad rounding of π/2).
    let shift = flange_shift_m(arm.chain(), c.chain());
    assert!(shift < 2e-9, "{shift:e}");
    // A calibrated file moves it as the table does.
    let yaml = nominal_yaml().replace("z: 0.17415", "z: 0.17465");
    let c = arm
        .with_calibration(ArmCalibration::from_yaml_str(&yaml, path).unwrap())
        .unwrap();
    let shift = flange_shift_m(arm.chain(), c.chain());
    assert!((shift - 5e-4).abs() < 1e-6, "{shift:e}");
}

fn yaml_error(text: &str) -> String {
    match ArmCalibration::from_yaml_str(text, Path::new("cal.yaml")) {
        Err(e @ KinematicsError::Calibration { .. }) => e.to_string(),
        other => panic!("expected a calibration error, got {other:?}"),
    }
}

#[test]
fn a_malformed_calibration_yaml_names_the_file_and_the_field() {
    let e = yaml_error(&nominal_yaml().replace("  wrist_3:", "  wrist_4:"));
    assert!(e.contains("cal.yaml") && e.contains("wrist_4"), "{e}");
    let e = yaml_error(&nominal_yaml().replace("z: 0.17415", "z: .nan"));
    assert!(e.contains("cal.yaml") && e.contains("wrist_1"), "{e}");
    let e = yaml_error("kinematics: [1, 2]");
    assert!(e.contains("cal.yaml"), "{e}");
    let e = yaml_error(&nominal_yaml().replace(
        "roll: 0, pitch: 0, yaw: 0}\n  upper_arm",
        "roll: 0, pitch: 0}\n  upper_arm",
    ));
    assert!(e.contains("yaw"), "{e}");
}

#[test]
fn a_calibration_for_another_arm_is_refused() {
    let e = ur10e()
        .with_dh_calibration(&calibrated_table(&UrDh::UR5), [0; 6])
        .unwrap_err()
        .to_string();
    assert!(e.contains("is it for this arm model"), "{e}");
    let mut bad = calibrated_table(&UrDh::UR10E);
    bad.d_m[3] = f64::NAN;
    let e = ur10e()
        .with_dh_calibration(&bad, [0; 6])
        .unwrap_err()
        .to_string();
    assert!(e.contains("non-finite"), "{e}");
}

#[test]
fn a_second_calibration_replaces_the_first() {
    let arm = ur10e();
    let once = arm
        .with_dh_calibration(&calibrated_table(&UrDh::UR10E), [0; 6])
        .unwrap();
    let table = DhTable::nominal(&UrDh::UR10E);
    let twice = once.with_dh_calibration(&table, [0; 6]).unwrap();
    assert!(flange_shift_m(arm.chain(), twice.chain()) < 1e-12);
}
