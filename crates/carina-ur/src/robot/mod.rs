//! One connected UR controller: RTDE state stream, command writer, trajectory streaming,
//! host-side fault detection, and the control program's lifecycle.
//!
//! Two threads run per robot. The reader keeps the newest state packet. The writer sends the
//! input recipe every `command_period` (heartbeat, servo target, digital outputs) and checks,
//! before every packet, that state packets are fresh, the safety mode is normal, the robot
//! runs and the control program plays. On any fault it switches the owned digital outputs
//! low, commands `stopj`, marks the motion faulted and latches the fault: later motions are
//! refused until a new connection is made. Both threads end when the robot is dropped.
//!
//! A trajectory is played on the controller's clock (RTDE `timestamp`), not the host's: the
//! set-point for controller time `t` is the same however late the host's writer wakes, and
//! a controller that falls behind (or a simulated one stepped slower than real time) is
//! followed, not outrun.

mod link;
pub mod state;

pub use link::{LinkConfig, UrRobot};
pub use state::RobotState;

use crate::dashboard::DashboardClient;
use crate::rtde::client::{ControllerVersion, RtdeClient};
use crate::{Result, UrError};
use std::net::SocketAddr;
use std::time::Duration;

/// What `carina hw check` prints for one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotReport {
    /// PolyScope version line from the dashboard.
    pub polyscope_version: String,
    /// RTDE controller version.
    pub controller_version: ControllerVersion,
    /// Dashboard robot mode.
    pub robot_mode: String,
    /// Dashboard safety status.
    pub safety_status: String,
    /// Whether a program runs.
    pub program_running: bool,
    /// One RTDE state sample.
    pub state: RobotState,
    /// The arm's kinematics as the host would use them, checked against `state` (filled by
    /// [`crate::cell::check`] when the cell file names the arms' URDFs).
    pub kinematics: Option<KinematicsReport>,
}

/// The host's kinematics of one arm, and how well they agree with the controller.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicsReport {
    /// The URDF's controller frames ([`carina_kinematics::ArmFrames`], in words).
    pub frames: String,
    /// The calibration in use ([`crate::calibration::describe`]).
    pub calibration: String,
    /// Host FK of `actual_q` (flange · `tcp_offset`) to `actual_TCP_pose` (m).
    pub disagreement_m: f64,
    /// The same, in orientation (rad).
    pub disagreement_rad: f64,
}

/// The controller's version and one RTDE state sample, without writing any input.
pub fn read_state(rtde: SocketAddr, timeout: Duration) -> Result<(ControllerVersion, RobotState)> {
    let mut c = RtdeClient::connect(rtde, timeout)?;
    c.negotiate_protocol_version()?;
    let controller_version = c.controller_version()?;
    let recipe = c.setup_outputs(state::OUTPUT_FIELDS, 125.0)?;
    c.start()?;
    let values = c.receive(&recipe)?;
    let state = RobotState::from_values(&recipe, &values)?;
    let _ = c.pause();
    if !state.is_finite() {
        return Err(UrError::Protocol("non-finite joint state".into()));
    }
    Ok((controller_version, state))
}

/// Reads versions, modes and one state sample without writing any input or moving anything.
pub fn inspect(rtde: SocketAddr, dashboard: SocketAddr, timeout: Duration) -> Result<RobotReport> {
    let mut db = DashboardClient::connect(dashboard, timeout)?;
    let polyscope_version = db.polyscope_version()?;
    let robot_mode = db.robot_mode()?;
    let safety_status = db.safety_status()?;
    let program_running = db.running()?;
    let (controller_version, state) = read_state(rtde, timeout)?;
    Ok(RobotReport {
        polyscope_version,
        controller_version,
        robot_mode,
        safety_status,
        program_running,
        state,
        kinematics: None,
    })
}
