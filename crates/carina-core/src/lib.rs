//! `carina-core`: the types every Carina crate shares.
//!
//! Units are SI (metres, seconds, radians, watts) and carry their unit in the field name
//! (`depth_m`, `speed_m_per_s`). Transforms are named `a_from_b`: they map points expressed in
//! frame `b` into frame `a`. Geometry is `f64`; image buffers use `f32` depth where memory matters.

pub mod camera;
pub mod cloud;
pub mod detection;
pub mod error;
pub mod fixtures;
pub mod fk;
pub mod frame;
pub mod image;
pub mod io;
pub mod joint;
pub mod kerf;
pub mod label;
pub mod path;
pub mod pose;
pub mod scene;

pub use camera::{CameraIntrinsics, RgbdFrame};
pub use cloud::PointCloud;
pub use detection::{DetectionClass, LabeledBox, PerceptionFlag};
pub use error::{CoreError, Result};
pub use fk::ForwardKinematics;
pub use frame::Frame;
pub use image::{Box2, Mask};
pub use joint::{CellPose, JointLimits, JointState, Trajectory, TrajectoryPoint};
pub use kerf::KerfModel;
pub use label::LabelClass;
pub use path::CutPath;
pub use pose::{Pose, UrPose};

/// Re-export of the linear-algebra crate so that downstream crates agree on one version.
pub use nalgebra;
