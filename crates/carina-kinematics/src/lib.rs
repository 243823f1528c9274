//! `carina-kinematics`: URDF loading, forward kinematics, closed-form UR inverse kinematics and
//! trajectory time-parameterization.
//!
//! * [`load_chain`] / [`load_fixed_transform`] read URDFs (urdf-rs 0.9) into a [`SerialChain`]
//!   or a rigid [`Pose`](carina_core::Pose), within stated [bounds](urdf_load#bounds) (size,
//!   nesting depth, element count, no DTD) so that hostile files are errors, not crashes.
//! * [`SerialChain`] computes `base_from_tip`, per-link poses and the geometric Jacobian.
//! * [`ur_ik`] is the analytic UR solution (up to 8 branches) with [`UrDh`] parameters read from
//!   the URDF; [`ArmModel`] bundles chain + IK + tool + limits and implements
//!   [`carina_core::ForwardKinematics`].
//! * [`trajectory`] builds joint trajectories through waypoints and Cartesian straight lines.
//!
//! ```no_run
//! use carina_kinematics::{ArmModel, Result};
//! # fn main() -> Result<()> {
//! let arm = ArmModel::ur10e_from_urdf("urdf/ur10e.urdf", Some("urdf/cautery_tool.urdf".as_ref()))?;
//! let q = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0];
//! let base_from_tcp = arm.fk(&q);
//! let all = arm.ik_all(&base_from_tcp);
//! let near = arm.ik_nearest(&base_from_tcp, &q)?;
//! # let _ = (all, near); Ok(()) }
//! ```

pub mod arm;
pub mod calibration;
pub mod chain;
pub mod error;
pub mod frames;
pub mod mesh;
pub mod shapes;
pub mod trajectory;
pub mod ur_ik;
pub mod urdf_load;
mod xml_check;

pub use arm::{ArmModel, ToolMount, q6};
pub use calibration::{ArmCalibration, CalibrationSource, DhTable};
pub use chain::{ChainElement, JointKind, JointLimit, SerialChain};
pub use error::{KinematicsError, Result};
pub use frames::{ArmFrames, FrameConvention};
pub use mesh::{CollisionMeshes, MeshSearch, collision_meshes};
pub use shapes::{
    LinkElement, LinkShape, ShapeSet, UrdfShape, link_elements, link_shapes, tool_visual_shapes,
};
pub use trajectory::{CartesianLineSpec, cartesian_line, joint_trajectory};
pub use ur_ik::{UrDh, UrIk};
pub use urdf_load::{
    MAX_URDF_BYTES, MAX_URDF_DEPTH, MAX_URDF_ELEMENTS, MAX_URDF_PI_BYTES, chain_from_robot,
    load_chain, load_fixed_transform, parse_robot, read_robot,
};
