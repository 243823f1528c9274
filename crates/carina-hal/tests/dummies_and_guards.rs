//! The dummies pass the conformance suite; the guards refuse what they must.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::CameraIntrinsics;
use carina_core::{
    ForwardKinematics, JointLimits, JointState, Pose, RgbdFrame, Trajectory, TrajectoryPoint,
};
use carina_hal::conformance::{self, ConformanceConfig};
use carina_hal::dummy::{
    DummyArm, DummyCamera, DummyCautery, DummyGripper, ManualClock, ScriptedSupervisor,
};
use carina_hal::guard::{JointLimitGuard, WorkspaceBox, WorkspaceGuard};
use carina_hal::{Arm, Cautery, Clock, Decision, HalError, MotionId, MotionStatus, Result, safety};
use nalgebra::{Isometry3, Translation3};
use std::sync::Arc;
use std::time::Duration;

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

fn arm(clock: Arc<ManualClock>) -> DummyArm {
    DummyArm::new("test", limits(), vec![0.0; 3], clock).unwrap()
}

fn line(q0: [f64; 3], q1: [f64; 3], duration_s: f64) -> Trajectory {
    let n = 10;
    Trajectory {
        points: (0..=n)
            .map(|k| {
                let a = k as f64 / n as f64;
                TrajectoryPoint {
                    time_from_start_s: a * duration_s,
                    positions_rad: (0..3).map(|j| q0[j] + a * (q1[j] - q0[j])).collect(),
                    velocities_rad_per_s: (0..3).map(|j| (q1[j] - q0[j]) / duration_s).collect(),
                }
            })
            .collect(),
    }
}

#[test]
fn dummies_pass_the_conformance_suite() {
    let clock = Arc::new(ManualClock::new());
    let cfg = ConformanceConfig::default();
    conformance::check_clock(&*clock).unwrap();
    conformance::check_arm(&arm(clock.clone()), &*clock, &cfg).unwrap();
    conformance::check_cautery(&DummyCautery::new(50.0), &cfg).unwrap();
    conformance::check_gripper(&DummyGripper::new(0.04), &cfg).unwrap();
    let k = CameraIntrinsics {
        width_px: 4,
        height_px: 2,
        fx_px: 3.0,
        fy_px: 3.0,
        cx_px: 2.0,
        cy_px: 1.0,
    };
    let frame = RgbdFrame::new(vec![[9; 3]; 8], vec![0.5; 8], k, Pose::identity(), 0.0).unwrap();
    conformance::check_camera(&DummyCamera::new(frame, clock.clone())).unwrap();
}

/// An arm that ignores stop(): the suite must catch it, or the suite proves nothing.
struct NoStopArm(DummyArm);
impl Arm for NoStopArm {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.0.joint_limits()
    }
    fn joint_state(&self) -> Result<JointState> {
        self.0.joint_state()
    }
    fn send_trajectory(&self, t: &Trajectory) -> Result<MotionId> {
        self.0.send_trajectory(t)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        self.0.motion_status(id)
    }
    fn stop(&self) -> Result<()> {
        Ok(())
    }
}

#[test]
fn conformance_catches_an_arm_that_ignores_stop() {
    let clock = Arc::new(ManualClock::new());
    let err = conformance::check_arm(
        &NoStopArm(arm(clock.clone())),
        &*clock,
        &ConformanceConfig::default(),
    )
    .unwrap_err();
    assert_eq!(err.check, "arm.stop", "{err}");
}

/// An arm that reports Stopped after stop() but finishes the motion anyway.
struct LyingStopArm {
    inner: DummyArm,
    stopped: std::sync::atomic::AtomicBool,
}
impl Arm for LyingStopArm {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.inner.joint_limits()
    }
    fn joint_state(&self) -> Result<JointState> {
        self.inner.joint_state()
    }
    fn send_trajectory(&self, t: &Trajectory) -> Result<MotionId> {
        self.stopped
            .store(false, std::sync::atomic::Ordering::SeqCst);
        self.inner.send_trajectory(t)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        if self.stopped.load(std::sync::atomic::Ordering::SeqCst) {
            return Ok(MotionStatus::Stopped);
        }
        self.inner.motion_status(id)
    }
    fn stop(&self) -> Result<()> {
        self.stopped
            .store(true, std::sync::atomic::Ordering::SeqCst);
        Ok(())
    }
}

#[test]
fn conformance_catches_an_arm_that_reports_stopped_but_goes_on() {
    let clock = Arc::new(ManualClock::new());
    let lying = LyingStopArm {
        inner: arm(clock.clone()),
        stopped: Default::default(),
    };
    let err = conformance::check_arm(&lying, &*clock, &ConformanceConfig::default()).unwrap_err();
    assert_eq!(err.check, "arm.stop", "{err}");
    assert!(err.message.contains("% of the move"), "{err}");
}

#[test]
fn dummy_arm_follows_the_trajectory_in_clock_time() {
    let clock = Arc::new(ManualClock::new());
    let a = arm(clock.clone());
    let id = a
        .send_trajectory(&line([0.0; 3], [0.2, 0.0, -0.2], 1.0))
        .unwrap();
    clock.sleep(Duration::from_millis(500));
    let q = a.joint_state().unwrap().positions_rad;
    assert!(
        (q[0] - 0.1).abs() < 1e-12 && (q[2] + 0.1).abs() < 1e-12,
        "{q:?}"
    );
    assert!(matches!(
        a.motion_status(id).unwrap(),
        MotionStatus::Running { .. }
    ));
    clock.sleep(Duration::from_millis(600));
    assert_eq!(a.motion_status(id).unwrap(), MotionStatus::Succeeded);
}

#[test]
fn joint_guard_names_the_position_limit() {
    let clock = Arc::new(ManualClock::new());
    let g = JointLimitGuard::new(arm(clock));
    let err = g
        .send_trajectory(&line([0.0; 3], [0.0, 1.2, 0.0], 10.0))
        .unwrap_err();
    match &err {
        HalError::JointPositionLimit { joint, .. } => assert_eq!(joint, "j2"),
        other => panic!("wrong error {other:?}"),
    }
    assert!(err.to_string().contains("j2"));
}

#[test]
fn joint_guard_names_the_velocity_limit() {
    let clock = Arc::new(ManualClock::new());
    let g = JointLimitGuard::new(arm(clock.clone()));
    // 0.8 rad in 1 s > 0.5 rad/s.
    let err = g
        .send_trajectory(&line([0.0; 3], [0.0, 0.0, 0.8], 1.0))
        .unwrap_err();
    assert!(
        matches!(&err, HalError::JointVelocityLimit { joint, .. } if joint == "j3"),
        "{err:?}"
    );
    // Nothing reached the arm.
    clock.sleep(Duration::from_secs(2));
    assert_eq!(g.joint_state().unwrap().positions_rad, vec![0.0; 3]);
    // Slow enough passes.
    g.send_trajectory(&line([0.0; 3], [0.0, 0.0, 0.8], 2.0))
        .unwrap();
}

/// Planar kinematics for the guard test: tool at (j1, j2, j3) metres.
struct Cartesian;
impl ForwardKinematics for Cartesian {
    fn dof(&self) -> usize {
        3
    }
    fn base_from_tcp(&self, q: &[f64]) -> Pose {
        Isometry3::from_parts(Translation3::new(q[0], q[1], q[2]), Default::default())
    }
}

#[test]
fn workspace_guard_names_the_axis_and_the_speed_cap() {
    let clock = Arc::new(ManualClock::new());
    let world_from_base =
        Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.5), Default::default());
    let bx = WorkspaceBox {
        min_m: [-0.5, -0.5, 0.2],
        max_m: [0.5, 0.5, 1.0],
    };
    let g =
        WorkspaceGuard::new(arm(clock), Cartesian, world_from_base, bx).with_max_tool_speed(0.1);
    // z = 0.5 + q3; q3 = -0.4 puts the tool at z = 0.1 < 0.2.
    let err = g
        .send_trajectory(&line([0.0; 3], [0.0, 0.0, -0.4], 10.0))
        .unwrap_err();
    assert!(
        matches!(err, HalError::Workspace { axis: 'z', .. }),
        "{err:?}"
    );
    // 0.3 m in 1 s exceeds the 0.1 m/s tool speed cap; 6 s is fine.
    let err = g
        .send_trajectory(&line([0.0; 3], [0.3, 0.0, 0.0], 1.0))
        .unwrap_err();
    assert!(matches!(err, HalError::ToolSpeed { .. }), "{err:?}");
    g.send_trajectory(&line([0.0; 3], [0.3, 0.0, 0.0], 6.0))
        .unwrap();
}

#[test]
fn stop_all_switches_cautery_off_and_stops_arms() {
    let clock = Arc::new(ManualClock::new());
    let a = arm(clock.clone());
    let c = DummyCautery::new(50.0);
    c.set_power_w(24.0).unwrap();
    let id = a
        .send_trajectory(&line([0.0; 3], [0.4, 0.0, 0.0], 2.0))
        .unwrap();
    clock.sleep(Duration::from_millis(100));
    let r: Result<()> = safety::guarded(&c, &[&a], || Err(HalError::Fault("collision".into())));
    assert!(r.is_err());
    assert_eq!(c.power_w().unwrap(), 0.0);
    assert_eq!(a.motion_status(id).unwrap(), MotionStatus::Stopped);
}

#[test]
fn scripted_supervisor_rejects_when_exhausted() {
    use carina_hal::{CutReview, Supervisor};
    let s = ScriptedSupervisor::new([Decision::Approve]);
    let path = carina_core::CutPath {
        frame: carina_core::Frame::Trachea,
        frame_from_tip: vec![],
        speed_m_per_s: 0.002,
        power_w: 24.0,
    };
    let r = CutReview {
        cycle: 0,
        path: &path,
        self_supervision_rmse_m: None,
        threshold_m: 0.002,
        executed_cut_rmse_m: None,
        executed_cut_threshold_m: 0.0005,
    };
    assert_eq!(s.review_cut(&r), Decision::Approve);
    assert!(matches!(s.review_cut(&r), Decision::Reject { .. }));
}
