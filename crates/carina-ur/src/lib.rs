//! `carina-ur`: the thin real-hardware backend of Carina — the same workflow on a real
//! UR10e + UR5 and a real camera, safely.
//!
//! * [`rtde`]: the RTDE protocol (TCP 30004) and a blocking client with timeouts on every read.
//! * [`script`]: Carina's URScript control program and its register protocol (servo/move
//!   commands in input registers, acknowledgements in output registers, a heartbeat watchdog).
//! * [`dashboard`]: the dashboard client (29999).
//! * [`primary`]: the primary client interface (30001), read for the arm's kinematics
//!   calibration; [`calibration`]: which calibration the host uses and the connect-time check
//!   that its FK agrees with the controller's `actual_TCP_pose`.
//! * [`robot`]: one connected controller ([`robot::UrRobot`], an [`carina_hal::Arm`]), with
//!   host-side fault detection; [`robot::inspect`] reads without moving.
//! * [`digital_out`]: controller digital outputs and the devices on them: the cautery and the
//!   gripper (or a manual prompt).
//! * [`camera`]: an [`carina_hal::RgbdCamera`] over capture files (see the layout below).
//! * [`config`]: `cell.toml`; [`cell`]: builds the guarded cell from it.
//! * `fake` (feature `fake`, for tests and examples): a loopback fake controller.
//!
//! # Safety
//!
//! Everything is decided on the host before it is sent, by hal's one guard stack
//! ([`carina_hal::guard::guard_arm`], the same order as the simulated cell's): joint limits
//! (from the URDF) and the joint speed cap, the workspace box and tool speed, and the cut
//! speed while the cautery is on. The host faults (cautery output low, `stopj`) when state
//! packets stop, the safety mode leaves NORMAL (protective or safeguard stop), the robot
//! leaves RUNNING or the program stops; the program itself stops the arm and switches the
//! cautery output low when the host's heartbeat stops (host crashed or link lost).
//!
//! # Capture folder layout
//!
//! The layout is [`carina_core::io::capture`]'s (shared with the synthetic camera, which
//! writes it with `write_capture`); a Zivid export script writes the same. This backend reads:
//!
//! * `<stem>.pcd` (or `<stem>.ply`): organized point cloud (width × height = image size),
//!   `x y z` in the camera's optical frame (metres, or scaled by `camera.scale`), NaN where no
//!   point was measured, optional packed `rgb`;
//! * `<stem>.png`: the colour image (8-bit RGB or RGBA, same size);
//! * `<stem>.intrinsics.json`: [`carina_core::CameraIntrinsics`] as JSON
//!   (`{"width_px":…, "height_px":…, "fx_px":…, "fy_px":…, "cx_px":…, "cy_px":…}`);
//! * `<stem>.pose.json`: `world_from_camera` as
//!   `{"transform": "world_from_camera", "translation_m": [x, y, z],
//!   "rotation_xyzw": [x, y, z, w], "matrix_row_major": [[…]; 4]}`
//!   ([`carina_core::io::capture::PoseJson`]; the quaternion is what is read).
//!
//! The pose file is written last; a capture counts as complete once it exists. Depth is the
//! cloud's `z`. Stems are taken in lexicographic order; a capture is returned once.

pub mod calibration;
pub mod camera;
pub mod cell;
pub mod command;
pub mod config;
pub mod dashboard;
pub mod digital_out;
pub mod error;
#[cfg(feature = "fake")]
pub mod fake;
pub mod gripper;
pub mod primary;
pub mod robot;
pub mod rtde;
pub mod script;

pub use error::{Result, UrError};

/// Wall-clock time for real hardware (the hal [`carina_hal::Clock`] of this backend).
#[derive(Debug)]
pub struct WallClock {
    start: std::time::Instant,
}

impl WallClock {
    /// A clock starting now.
    pub fn new() -> Self {
        Self {
            start: std::time::Instant::now(),
        }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl carina_hal::Clock for WallClock {
    fn now(&self) -> std::time::Duration {
        self.start.elapsed()
    }
    fn sleep(&self, duration: std::time::Duration) {
        std::thread::sleep(duration);
    }
}
