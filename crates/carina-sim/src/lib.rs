//! `carina-sim`: the simulated Carina cell.
//!
//! A rapier3d world holds the UR10e + cautery and the UR5 + camera as multibodies loaded from
//! the project's URDFs, the grounding plate, the gripper on its prismatic stage and the tissue
//! (a heightfield collider derived from the voxel model, refreshed as it is cut). Joint motors
//! track commanded trajectories; the cautery ablates along the *actual* tip track; contacts
//! become faults. The `carina-hal` traits are implemented on top, so the workflow cannot tell
//! the simulation from the hardware backend.

pub mod backend;
pub mod camera;
pub mod cell;
pub mod convert;
pub mod error;
pub mod hal;
pub mod robot;
pub mod robot_mesh;

pub use backend::{BackendOptions, GuardedArm, SimBackend};
pub use camera::SimCamera;
pub use cell::{ArmId, Calibration, CellSample, Owner, SimCell, SimEvent, SimOptions};
pub use error::{Result, SimError};
pub use hal::{SharedCell, SimArm, SimCautery, SimClock, SimGripper};
pub use robot::ServoGains;
