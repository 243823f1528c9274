//! Refusals and faults: the plate, joint limits, collisions; no ablation after a fault.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_core::{Trajectory, TrajectoryPoint};
use carina_hal::{Arm, Cautery, Clock, HalError, MotionStatus};
use carina_kinematics::joint_trajectory;
use carina_sim::{ArmId, SimArm, SimBackend, SimEvent};
use carina_tissue::Material;
use nalgebra::{Translation3, Vector3};
use std::time::Duration;

fn two_point(q0: &[f64], q1: &[f64], duration_s: f64) -> Trajectory {
    let v: Vec<f64> = q0
        .iter()
        .zip(q1)
        .map(|(a, b)| (b - a) / duration_s)
        .collect();
    Trajectory {
        points: vec![
            TrajectoryPoint {
                time_from_start_s: 0.0,
                positions_rad: q0.to_vec(),
                velocities_rad_per_s: v.clone(),
            },
            TrajectoryPoint {
                time_from_start_s: duration_s,
                positions_rad: q1.to_vec(),
                velocities_rad_per_s: v,
            },
        ],
    }
}

#[test]
fn a_tool_pose_below_the_plate_and_a_joint_limit_are_refused_by_name() {
    let b = SimBackend::from_scene(&common::scene("model_1")).unwrap();
    let (kin, wfb, q0, plate_z) = b.with_cell(|c| {
        (
            c.kinematics(ArmId::Ur10e).clone(),
            c.world_from_base(ArmId::Ur10e),
            c.actual_q(ArmId::Ur10e).to_vec(),
            c.plate_top_z_m(),
        )
    });
    let mut q = [0.0; 6];
    q.copy_from_slice(&q0);
    let tip_w = wfb * kin.fk(&q);
    let below = Translation3::new(0.0, 0.0, plate_z - 0.01 - tip_w.translation.z) * tip_w;
    let q1 = kin.ik_nearest(&(wfb.inverse() * below), &q).unwrap();
    let limits = b.ur10e.joint_limits();
    // Slow enough for the tool speed cap, so the workspace floor is what refuses it.
    let mut slow = limits.clone();
    slow.max_velocity_rad_per_s
        .iter_mut()
        .for_each(|v| *v /= 10.0);
    slow.max_acceleration_rad_per_s2
        .iter_mut()
        .for_each(|v| *v /= 10.0);
    let t = joint_trajectory(&[q0.clone(), q1.to_vec()], &slow, 0.008).unwrap();
    let e = b.ur10e.send_trajectory(&t).unwrap_err();
    assert!(matches!(e, HalError::Workspace { axis: 'z', .. }), "{e}");
    let mut over = q0.clone();
    over[2] = limits.upper_rad[2] + 0.1;
    let e = b
        .ur10e
        .send_trajectory(&two_point(&q0, &over, 60.0))
        .unwrap_err();
    assert!(e.to_string().contains("elbow_joint"), "{e}");
}

#[test]
fn an_arm_driven_into_the_plate_faults_names_the_cause_and_nothing_is_ablated_after() {
    let b = SimBackend::from_scene(&common::scene("model_1")).unwrap();
    // Unguarded, so the physics has to catch it.
    let arm = SimArm::new(b.cell(), ArmId::Ur10e);
    let q0 = arm.joint_state().unwrap().positions_rad;
    // A straight line from home to 3 cm below the plate top, 0.15 m before the tissue: the
    // tool meets the plate on the way.
    let (kin, wfb, plate_z) = b.with_cell(|c| {
        (
            c.kinematics(ArmId::Ur10e).clone(),
            c.world_from_base(ArmId::Ur10e),
            c.plate_top_z_m(),
        )
    });
    let mut q = [0.0; 6];
    q.copy_from_slice(&q0);
    let tip_w = wfb * kin.fk(&q);
    let to = Vector3::new(-0.15, 0.0, plate_z - 0.03) - tip_w.translation.vector;
    let below = Translation3::from(to) * tip_w;
    let spec = carina_kinematics::CartesianLineSpec {
        speed_m_per_s: 0.1,
        ..Default::default()
    };
    let down = kin
        .cartesian_line(&kin.fk(&q), &(wfb.inverse() * below), &q, &spec)
        .unwrap();
    let id = arm.send_trajectory(&down).unwrap();
    b.cautery.set_power_w(24.0).unwrap();
    let mut status = MotionStatus::Running { progress: 0.0 };
    for _ in 0..200 {
        b.clock.sleep(Duration::from_millis(20));
        status = arm.motion_status(id).unwrap();
        if status.is_terminal() {
            break;
        }
    }
    let MotionStatus::Faulted { reason } = status else {
        panic!("expected a fault, got {status:?}")
    };
    println!("fault: {reason}");
    assert!(
        reason.contains("collision") && reason.contains("plate"),
        "{reason}"
    );
    assert_eq!(b.cautery.power_w().unwrap(), 0.0);
    assert!(b.cautery.set_power_w(24.0).is_err());
    assert!(arm.send_trajectory(&two_point(&q0, &q0, 1.0)).is_err());
    let q_fault = arm.joint_state().unwrap().positions_rad;
    let before = b.with_cell(|c| c.tissue().volume_mm3(Material::Air));
    b.clock.sleep(Duration::from_secs(1));
    let after = b.with_cell(|c| c.tissue().volume_mm3(Material::Air));
    assert_eq!(before, after, "tissue changed after the fault");
    let q_later = arm.joint_state().unwrap().positions_rad;
    let drift = q_fault
        .iter()
        .zip(&q_later)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(drift < 0.05, "arm kept moving {drift} rad after the fault");
    b.with_cell(|c| {
        assert!(c.events().iter().any(|e| matches!(
            e,
            SimEvent::Fault {
                arm: ArmId::Ur10e,
                ..
            }
        )));
    });
    let _ = Vector3::<f64>::zeros();
}
