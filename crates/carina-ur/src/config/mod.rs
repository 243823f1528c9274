//! `cell.toml`: the hardware cell. Unknown fields are errors naming the file and the field.
//!
//! The cell shares the scene's configuration types where the two describe the same thing:
//! `[cautery]` is [`CauteryConfig`] (power, cut speed, the kerf/electrode model), and the
//! top-level `[planner]` and `[supervisor]` are [`PlannerConfig`] and [`SupervisorConfig`],
//! written exactly as in a scene (`carina_workflow::ProcedureConfig::from_sections` builds the
//! procedure from these three on both backends). What only hardware has stays here:
//!
//! | table | what |
//! |---|---|
//! | `[robots.ur10e]`, `[robots.ur5]` | controller address and ports, `base` (`world_from_base`), `home_q_rad`, `calibration` (`"controller"`, `"nominal"` or `{ file = "…yaml" }`, [`CalibrationChoice`]) ([`ControllerConfig`]) |
//! | `[safety]` | watchdog, state timeout, joint/tool/cut speed caps, workspace box ([`SafetyConfig`]) |
//! | `[cautery]` | the scene's [`CauteryConfig`]; `power_w` must be the power set on the generator's panel (> 0), `speed_m_per_s` at most `safety.max_cut_speed_m_per_s` |
//! | `[outputs]` | the controller digital outputs the host drives: `cautery = { kind = "standard", index = 0 }` keys the generator ([`OutputsConfig`]) |
//! | `[gripper]` | `mode = "manual"` (a person, prompted), `"digital_output"` (an actuator on its own output) or `"command"` (a stage an external program moves: `command` with `{retraction_m}`, `max_retraction_m`, `timeout_s`) ([`GripperConfig`]) |
//! | `[camera]` | the capture folder, trigger command, timeout, scale, optional hand-eye pose ([`CaptureConfig`]) |
//! | `[planner]` | as in a scene (cuts, offset, pitch, surface model, `tension_per_cut_m`); paper defaults when left out |
//! | `[supervisor]` | as in a scene, but `policy` must be `"interactive"`; left out: interactive with the paper's thresholds |
//! | `[procedure]` | the cell facts `carina trial --backend ur` needs: `tissue_pose`, `ur10e_urdf`, `tool_urdf`, `ur5_urdf`, `grip_x_m`, `gripper_urdf` + `gripper_pose` ([`ProcedureSetup`]); `carina hw check` reads only the URDFs, for the frames and the calibration check |
//!
//! The arms' joint limits come from the URDFs (`procedure.ur10e_urdf`, `procedure.ur5_urdf`),
//! capped at `safety.max_joint_speed_rad_per_s`.

mod validate;

use crate::digital_out::DigitalOutput;
use crate::{Result, UrError};
use carina_core::scene::{
    CauteryConfig, PlannerConfig, PoseConfig, SupervisorConfig, SupervisorPolicy,
};
use serde::{Deserialize, Serialize};
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Address, ports, base pose and home of one controller (`[robots.ur10e]`, `[robots.ur5]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Controller address.
    pub host: IpAddr,
    /// RTDE port.
    #[serde(default = "default_rtde")]
    pub rtde_port: u16,
    /// Dashboard port.
    #[serde(default = "default_dashboard")]
    pub dashboard_port: u16,
    /// Script port (secondary 30002 or real-time 30003).
    #[serde(default = "default_script")]
    pub script_port: u16,
    /// Primary-interface port (30001): the controller's kinematics calibration is read there.
    #[serde(default = "default_primary")]
    pub primary_port: u16,
    /// Which kinematics calibration the host uses for this arm (default: the controller's).
    #[serde(default)]
    pub calibration: CalibrationChoice,
    /// `world_from_base`.
    pub base: PoseConfig,
    /// Home joint configuration (rad).
    pub home_q_rad: [f64; 6],
}

fn default_rtde() -> u16 {
    30004
}
fn default_dashboard() -> u16 {
    29999
}
fn default_script() -> u16 {
    30002
}
fn default_primary() -> u16 {
    30001
}

/// Where the host's kinematics calibration of an arm comes from (`calibration = …` in
/// `[robots.ur10e]` / `[robots.ur5]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum CalibrationChoice {
    /// `"controller"`: read from the controller's primary interface at connect time.
    #[default]
    Controller,
    /// `{ file = "ur10e_calibration.yaml" }`: a calibration YAML in the format of UR's ROS
    /// description (`kinematics_parameters_file`); relative to the cell file.
    File(PathBuf),
    /// `"nominal"`: the URDF's nominal table. The connect-time check still compares host FK
    /// with the controller's pose, so a calibrated arm is refused.
    Nominal,
}

impl ControllerConfig {
    /// RTDE endpoint.
    pub fn rtde_addr(&self) -> SocketAddr {
        SocketAddr::new(self.host, self.rtde_port)
    }
    /// Dashboard endpoint.
    pub fn dashboard_addr(&self) -> SocketAddr {
        SocketAddr::new(self.host, self.dashboard_port)
    }
    /// Script endpoint.
    pub fn script_addr(&self) -> SocketAddr {
        SocketAddr::new(self.host, self.script_port)
    }
    /// Primary-interface endpoint.
    pub fn primary_addr(&self) -> SocketAddr {
        SocketAddr::new(self.host, self.primary_port)
    }
}

/// Both controllers (`[robots]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllersConfig {
    /// The UR10e with the cautery.
    pub ur10e: ControllerConfig,
    /// The UR5 with the camera.
    pub ur5: ControllerConfig,
}

/// Safety limits decided on the host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// The control program's heartbeat watchdog (ms).
    pub watchdog_ms: u64,
    /// Longest gap between state packets before the host declares a fault (ms).
    pub state_timeout_ms: u64,
    /// Joint speed cap below the robot's own limits (rad/s).
    pub max_joint_speed_rad_per_s: f64,
    /// Tool speed cap for any motion (m/s).
    pub max_tool_speed_m_per_s: f64,
    /// Tool speed cap while the cautery is on (m/s); `cautery.speed_m_per_s` may not exceed it.
    pub max_cut_speed_m_per_s: f64,
    /// Workspace box lower corner in the world frame (m); the UR10e tool stays inside.
    pub workspace_min_m: [f64; 3],
    /// Workspace box upper corner (m).
    pub workspace_max_m: [f64; 3],
}

impl SafetyConfig {
    /// The watchdog period.
    pub fn watchdog(&self) -> Duration {
        Duration::from_millis(self.watchdog_ms)
    }
    /// The state timeout.
    pub fn state_timeout(&self) -> Duration {
        Duration::from_millis(self.state_timeout_ms)
    }
}

/// The controller digital outputs the host drives (`[outputs]`), all on the UR10e's
/// controller. A digital-output gripper names its own output in `[gripper]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsConfig {
    /// The output that keys the electrocautery generator (on = cutting at `cautery.power_w`).
    pub cautery: DigitalOutput,
}

/// How the gripper is moved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "mode", rename_all = "snake_case")]
pub enum GripperConfig {
    /// A person moves it when prompted on the terminal (as in the paper).
    Manual {
        /// Travel range (m).
        max_retraction_m: f64,
    },
    /// A two-position actuator on a digital output: on = retracted by `stroke_m`.
    DigitalOutput {
        /// The output.
        output: DigitalOutput,
        /// The actuator's stroke (m).
        stroke_m: f64,
    },
    /// A stage moved by an external program (a motorised stage's command-line tool):
    /// every retraction runs `command` (argv) with `{retraction_m}` replaced by the stage's
    /// new position (m from the initial grip); it exits 0 once the stage stands there.
    Command {
        /// The program and its arguments.
        command: Vec<String>,
        /// Travel range (m).
        max_retraction_m: f64,
        /// How long one move may take (s).
        timeout_s: f64,
    },
}

/// Where captures come from (`[camera]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureConfig {
    /// Folder the captures are written to (relative to the config file).
    pub dir: PathBuf,
    /// Optional command that triggers a capture (argv; `{dir}` is replaced by the folder).
    #[serde(default)]
    pub command: Vec<String>,
    /// How long to wait for a new capture (s).
    pub timeout_s: f64,
    /// Factor from file units to metres (0.001 for Zivid's millimetres).
    #[serde(default = "one")]
    pub scale: f64,
    /// Hand-eye calibration `ur5_flange_from_camera` (optical frame). When set, each capture's
    /// `world_from_camera` is `robots.ur5.base × FK(UR5 joints read over RTDE at the capture) ×
    /// this`, and captures need no `.pose.json` (a camera SDK's export has none). When not set,
    /// every capture must carry its `.pose.json`.
    #[serde(default)]
    pub ur5_flange_from_camera: Option<PoseConfig>,
}

fn one() -> f64 {
    1.0
}

/// The cell facts of the resection procedure (`[procedure]`): where the tissue lies and the
/// arms' models. The procedure's settings are the top-level `[planner]`, `[supervisor]` and
/// `[cautery]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcedureSetup {
    /// `world_from_trachea`: the tissue model's frame (+x along the airway toward the gripper,
    /// +y across, +z up out of the lumen), measured when the model is placed.
    pub tissue_pose: PoseConfig,
    /// The UR10e URDF (relative to the config file); its joint limits are the arm's.
    pub ur10e_urdf: PathBuf,
    /// The cautery tool URDF (relative to the config file); its tip is the tcp.
    pub tool_urdf: PathBuf,
    /// The UR5 URDF (relative to the config file); its joint limits are the arm's.
    pub ur5_urdf: PathBuf,
    /// Where the gripper's jaws hold the tumor along the airway (trachea-frame x of the grip
    /// point, m), measured when it is clamped; the first cut keeps clear of it.
    #[serde(default)]
    pub grip_x_m: Option<f64>,
    /// The gripper's URDF (relative to the config file), when the cell knows where it stands:
    /// the planner then checks the cut against its jaws, as the simulated cell does. Needs
    /// `gripper_pose`.
    #[serde(default)]
    pub gripper_urdf: Option<PathBuf>,
    /// `world_from_gripper_base`: where the gripper stands, measured when it is placed.
    #[serde(default)]
    pub gripper_pose: Option<PoseConfig>,
}

/// The supervisor of a cell when `[supervisor]` is left out: a person at the terminal, with
/// the paper's thresholds.
pub fn interactive_supervisor() -> SupervisorConfig {
    SupervisorConfig {
        policy: SupervisorPolicy::Interactive,
        ..SupervisorConfig::default()
    }
}

/// The whole cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellConfig {
    /// The controllers.
    pub robots: ControllersConfig,
    /// Safety limits.
    pub safety: SafetyConfig,
    /// The cautery: the scene's table (power, cut speed, kerf model).
    pub cautery: CauteryConfig,
    /// The digital outputs the host drives.
    pub outputs: OutputsConfig,
    /// The gripper.
    pub gripper: GripperConfig,
    /// The camera.
    pub camera: CaptureConfig,
    /// Cut-path planning, as in a scene (the paper's defaults when left out).
    #[serde(default)]
    pub planner: PlannerConfig,
    /// The supervisor, as in a scene; the policy must be `interactive`.
    #[serde(default = "interactive_supervisor")]
    pub supervisor: SupervisorConfig,
    /// The procedure's cell facts (required by `carina trial --backend ur`; `carina hw check`
    /// uses the URDFs to check the arms' calibration when they are given).
    #[serde(default)]
    pub procedure: Option<ProcedureSetup>,
}

impl CellConfig {
    /// Reads and validates a `cell.toml`; relative paths (camera folder, URDFs) resolve against
    /// its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| UrError::Config {
            path: path.to_path_buf(),
            field: "<file>".into(),
            message: format!("cannot read: {e}"),
        })?;
        let mut cfg = Self::parse(&text, path)?;
        if let Some(parent) = path.parent() {
            let resolve = |p: &mut PathBuf| {
                if p.is_relative() {
                    *p = parent.join(&*p);
                }
            };
            resolve(&mut cfg.camera.dir);
            for r in [&mut cfg.robots.ur10e, &mut cfg.robots.ur5] {
                if let CalibrationChoice::File(p) = &mut r.calibration {
                    resolve(p);
                }
            }
            if let Some(proc) = &mut cfg.procedure {
                resolve(&mut proc.ur10e_urdf);
                resolve(&mut proc.tool_urdf);
                resolve(&mut proc.ur5_urdf);
                if let Some(g) = &mut proc.gripper_urdf {
                    resolve(g);
                }
            }
        }
        Ok(cfg)
    }

    /// Parses and validates TOML text; `path` is used in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let de = toml::Deserializer::parse(text).map_err(|e| UrError::Config {
            path: path.to_path_buf(),
            field: "<toml syntax>".into(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        let cfg: CellConfig = serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            UrError::Config {
                path: path.to_path_buf(),
                field: if field == "." { "<root>".into() } else { field },
                message: e.into_inner().message().trim().to_string(),
            }
        })?;
        cfg.validate(path)?;
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests;
