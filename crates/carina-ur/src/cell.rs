//! The hardware cell from `cell.toml`: both arms connected and wrapped in the safety guards,
//! the cautery, the gripper and the capture camera; and `hw check`.

use crate::camera::CaptureCamera;
use crate::config::{CellConfig, GripperConfig, RobotConfig};
use crate::guard::{CutSpeedGuard, cut_speed_guard};
use crate::io::{DigitalOutputGripper, ManualGripper, UrCautery};
use crate::robot::{LinkConfig, RobotReport, UrRobot, inspect};
use crate::{Result, UrError};
use carina_core::{ForwardKinematics, JointLimits, Pose};
use carina_hal::guard::{JointLimitGuard, WorkspaceBox, WorkspaceGuard};
use carina_hal::{Cautery, Gripper};
use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Duration;

/// Shared forward kinematics (the guards take it by value).
#[derive(Clone)]
pub struct SharedFk(pub Arc<dyn ForwardKinematics>);

impl ForwardKinematics for SharedFk {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn base_from_tcp(&self, q_rad: &[f64]) -> Pose {
        self.0.base_from_tcp(q_rad)
    }
}

/// A UR arm behind every host-side check: cut speed (cautery on), workspace box and tool
/// speed, joint limits and joint speed cap, in that order.
pub type GuardedArm =
    CutSpeedGuard<WorkspaceGuard<JointLimitGuard<Arc<UrRobot>>, SharedFk>, SharedFk>;

fn limits(prefix: &str, vel_deg: [f64; 6], effort: [f64; 6], elbow_deg: f64) -> JointLimits {
    let names = [
        "shoulder_pan",
        "shoulder_lift",
        "elbow",
        "wrist_1",
        "wrist_2",
        "wrist_3",
    ];
    JointLimits {
        names: names
            .iter()
            .map(|n| format!("{prefix}_{n}_joint"))
            .collect(),
        lower_rad: (0..6)
            .map(|i| {
                if i == 2 {
                    -elbow_deg.to_radians()
                } else {
                    -2.0 * PI
                }
            })
            .collect(),
        upper_rad: (0..6)
            .map(|i| {
                if i == 2 {
                    elbow_deg.to_radians()
                } else {
                    2.0 * PI
                }
            })
            .collect(),
        max_velocity_rad_per_s: vel_deg.iter().map(|v| v.to_radians()).collect(),
        max_acceleration_rad_per_s2: vec![5.0; 6],
        max_effort_nm: effort.to_vec(),
    }
}

/// UR10e joint limits (Universal_Robots_ROS2_Description).
pub fn ur10e_limits() -> JointLimits {
    limits(
        "ur10e",
        [120.0, 120.0, 180.0, 180.0, 180.0, 180.0],
        [330.0, 330.0, 150.0, 54.0, 54.0, 54.0],
        180.0,
    )
}

/// UR5 joint limits.
pub fn ur5_limits() -> JointLimits {
    limits(
        "ur5",
        [180.0; 6],
        [150.0, 150.0, 150.0, 28.0, 28.0, 28.0],
        180.0,
    )
}

/// `limits` with every joint speed capped at `cap_rad_per_s`.
pub fn capped(mut limits: JointLimits, cap_rad_per_s: f64) -> JointLimits {
    for v in &mut limits.max_velocity_rad_per_s {
        *v = v.min(cap_rad_per_s);
    }
    limits
}

/// The link settings of one robot of the cell.
pub fn link_config(
    name: &str,
    r: &RobotConfig,
    cfg: &CellConfig,
    limits: JointLimits,
    owns_cell_outputs: bool,
) -> LinkConfig {
    let mut l = LinkConfig::new(
        name,
        r.rtde_addr(),
        r.dashboard_addr(),
        r.script_addr(),
        limits,
        cfg.cautery.output,
    );
    l.watchdog = cfg.safety.watchdog();
    l.state_timeout = cfg.safety.state_timeout();
    l.owned_outputs = if owns_cell_outputs {
        let mut v = vec![cfg.cautery.output];
        if let GripperConfig::DigitalOutput { output, .. } = &cfg.gripper {
            v.push(*output);
        }
        v
    } else {
        Vec::new()
    };
    l
}

/// Wraps a connected robot in the guards the cell's safety table asks for.
pub fn guard_arm(
    robot: Arc<UrRobot>,
    fk: Arc<dyn ForwardKinematics>,
    world_from_base: Pose,
    cfg: &CellConfig,
    cautery: Arc<dyn Cautery>,
) -> GuardedArm {
    let s = &cfg.safety;
    let limits = capped(
        carina_hal::Arm::joint_limits(&robot),
        s.max_joint_speed_rad_per_s,
    );
    let joint = JointLimitGuard::with_limits(robot, limits);
    let ws = WorkspaceGuard::new(
        joint,
        SharedFk(Arc::clone(&fk)),
        world_from_base,
        WorkspaceBox {
            min_m: s.workspace_min_m,
            max_m: s.workspace_max_m,
        },
    )
    .with_max_tool_speed(s.max_tool_speed_m_per_s);
    cut_speed_guard(ws, SharedFk(fk), cautery, s.max_cut_speed_m_per_s)
}

/// The connected, guarded cell.
pub struct UrCell {
    /// The UR10e (cautery arm), guarded.
    pub ur10e: GuardedArm,
    /// The UR5 (camera arm), guarded.
    pub ur5: GuardedArm,
    /// The cautery (on the UR10e controller's output).
    pub cautery: Arc<UrCautery>,
    /// The gripper.
    pub gripper: Box<dyn Gripper>,
    /// The camera.
    pub camera: CaptureCamera,
}

impl UrCell {
    /// Connects both robots and starts their control programs. `*_fk` map joints to
    /// `base_from_tcp` of each arm (from `carina-kinematics`).
    pub fn connect(
        cfg: &CellConfig,
        ur10e_fk: Arc<dyn ForwardKinematics>,
        ur5_fk: Arc<dyn ForwardKinematics>,
    ) -> Result<Self> {
        let r10 = &cfg.robots.ur10e;
        let r5 = &cfg.robots.ur5;
        let ur10e = Arc::new(UrRobot::connect(link_config(
            "ur10e",
            r10,
            cfg,
            ur10e_limits(),
            true,
        ))?);
        let ur5 = Arc::new(UrRobot::connect(link_config(
            "ur5",
            r5,
            cfg,
            ur5_limits(),
            false,
        ))?);
        let cautery = Arc::new(UrCautery::new(
            Arc::clone(&ur10e),
            cfg.cautery.output,
            cfg.cautery.power_w,
        ));
        let gripper: Box<dyn Gripper> = match &cfg.gripper {
            GripperConfig::Manual { max_retraction_m } => {
                Box::new(ManualGripper::terminal(*max_retraction_m))
            }
            GripperConfig::DigitalOutput { output, stroke_m } => Box::new(
                DigitalOutputGripper::new(Arc::clone(&ur10e), *output, *stroke_m),
            ),
        };
        let mut camera = CaptureCamera::new(
            &cfg.camera.dir,
            cfg.camera.command.clone(),
            Duration::from_secs_f64(cfg.camera.timeout_s),
            cfg.camera.scale,
            true,
        )?;
        if let Some(hand_eye) = &cfg.camera.ur5_flange_from_camera {
            // The UR5's own FK is base_from_tcp; the hand-eye pose is taken from the flange, so
            // the UR5 kinematics passed here must have no tool (tcp = flange).
            let robot = Arc::clone(&ur5);
            let fk = Arc::clone(&ur5_fk);
            let world_from_base = r5.base.to_pose();
            let flange_from_camera = hand_eye.to_pose();
            camera = camera.with_pose_source(Box::new(move || {
                let q = carina_hal::Arm::joint_state(&*robot)
                    .map_err(|e| UrError::Fault(format!("ur5 joints for the camera pose: {e}")))?
                    .positions_rad;
                Ok(world_from_base * fk.base_from_tcp(&q) * flange_from_camera)
            }))?;
        }
        let c: Arc<dyn Cautery> = cautery.clone();
        Ok(Self {
            ur10e: guard_arm(ur10e, ur10e_fk, r10.base.to_pose(), cfg, Arc::clone(&c)),
            ur5: guard_arm(ur5, ur5_fk, r5.base.to_pose(), cfg, c),
            cautery,
            gripper,
            camera,
        })
    }
}

/// `hw check`: versions, modes and joint states of both robots, without moving anything.
pub fn check(cfg: &CellConfig, timeout: Duration) -> Vec<(String, Result<RobotReport>)> {
    [("ur10e", &cfg.robots.ur10e), ("ur5", &cfg.robots.ur5)]
        .into_iter()
        .map(|(n, r)| {
            (
                n.to_string(),
                inspect(r.rtde_addr(), r.dashboard_addr(), timeout),
            )
        })
        .collect()
}

/// Formats one `hw check` report.
pub fn format_report(name: &str, r: &RobotReport) -> String {
    use crate::robot::state::{robot_mode_name, runtime_state_name, safety_mode_name};
    let s = &r.state;
    let q: Vec<String> = s.actual_q.iter().map(|v| format!("{:.4}", v)).collect();
    let p = s.actual_tcp_pose.0;
    format!(
        "{name}: {} | controller {} | dashboard robot mode {}, safety {}, program running {}\n  rtde: robot_mode {} safety_mode {} runtime {}\n  actual_q [rad]: [{}]\n  actual_TCP_pose [m, rotvec]: [{:.4}, {:.4}, {:.4}, {:.4}, {:.4}, {:.4}]\n  digital outputs: {:#06x}",
        r.polyscope_version,
        r.controller_version,
        r.robot_mode,
        r.safety_status,
        r.program_running,
        robot_mode_name(s.robot_mode),
        safety_mode_name(s.safety_mode),
        runtime_state_name(s.runtime_state),
        q.join(", "),
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        s.digital_outputs
    )
}
