//! Shared helpers of the integration tests: a fake controller with the UR10e model and a link.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use carina_kinematics::ArmModel;
use carina_ur::digital_out::{DigitalOutput, OutputKind};
use carina_ur::fake::{FakeConfig, FakeController};
use carina_ur::robot::{LinkConfig, UrRobot};
use std::f64::consts::FRAC_PI_2;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

pub const CAUTERY: DigitalOutput = DigitalOutput {
    kind: OutputKind::Standard,
    index: 0,
};
pub const GRIPPER: DigitalOutput = DigitalOutput {
    kind: OutputKind::Standard,
    index: 1,
};
pub const HOME: [f64; 6] = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];

pub fn repo() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

pub fn ur10e_kinematics() -> Arc<ArmModel> {
    let r = repo();
    Arc::new(
        ArmModel::ur10e_from_urdf(
            r.join("urdf/ur10e.urdf"),
            Some(&r.join("urdf/cautery_tool.urdf")),
        )
        .expect("ur10e urdf"),
    )
}

pub fn fake() -> FakeController {
    fake_with(FakeConfig::default())
}

/// A UR10e controller at [`HOME`] with the URDF model's kinematics and joint speed limits;
/// `cfg` sets the rest.
pub fn fake_with(cfg: FakeConfig) -> FakeController {
    let arm = FakeConfig::for_arm(ur10e_kinematics(), HOME).expect("fake calibration");
    let own_kinematics = cfg.kinematics.is_some();
    FakeController::start(FakeConfig {
        kinematics: cfg.kinematics.or(arm.kinematics),
        // A test that brings its own kinematics brings no calibration with them.
        kinematics_info: if own_kinematics {
            cfg.kinematics_info
        } else {
            cfg.kinematics_info.or(arm.kinematics_info)
        },
        tcp_offset: if own_kinematics {
            cfg.tcp_offset
        } else {
            arm.tcp_offset
        },
        initial_q: HOME,
        max_qd: arm.max_qd,
        ..cfg
    })
    .expect("fake controller")
}

/// The UR10e's joint limits, from its URDF (what the cell enforces).
pub fn ur10e_limits() -> carina_core::JointLimits {
    ur10e_kinematics().limits().clone()
}

pub fn link(f: &FakeController) -> LinkConfig {
    let mut l = LinkConfig::new(
        "ur10e",
        f.rtde_addr(),
        f.dashboard_addr(),
        f.script_addr(),
        ur10e_limits(),
        CAUTERY,
    );
    l.owned_outputs = vec![CAUTERY, GRIPPER];
    // Lenient for a loaded 2-core test machine; the fault tests stay well past these.
    l.state_timeout = Duration::from_millis(250);
    l.watchdog = Duration::from_millis(250);
    l
}

pub fn robot(f: &FakeController) -> Arc<UrRobot> {
    Arc::new(UrRobot::connect(link(f)).expect("connect"))
}

/// Polls `f` until true or the timeout; returns whether it became true.
pub fn wait_until(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    f()
}

/// A constant-speed move of the base joint by `delta` rad over `duration_s`, from `q0`.
pub fn base_ramp(q0: &[f64], delta: f64, duration_s: f64) -> carina_core::Trajectory {
    let n = 100;
    carina_core::Trajectory {
        points: (0..=n)
            .map(|k| {
                let a = k as f64 / n as f64;
                let mut q = q0.to_vec();
                q[0] += delta * a;
                let mut v = vec![0.0; 6];
                v[0] = delta / duration_s;
                carina_core::TrajectoryPoint {
                    time_from_start_s: a * duration_s,
                    positions_rad: q,
                    velocities_rad_per_s: v,
                }
            })
            .collect(),
    }
}
