//! The one guard stack (`guard::guard_arm`): joint limits outermost, then the workspace box
//! and tool speed, then the cut speed next to the arm; what it refuses and in which order.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::{ForwardKinematics, JointLimits, Pose, Trajectory, TrajectoryPoint};
use carina_hal::dummy::{DummyArm, DummyCautery, ManualClock};
use carina_hal::guard::{CutSpeedLimit, GuardLimits, WorkspaceBox, capped, guard_arm};
use carina_hal::{Arm, Cautery, HalError};
use std::sync::Arc;

/// Three prismatic joints along x, y, z: the tool point is `q` (m).
#[derive(Clone)]
struct Cartesian;

impl ForwardKinematics for Cartesian {
    fn dof(&self) -> usize {
        3
    }
    fn base_from_tcp(&self, q: &[f64]) -> Pose {
        Pose::translation(q[0], q[1], q[2])
    }
}

fn limits() -> JointLimits {
    JointLimits {
        names: (1..=3).map(|i| format!("j{i}")).collect(),
        lower_rad: vec![-1.0; 3],
        upper_rad: vec![1.0; 3],
        max_velocity_rad_per_s: vec![0.5; 3],
        max_acceleration_rad_per_s2: vec![2.0; 3],
        max_effort_nm: vec![10.0; 3],
    }
}

fn line(q1: [f64; 3], duration_s: f64) -> Trajectory {
    let n = 10;
    Trajectory {
        points: (0..=n)
            .map(|k| {
                let a = k as f64 / n as f64;
                TrajectoryPoint {
                    time_from_start_s: a * duration_s,
                    positions_rad: q1.iter().map(|q| a * q).collect(),
                    velocities_rad_per_s: q1.iter().map(|q| q / duration_s).collect(),
                }
            })
            .collect(),
    }
}

fn stack(
    cautery: Arc<DummyCautery>,
    cut_cap: Option<f64>,
) -> carina_hal::guard::GuardedArm<DummyArm, Cartesian> {
    let clock = Arc::new(ManualClock::new());
    let arm = DummyArm::new("test", limits(), vec![0.0; 3], clock).unwrap();
    let c: Arc<dyn Cautery> = cautery;
    guard_arm(
        arm,
        Cartesian,
        GuardLimits {
            joints: capped(limits(), 0.2),
            world_from_base: Pose::identity(),
            workspace: WorkspaceBox {
                min_m: [-0.5; 3],
                max_m: [0.5; 3],
            },
            max_tool_speed_m_per_s: Some(0.3),
            cut_speed: cut_cap.map(|max_cut_speed_m_per_s| CutSpeedLimit {
                cautery: c,
                max_cut_speed_m_per_s,
            }),
        },
    )
}

#[test]
fn the_stack_reports_the_capped_limits_and_checks_joints_first() {
    let arm = stack(Arc::new(DummyCautery::new(50.0)), Some(0.01));
    assert_eq!(arm.joint_limits().max_velocity_rad_per_s, vec![0.2; 3]);
    // Outside the joint range and the workspace box at once: the joint limit is reported.
    let e = arm
        .send_trajectory(&line([1.5, 0.0, 0.0], 10.0))
        .unwrap_err();
    assert!(matches!(e, HalError::JointPositionLimit { .. }), "{e}");
    // Inside the joint range, outside the box.
    let e = arm
        .send_trajectory(&line([0.8, 0.0, 0.0], 10.0))
        .unwrap_err();
    assert!(matches!(e, HalError::Workspace { axis: 'x', .. }), "{e}");
    // Above the capped joint speed (0.2 rad/s) though within the arm's own (0.5).
    let e = arm
        .send_trajectory(&line([0.3, 0.0, 0.0], 1.0))
        .unwrap_err();
    assert!(matches!(e, HalError::JointVelocityLimit { .. }), "{e}");
}

#[test]
fn the_cut_speed_applies_only_while_the_cautery_is_on() {
    let cautery = Arc::new(DummyCautery::new(50.0));
    let arm = stack(cautery.clone(), Some(0.01));
    // 0.1 m in 5 s = 20 mm/s: within the tool speed cap, above the cut speed.
    let fast = line([0.1, 0.0, 0.0], 5.0);
    cautery.set_power_w(24.0).unwrap();
    let e = arm.send_trajectory(&fast).unwrap_err();
    assert!(
        matches!(e, HalError::ToolSpeed { limit_m_per_s, .. } if limit_m_per_s == 0.01),
        "{e}"
    );
    cautery.set_power_w(0.0).unwrap();
    arm.send_trajectory(&fast).unwrap();
    // Without a cut speed cap the stack takes it with the cautery on.
    let cautery = Arc::new(DummyCautery::new(50.0));
    let arm = stack(cautery.clone(), None);
    cautery.set_power_w(24.0).unwrap();
    arm.send_trajectory(&fast).unwrap();
}
