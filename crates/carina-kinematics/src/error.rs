//! The error type of `carina-kinematics`.

use std::path::PathBuf;

/// Errors raised while loading URDFs, solving kinematics or parameterizing trajectories.
///
/// Errors about a file name the file (`path`) and the URDF element (`element`, e.g.
/// `joint "elbow_joint" <parent link="…">`).
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    /// The URDF file could not be read.
    #[error("{path}: cannot read URDF file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The file is not well-formed URDF XML.
    #[error("{path}: malformed URDF XML: {message}")]
    Xml {
        /// The file.
        path: PathBuf,
        /// The parser's message (it names the element or field it choked on).
        message: String,
    },
    /// The file breaks one of the URDF bounds (size, nesting depth, element count, no DTD; see
    /// [`crate::urdf_load`]); the message names the limit and where it was exceeded.
    #[error("{path}: URDF rejected: {message}")]
    Limit {
        /// The file.
        path: PathBuf,
        /// Which limit, and the line/column where it was exceeded.
        message: String,
    },
    /// A link named by the caller or by a joint does not exist.
    #[error("{path}: {element}: no link named `{link}`")]
    MissingLink {
        /// The file.
        path: PathBuf,
        /// Where the name came from (a joint's `<parent>`/`<child>`, or the requested base/tip).
        element: String,
        /// The missing link's name.
        link: String,
    },
    /// A link element has a geometry this crate does not read (a mesh).
    #[error("{path}: {element}: {message}")]
    UnsupportedGeometry {
        /// The file.
        path: PathBuf,
        /// The element.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A UR description does not say which links are the controller's base and flange frames
    /// (see [`crate::frames`]); the message names the links.
    #[error("{path}: ambiguous robot frames: {message}")]
    AmbiguousFrames {
        /// The file.
        path: PathBuf,
        /// Which links were found, and which are missing.
        message: String,
    },
    /// A link's collision mesh cannot be found or loaded (see [`crate::mesh`]).
    #[error("{path}: link `{link}`: collision mesh `{file}`: {message}")]
    Mesh {
        /// The URDF file.
        path: PathBuf,
        /// The link.
        link: String,
        /// The mesh `filename` as the URDF writes it.
        file: String,
        /// Why (the paths tried, or what is wrong with the file).
        message: String,
    },
    /// The joints do not form a chain from the base link to the tip link.
    #[error("{path}: {element}: broken kinematic chain: {message}")]
    BrokenChain {
        /// The file.
        path: PathBuf,
        /// The offending element.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A joint on the chain has a type this crate does not model.
    #[error("{path}: joint `{joint}`: unsupported joint type `{joint_type}` ({message})")]
    UnsupportedJoint {
        /// The file.
        path: PathBuf,
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        joint_type: String,
        /// Why it is not accepted here.
        message: String,
    },
    /// A joint's `<limit>` or `<axis>` is missing, inverted or not finite.
    #[error("{path}: joint `{joint}` {element}: {message}")]
    BadJoint {
        /// The file.
        path: PathBuf,
        /// The joint's name.
        joint: String,
        /// The element (`<limit>`, `<axis>`, `<origin>`).
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A loaded chain does not have the UR DH structure the closed-form IK needs.
    #[error("{source_name}: joint `{joint}`: not a UR DH chain: {message}")]
    NotUrChain {
        /// The chain's source (file path).
        source_name: String,
        /// The joint whose origin/axis does not fit.
        joint: String,
        /// What does not fit.
        message: String,
    },
    /// A kinematics calibration cannot be read or does not fit the arm.
    #[error("calibration {source_name}: {message}")]
    Calibration {
        /// Where the calibration came from (a file, or the controller).
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A joint vector has the wrong number of entries.
    #[error("{context}: expected {expected} joint values, got {actual}")]
    DofMismatch {
        /// What was being computed.
        context: String,
        /// Expected number of joints.
        expected: usize,
        /// Number given.
        actual: usize,
    },
    /// No joint configuration reaches the pose (within joint limits).
    #[error("pose unreachable: {reason}")]
    Unreachable {
        /// Why (outside the shoulder cylinder, beyond elbow reach, or joint limits).
        reason: String,
    },
    /// A caller-supplied value is invalid; `field` names it.
    #[error(transparent)]
    Invalid(#[from] carina_core::error::Invalid),
    /// A trajectory cannot be built within the limits; names the sample and joint.
    #[error("{context}: sample {sample} (t = {time_s:.6} s), joint `{joint}`: {message}")]
    TrajectoryLimit {
        /// Which planner.
        context: String,
        /// Sample (or waypoint) index.
        sample: usize,
        /// Time of the sample (s).
        time_s: f64,
        /// The joint's name.
        joint: String,
        /// What was exceeded.
        message: String,
    },
    /// A shared core type rejected a value.
    #[error(transparent)]
    Core(#[from] carina_core::CoreError),
}

/// Result alias of `carina-kinematics`.
pub type Result<T> = std::result::Result<T, KinematicsError>;

carina_core::impl_invalid!(KinematicsError);
