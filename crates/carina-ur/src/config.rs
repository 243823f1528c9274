//! `cell.toml`: the hardware cell (robot addresses and ports, digital outputs, workspace box,
//! speed caps, camera captures). Unknown fields are errors naming the file and the field.

use crate::{Result, UrError};
use carina_core::scene::{PlannerConfig, PoseConfig, SupervisorConfig, SupervisorPolicy};
use serde::{Deserialize, Serialize};
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Which digital output bank.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    /// Standard digital outputs 0–7 (`set_standard_digital_out`).
    Standard,
    /// Configurable digital outputs 0–7 (`set_configurable_digital_out`).
    Configurable,
}

/// One controller digital output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DigitalOutput {
    /// The bank.
    pub kind: OutputKind,
    /// Output number 0–7.
    pub index: u8,
}

impl DigitalOutput {
    /// `standard` or `configurable`.
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            OutputKind::Standard => "standard",
            OutputKind::Configurable => "configurable",
        }
    }

    /// Parses `standard:3`.
    pub fn parse(s: &str) -> Option<Self> {
        let (k, i) = s.split_once(':')?;
        let kind = match k {
            "standard" => OutputKind::Standard,
            "configurable" => OutputKind::Configurable,
            _ => return None,
        };
        let index: u8 = i.parse().ok().filter(|i| *i < 8)?;
        Some(Self { kind, index })
    }

    /// The URScript statement that sets it.
    pub fn urscript_set(&self, on: bool) -> String {
        let v = if on { "True" } else { "False" };
        format!("set_{}_digital_out({}, {v})", self.kind_name(), self.index)
    }

    /// The RTDE input fields (mask, value) that set it.
    pub fn rtde_fields(&self) -> (&'static str, &'static str) {
        match self.kind {
            OutputKind::Standard => ("standard_digital_output_mask", "standard_digital_output"),
            OutputKind::Configurable => (
                "configurable_digital_output_mask",
                "configurable_digital_output",
            ),
        }
    }

    /// Its bit in `actual_digital_output_bits` (standard 0–7, configurable 8–15).
    pub fn bit(&self) -> u32 {
        match self.kind {
            OutputKind::Standard => u32::from(self.index),
            OutputKind::Configurable => 8 + u32::from(self.index),
        }
    }
}

/// Ports and address of one controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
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

impl RobotConfig {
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
}

/// Both robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotsConfig {
    /// The UR10e with the cautery.
    pub ur10e: RobotConfig,
    /// The UR5 with the camera.
    pub ur5: RobotConfig,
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
    /// Tool speed cap while the cautery is on: the cut speed (m/s).
    pub max_cut_speed_m_per_s: f64,
    /// Workspace box lower corner in the world frame (m); the UR10e tool stays inside.
    pub workspace_min_m: [f64; 3],
    /// Workspace box upper corner (m).
    pub workspace_max_m: [f64; 3],
}

/// The electrocautery generator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CauteryConfig {
    /// The output that keys the generator.
    pub output: DigitalOutput,
    /// Power set on the generator's panel (W); the only non-zero power accepted.
    pub power_w: f64,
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
}

/// Where captures come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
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

/// The resection procedure on this cell: what `carina trial --backend ur` needs beyond the
/// robots (where the tissue lies, the arm's URDF, the planner and supervisor settings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcedureConfig {
    /// `world_from_trachea`: the tissue model's frame (+x along the airway toward the gripper,
    /// +y across, +z up out of the lumen), measured when the model is placed.
    pub tissue_pose: PoseConfig,
    /// The UR10e URDF (relative to the config file).
    pub ur10e_urdf: PathBuf,
    /// The cautery tool URDF (relative to the config file); its tip is the tcp.
    pub tool_urdf: PathBuf,
    /// The UR5 URDF (relative to the config file), for the UR5's own guards.
    pub ur5_urdf: PathBuf,
    /// Cut paths, offset, pitch and surface model (the paper's defaults when left out).
    #[serde(default)]
    pub planner: PlannerConfig,
    /// Thresholds; the policy must be `interactive` on hardware.
    #[serde(default = "interactive")]
    pub supervisor: SupervisorConfig,
    /// Tool speed along the cut (m/s); at most `safety.max_cut_speed_m_per_s`.
    #[serde(default = "cut_speed")]
    pub speed_m_per_s: f64,
    /// How far the gripper tensions the tumor after each cut (m).
    #[serde(default = "tension")]
    pub tension_per_cut_m: f64,
    /// Where the gripper's jaws hold the tumor along the airway (trachea-frame x of the grip
    /// point, m), measured when it is clamped; the first cut keeps clear of it.
    #[serde(default)]
    pub grip_x_m: Option<f64>,
}

fn interactive() -> SupervisorConfig {
    SupervisorConfig {
        policy: SupervisorPolicy::Interactive,
        ..SupervisorConfig::default()
    }
}
fn cut_speed() -> f64 {
    0.002
}
fn tension() -> f64 {
    0.003
}

/// The whole cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellConfig {
    /// The robots.
    pub robots: RobotsConfig,
    /// Safety limits.
    pub safety: SafetyConfig,
    /// The cautery.
    pub cautery: CauteryConfig,
    /// The gripper.
    pub gripper: GripperConfig,
    /// The camera.
    pub camera: CameraConfig,
    /// The procedure (required by `carina trial --backend ur`, not by `carina hw check`).
    #[serde(default)]
    pub procedure: Option<ProcedureConfig>,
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

impl CellConfig {
    /// Reads and validates a `cell.toml`; relative camera paths resolve against its folder.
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
            if let Some(proc) = &mut cfg.procedure {
                resolve(&mut proc.ur10e_urdf);
                resolve(&mut proc.tool_urdf);
                resolve(&mut proc.ur5_urdf);
            }
        }
        Ok(cfg)
    }

    /// Parses TOML text; `path` is used in errors.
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

    fn validate(&self, path: &Path) -> Result<()> {
        let err = |field: &str, message: String| UrError::Config {
            path: path.to_path_buf(),
            field: field.into(),
            message,
        };
        let s = &self.safety;
        for (f, v) in [
            (
                "safety.max_joint_speed_rad_per_s",
                s.max_joint_speed_rad_per_s,
            ),
            ("safety.max_tool_speed_m_per_s", s.max_tool_speed_m_per_s),
            ("safety.max_cut_speed_m_per_s", s.max_cut_speed_m_per_s),
            ("cautery.power_w", self.cautery.power_w),
            ("camera.timeout_s", self.camera.timeout_s),
            ("camera.scale", self.camera.scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(f, format!("must be finite and > 0, got {v}")));
            }
        }
        if s.max_cut_speed_m_per_s > s.max_tool_speed_m_per_s {
            return Err(err(
                "safety.max_cut_speed_m_per_s",
                "must not exceed safety.max_tool_speed_m_per_s".into(),
            ));
        }
        if s.watchdog_ms == 0 || s.watchdog_ms > 1000 {
            return Err(err(
                "safety.watchdog_ms",
                format!("must be in 1..=1000, got {}", s.watchdog_ms),
            ));
        }
        if s.state_timeout_ms == 0 || s.state_timeout_ms > 1000 {
            return Err(err(
                "safety.state_timeout_ms",
                format!("must be in 1..=1000, got {}", s.state_timeout_ms),
            ));
        }
        for i in 0..3 {
            if !(s.workspace_min_m[i].is_finite()
                && s.workspace_max_m[i].is_finite()
                && s.workspace_min_m[i] < s.workspace_max_m[i])
            {
                return Err(err(
                    "safety.workspace_min_m",
                    format!("axis {i}: min must be finite and below max"),
                ));
            }
        }
        let outputs = [
            ("cautery.output.index", Some(self.cautery.output)),
            (
                "gripper.output.index",
                match &self.gripper {
                    GripperConfig::DigitalOutput { output, .. } => Some(*output),
                    GripperConfig::Manual { .. } => None,
                },
            ),
        ];
        for (f, o) in outputs {
            if let Some(o) = o
                && o.index > 7
            {
                return Err(err(f, format!("must be 0..=7, got {}", o.index)));
            }
        }
        if let GripperConfig::DigitalOutput { output, stroke_m } = &self.gripper {
            if *output == self.cautery.output {
                return Err(err(
                    "gripper.output",
                    "must differ from cautery.output".into(),
                ));
            }
            if !(stroke_m.is_finite() && *stroke_m > 0.0) {
                return Err(err(
                    "gripper.stroke_m",
                    format!("must be > 0, got {stroke_m}"),
                ));
            }
        }
        if let Some(p) = &self.procedure {
            self.validate_procedure(p, path)?;
        }
        if let GripperConfig::Manual { max_retraction_m } = &self.gripper
            && !(max_retraction_m.is_finite() && *max_retraction_m > 0.0)
        {
            return Err(err("gripper.max_retraction_m", "must be > 0".into()));
        }
        for (name, r) in [
            ("robots.ur10e", &self.robots.ur10e),
            ("robots.ur5", &self.robots.ur5),
        ] {
            if r.home_q_rad.iter().any(|v| !v.is_finite()) {
                return Err(err(&format!("{name}.home_q_rad"), "must be finite".into()));
            }
        }
        Ok(())
    }
}

impl CellConfig {
    fn validate_procedure(&self, p: &ProcedureConfig, path: &Path) -> Result<()> {
        let err = |field: &str, message: String| UrError::Config {
            path: path.to_path_buf(),
            field: field.into(),
            message,
        };
        let ctx = path.display().to_string();
        let core = |e: carina_core::CoreError| err("procedure", e.to_string());
        p.planner.validate(&ctx).map_err(core)?;
        p.supervisor.validate(&ctx).map_err(core)?;
        if p.supervisor.policy != SupervisorPolicy::Interactive {
            return Err(err(
                "procedure.supervisor.policy",
                "must be \"interactive\": real hardware needs a person to approve every segmentation and cut".into(),
            ));
        }
        if !(p.speed_m_per_s.is_finite()
            && p.speed_m_per_s > 0.0
            && p.speed_m_per_s <= self.safety.max_cut_speed_m_per_s)
        {
            return Err(err(
                "procedure.speed_m_per_s",
                format!(
                    "must be in (0, safety.max_cut_speed_m_per_s = {}], got {}",
                    self.safety.max_cut_speed_m_per_s, p.speed_m_per_s
                ),
            ));
        }
        if !(p.tension_per_cut_m.is_finite() && p.tension_per_cut_m >= 0.0) {
            return Err(err(
                "procedure.tension_per_cut_m",
                format!("must be ≥ 0, got {}", p.tension_per_cut_m),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = include_str!("../examples/cell.example.toml");

    #[test]
    fn example_parses() {
        let c = CellConfig::parse(EXAMPLE, Path::new("cell.example.toml")).unwrap();
        assert_eq!(c.robots.ur10e.rtde_port, 30004);
        assert!(c.robots.ur10e.host.is_loopback());
        assert!(c.robots.ur5.host.is_loopback());
        assert!(c.safety.max_cut_speed_m_per_s <= 0.0021);
    }

    #[test]
    fn unknown_field_is_named() {
        let bad = EXAMPLE.replace("watchdog_ms", "watchdog_msec");
        let e = CellConfig::parse(&bad, Path::new("cell.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cell.toml") && e.contains("safety"), "{e}");
        assert!(e.contains("watchdog_msec"), "{e}");
    }

    #[test]
    fn procedure_section_is_checked() {
        let c = CellConfig::parse(EXAMPLE, Path::new("cell.example.toml")).unwrap();
        let p = c.procedure.expect("the example has a procedure");
        assert_eq!(p.supervisor.policy, SupervisorPolicy::Interactive);
        assert_eq!(p.planner.cuts, 6);
        let auto = EXAMPLE.replace("policy = \"interactive\"", "policy = \"auto\"");
        let e = CellConfig::parse(&auto, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("procedure.supervisor.policy"), "{e}");
        let fast = EXAMPLE.replace("\nspeed_m_per_s = 0.002\n", "\nspeed_m_per_s = 0.01\n");
        let e = CellConfig::parse(&fast, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("procedure.speed_m_per_s"), "{e}");
    }

    #[test]
    fn bad_values_are_named() {
        let bad = EXAMPLE.replace("power_w = 24.0", "power_w = -1.0");
        let e = CellConfig::parse(&bad, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cautery.power_w"), "{e}");
    }
}
