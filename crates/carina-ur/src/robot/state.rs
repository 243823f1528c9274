//! The robot state streamed over RTDE and the recipes Carina uses.

use crate::rtde::{Recipe, Value};
use crate::script;
use crate::{Result, UrError};
use carina_core::UrPose;

/// `runtime_state` value of a playing program.
pub const RUNTIME_PLAYING: u32 = 2;
/// `robot_mode` value of a running (powered, brakes released) robot.
pub const ROBOT_MODE_RUNNING: i32 = 7;
/// `safety_mode` value of normal operation.
pub const SAFETY_NORMAL: i32 = 1;

/// Name of a `safety_mode` value.
pub fn safety_mode_name(v: i32) -> &'static str {
    match v {
        1 => "NORMAL",
        2 => "REDUCED",
        3 => "PROTECTIVE_STOP",
        4 => "RECOVERY",
        5 => "SAFEGUARD_STOP",
        6 => "SYSTEM_EMERGENCY_STOP",
        7 => "ROBOT_EMERGENCY_STOP",
        8 => "VIOLATION",
        9 => "FAULT",
        10 => "VALIDATE_JOINT_ID",
        11 => "UNDEFINED_SAFETY_MODE",
        12 => "AUTOMATIC_MODE_SAFEGUARD_STOP",
        13 => "SYSTEM_THREE_POSITION_ENABLING_STOP",
        _ => "UNKNOWN",
    }
}

/// Name of a `robot_mode` value.
pub fn robot_mode_name(v: i32) -> &'static str {
    match v {
        -1 => "NO_CONTROLLER",
        0 => "DISCONNECTED",
        1 => "CONFIRM_SAFETY",
        2 => "BOOTING",
        3 => "POWER_OFF",
        4 => "POWER_ON",
        5 => "IDLE",
        6 => "BACKDRIVE",
        7 => "RUNNING",
        8 => "UPDATING_FIRMWARE",
        _ => "UNKNOWN",
    }
}

/// Name of a `runtime_state` value.
pub fn runtime_state_name(v: u32) -> &'static str {
    match v {
        0 => "STOPPING",
        1 => "STOPPED",
        2 => "PLAYING",
        3 => "PAUSING",
        4 => "PAUSED",
        5 => "RESUMING",
        _ => "UNKNOWN",
    }
}

/// The output fields Carina streams, in recipe order.
pub const OUTPUT_FIELDS: &[&str] = &[
    "timestamp",
    "actual_q",
    "actual_qd",
    "actual_TCP_pose",
    "tcp_offset",
    "runtime_state",
    "robot_mode",
    "safety_mode",
    "actual_digital_output_bits",
    "output_int_register_12",
    "output_int_register_13",
    "output_int_register_14",
    "output_int_register_15",
];

/// The input fields Carina writes, in recipe order.
pub fn input_fields() -> Vec<String> {
    let mut v: Vec<String> = [
        script::IN_SEQ,
        script::IN_CMD,
        script::IN_HEARTBEAT,
        script::IN_TIME_US,
    ]
    .iter()
    .map(|r| format!("input_int_register_{r}"))
    .collect();
    v.extend(
        script::IN_Q
            .iter()
            .map(|r| format!("input_double_register_{r}")),
    );
    v.extend(
        [
            "standard_digital_output_mask",
            "standard_digital_output",
            "configurable_digital_output_mask",
            "configurable_digital_output",
        ]
        .map(String::from),
    );
    v
}

/// One state sample from the controller.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotState {
    /// Controller time (s).
    pub timestamp_s: f64,
    /// Measured joint positions (rad).
    pub actual_q: [f64; 6],
    /// Measured joint velocities (rad/s).
    pub actual_qd: [f64; 6],
    /// Tool pose in the base frame, UR convention.
    pub actual_tcp_pose: UrPose,
    /// The controller's tool offset (`flange_from_tcp`, UR convention): what
    /// `actual_TCP_pose` adds to the flange.
    pub tcp_offset: UrPose,
    /// Program runtime state (2 = playing).
    pub runtime_state: u32,
    /// Robot mode (7 = running).
    pub robot_mode: i32,
    /// Safety mode (1 = normal).
    pub safety_mode: i32,
    /// Digital output bits (standard 0–7, configurable 8–15).
    pub digital_outputs: u64,
    /// Control program: acknowledged sequence number.
    pub ack_seq: i32,
    /// Control program status (`script::ProgramStatus`).
    pub program_status: i32,
    /// Control program protocol version.
    pub program_version: i32,
    /// Control program: completed movej sequence number.
    pub done_seq: i32,
}

impl RobotState {
    /// Decodes a data package of the [`OUTPUT_FIELDS`] recipe.
    pub fn from_values(recipe: &Recipe, v: &[Value]) -> Result<Self> {
        let get = |name: &str| -> Result<Value> {
            recipe
                .index(name)
                .and_then(|i| v.get(i).copied())
                .ok_or_else(|| UrError::Protocol(format!("state recipe lacks `{name}`")))
        };
        let vec6 = |name: &str| -> Result<[f64; 6]> {
            get(name)?
                .as_vector6()
                .ok_or_else(|| UrError::Protocol(format!("`{name}` is not VECTOR6D")))
        };
        let int = |name: &str| -> Result<i64> {
            get(name)?
                .as_i64()
                .ok_or_else(|| UrError::Protocol(format!("`{name}` is not an integer")))
        };
        let runtime = int("runtime_state")?;
        Ok(Self {
            timestamp_s: get("timestamp")?
                .as_f64()
                .ok_or_else(|| UrError::Protocol("`timestamp` is not DOUBLE".into()))?,
            actual_q: vec6("actual_q")?,
            actual_qd: vec6("actual_qd")?,
            actual_tcp_pose: UrPose(vec6("actual_TCP_pose")?),
            tcp_offset: UrPose(vec6("tcp_offset")?),
            runtime_state: u32::try_from(runtime).unwrap_or(u32::MAX),
            robot_mode: i32::try_from(int("robot_mode")?).unwrap_or(-1),
            safety_mode: i32::try_from(int("safety_mode")?).unwrap_or(0),
            digital_outputs: u64::try_from(int("actual_digital_output_bits")?).unwrap_or(0),
            ack_seq: i32::try_from(int("output_int_register_12")?).unwrap_or(0),
            program_status: i32::try_from(int("output_int_register_13")?).unwrap_or(0),
            program_version: i32::try_from(int("output_int_register_14")?).unwrap_or(0),
            done_seq: i32::try_from(int("output_int_register_15")?).unwrap_or(0),
        })
    }

    /// True when the joints are all finite.
    pub fn is_finite(&self) -> bool {
        self.actual_q
            .iter()
            .chain(&self.actual_qd)
            .all(|v| v.is_finite())
    }
}
