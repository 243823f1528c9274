//! The hardware cell from `cell.toml`: both arms connected and wrapped in the safety guards,
//! the cautery, the gripper and the capture camera; and `hw check`.

use crate::camera::CaptureCamera;
use crate::config::{CellConfig, ControllerConfig, GripperConfig};
use crate::digital_out::{DigitalOutputGripper, ManualGripper, UrCautery};
use crate::gripper::CommandGripper;
use crate::robot::{KinematicsReport, LinkConfig, RobotReport, UrRobot, inspect, read_state};
use crate::{Result, UrError};
use carina_core::{ForwardKinematics, JointLimits, Pose};
use carina_hal::guard::{self, CutSpeedLimit, GuardLimits, WorkspaceBox, capped};
use carina_hal::{Cautery, Gripper};
use carina_kinematics::ArmModel;
use std::sync::Arc;
use std::time::Duration;

/// Shared forward kinematics (the guards take it by value, one copy per rule).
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

/// A UR arm behind hal's guard stack (the simulated cell's order): joint limits and the
/// joint speed cap, the workspace box and tool speed, the cut speed while the cautery is on.
pub type GuardedArm = guard::GuardedArm<Arc<UrRobot>, SharedFk>;

/// The link settings of one robot of the cell.
pub fn link_config(
    name: &str,
    r: &ControllerConfig,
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
        cfg.outputs.cautery,
    );
    l.watchdog = cfg.safety.watchdog();
    l.state_timeout = cfg.safety.state_timeout();
    l.owned_outputs = if owns_cell_outputs {
        let mut v = vec![cfg.outputs.cautery];
        if let GripperConfig::DigitalOutput { output, .. } = &cfg.gripper {
            v.push(*output);
        }
        v
    } else {
        Vec::new()
    };
    l
}

/// Wraps a connected robot in the guard stack the cell's safety table asks for: the robot's
/// joint limits with the joint speed cap, the workspace box and tool speed cap, the cut speed
/// cap while `cautery` is on.
pub fn guard_arm(
    robot: Arc<UrRobot>,
    fk: Arc<dyn ForwardKinematics>,
    world_from_base: Pose,
    cfg: &CellConfig,
    cautery: Arc<dyn Cautery>,
) -> GuardedArm {
    let s = &cfg.safety;
    let limits = GuardLimits {
        joints: capped(
            carina_hal::Arm::joint_limits(&robot),
            s.max_joint_speed_rad_per_s,
        ),
        world_from_base,
        workspace: WorkspaceBox {
            min_m: s.workspace_min_m,
            max_m: s.workspace_max_m,
        },
        max_tool_speed_m_per_s: Some(s.max_tool_speed_m_per_s),
        cut_speed: Some(CutSpeedLimit {
            cautery,
            max_cut_speed_m_per_s: s.max_cut_speed_m_per_s,
        }),
    };
    guard::guard_arm(robot, SharedFk(fk), limits)
}

/// How long the read-only state sample of the connect-time calibration check may take.
const AGREEMENT_READ_TIMEOUT: Duration = Duration::from_secs(3);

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
    /// Connects both robots and starts their control programs. `ur10e` and `ur5` are the arms'
    /// models (loaded from the URDFs of `[procedure]`): their forward kinematics (`base_from_tcp`
    /// — the UR10e's with the tool, the UR5's without one, since the hand-eye pose is taken from
    /// the flange) and their joint limits, which the robots report and the guards enforce.
    /// They should carry the arms' calibrations ([`crate::calibration::calibrated_model`]):
    /// before any program is sent, each robot's `actual_TCP_pose` is compared with its model's
    /// FK of `actual_q`, and a disagreement beyond
    /// [`crate::calibration::MAX_TCP_DISAGREEMENT_M`] refuses the cell.
    pub fn connect(
        cfg: &CellConfig,
        ur10e_model: Arc<ArmModel>,
        ur5_model: Arc<ArmModel>,
    ) -> Result<Self> {
        let r10 = &cfg.robots.ur10e;
        let r5 = &cfg.robots.ur5;
        // Before any program is sent: the host's FK must land where each controller says its
        // tool is.
        for (name, r, model) in [("ur10e", r10, &ur10e_model), ("ur5", r5, &ur5_model)] {
            let (_, state) = read_state(r.rtde_addr(), AGREEMENT_READ_TIMEOUT)?;
            crate::calibration::check_agreement(name, model, &state)?;
        }
        let ur10e = Arc::new(UrRobot::connect(link_config(
            "ur10e",
            r10,
            cfg,
            ur10e_model.limits().clone(),
            true,
        ))?);
        let ur5 = Arc::new(UrRobot::connect(link_config(
            "ur5",
            r5,
            cfg,
            ur5_model.limits().clone(),
            false,
        ))?);
        let cautery = Arc::new(UrCautery::new(
            Arc::clone(&ur10e),
            cfg.outputs.cautery,
            cfg.cautery.power_w,
        ));
        let gripper: Box<dyn Gripper> = match &cfg.gripper {
            GripperConfig::Manual { max_retraction_m } => {
                Box::new(ManualGripper::terminal(*max_retraction_m))
            }
            GripperConfig::DigitalOutput { output, stroke_m } => Box::new(
                DigitalOutputGripper::new(Arc::clone(&ur10e), *output, *stroke_m),
            ),
            GripperConfig::Command {
                command,
                max_retraction_m,
                timeout_s,
            } => Box::new(CommandGripper::new(
                command.clone(),
                *max_retraction_m,
                Duration::from_secs_f64(*timeout_s),
            )),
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
            let fk = Arc::clone(&ur5_model);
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
            ur10e: guard_arm(ur10e, ur10e_model, r10.base.to_pose(), cfg, Arc::clone(&c)),
            ur5: guard_arm(ur5, ur5_model, r5.base.to_pose(), cfg, c),
            cautery,
            gripper,
            camera,
        })
    }
}

/// `hw check`: versions, modes and joint states of both robots, without moving anything; with
/// the arms' URDFs named (`[procedure]`), also their frames and calibration
/// ([`crate::calibration::calibrated_model`]), and a robot whose `actual_TCP_pose` the host's
/// FK misses by more than [`crate::calibration::MAX_TCP_DISAGREEMENT_M`] is an error.
pub fn check(cfg: &CellConfig, timeout: Duration) -> Vec<(String, Result<RobotReport>)> {
    [("ur10e", &cfg.robots.ur10e), ("ur5", &cfg.robots.ur5)]
        .into_iter()
        .map(|(n, r)| {
            let report = inspect(r.rtde_addr(), r.dashboard_addr(), timeout).and_then(|mut rep| {
                if let Some(p) = &cfg.procedure {
                    let urdf = if n == "ur10e" {
                        &p.ur10e_urdf
                    } else {
                        &p.ur5_urdf
                    };
                    rep.kinematics = Some(check_kinematics(n, r, urdf, &rep.state, timeout)?);
                }
                Ok(rep)
            });
            (n.to_string(), report)
        })
        .collect()
}

/// The arm's frames and calibration, and the host FK's agreement with the controller.
fn check_kinematics(
    name: &str,
    r: &ControllerConfig,
    urdf: &std::path::Path,
    state: &crate::robot::RobotState,
    timeout: Duration,
) -> Result<KinematicsReport> {
    let nominal = if name == "ur5" {
        ArmModel::ur5_from_urdf(urdf, None)
    } else {
        ArmModel::ur10e_from_urdf(urdf, None)
    }
    .map_err(|e| UrError::Refused(format!("{name}: {e}")))?;
    let model = crate::calibration::calibrated_model(name, r, &nominal, timeout)?;
    let (disagreement_m, disagreement_rad) =
        crate::calibration::check_agreement(name, &model, state)?;
    Ok(KinematicsReport {
        frames: model
            .frames()
            .map_or_else(|| "-".to_string(), |f| f.to_string()),
        calibration: crate::calibration::describe(&model),
        disagreement_m,
        disagreement_rad,
    })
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
    ) + &match &r.kinematics {
        Some(k) => format!(
            "\n  frames: {}\n  calibration: {}\n  host FK vs actual_TCP_pose: {:.4} mm, {:.4} mrad (at most {:.1} mm)",
            k.frames,
            k.calibration,
            k.disagreement_m * 1e3,
            k.disagreement_rad * 1e3,
            crate::calibration::MAX_TCP_DISAGREEMENT_M * 1e3
        ),
        None => "\n  kinematics: not checked (the cell file's [procedure] names no URDFs)".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn urdf(name: &str) -> PathBuf {
        carina_core::fixtures::urdf_dir().join(name)
    }

    /// The limits the cell enforces are the URDFs', and those are Universal Robots' published
    /// ones (Universal_Robots_ROS2_Description, /work/shared/reference/facts.md): UR10e
    /// 120/120/180/180/180/180 °/s and 330/330/150/54/54/54 N·m, UR5 180 °/s and
    /// 150/150/150/28/28/28 N·m; ±360° (the elbow ±180°).
    #[test]
    fn urdf_joint_limits_are_universal_robots_published_ones() {
        let ur10e = ArmModel::ur10e_from_urdf(urdf("ur10e.urdf"), None).unwrap();
        let ur5 = ArmModel::ur5_from_urdf(urdf("ur5.urdf"), None).unwrap();
        for (model, vel_deg, effort) in [
            (
                &ur10e,
                [120.0, 120.0, 180.0, 180.0, 180.0, 180.0],
                [330.0, 330.0, 150.0, 54.0, 54.0, 54.0],
            ),
            (&ur5, [180.0; 6], [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]),
        ] {
            let l = model.limits();
            for j in 0..6 {
                let deg = l.max_velocity_rad_per_s[j].to_degrees();
                assert!((deg - vel_deg[j]).abs() < 1e-9, "joint {j}: {deg} °/s");
                assert_eq!(l.max_effort_nm[j], effort[j], "joint {j}");
                let range = if j == 2 { 180.0 } else { 360.0 };
                assert!(
                    (l.upper_rad[j].to_degrees() - range).abs() < 1e-9,
                    "joint {j}"
                );
                assert!(
                    (l.lower_rad[j].to_degrees() + range).abs() < 1e-9,
                    "joint {j}"
                );
            }
        }
    }
}
