//! The entity-path layout of a Carina recording, defined once (see the crate docs for the tree).

/// Root of everything in 3D; world frame (z up).
pub const WORLD: &str = "world";
/// The camera: `Transform3D` world_from_camera (per capture) and its `Pinhole`.
pub const CAMERA: &str = "world/camera";
/// Colour image of each capture (JPEG `EncodedImage`).
pub const CAMERA_COLOR: &str = "world/camera/image/color";
/// Depth image of each capture (16-bit PNG `EncodedDepthImage`, 0.1 mm units).
pub const CAMERA_DEPTH: &str = "world/camera/image/depth";
/// Boxes used for segmentation (detector's or supervisor's), labelled, with scores.
pub const CAMERA_BOXES: &str = "world/camera/image/boxes";
/// Predicted segmentation: class ids per pixel (see [`crate::classes`]).
pub const CAMERA_SEGMENTATION: &str = "world/camera/image/segmentation";
/// Ground-truth label image of each capture (simulation only).
pub const CAMERA_TRUTH: &str = "world/camera/image/truth";
/// Trachea cloud (trachea minus tumor) of each segmentation, world frame, decimated.
pub const CLOUD_TRACHEA: &str = "world/clouds/trachea";
/// Tumor cloud of each segmentation, world frame, decimated.
pub const CLOUD_TUMOR: &str = "world/clouds/tumor";
/// The tool check's capture (camera pose, pinhole, `image/{color,depth}`), per check.
pub const TOOL_CHECK_CAMERA: &str = "world/tool_check/camera";
/// Where the tip was believed to be when the tool check imaged it (world), per check.
pub const TOOL_CHECK_BELIEVED: &str = "world/tool_check/believed_tip";
/// Where the tool check saw the tip (believed + measured offset, world), per check.
pub const TOOL_CHECK_SEEN: &str = "world/tool_check/seen_tip";
/// The trachea frame: static `Transform3D` world_from_trachea; surfaces and paths live below.
pub const TRACHEA: &str = "world/trachea";
/// The fitted surface z = P(x, y) of each cycle as a mesh (trachea frame).
pub const SURFACE: &str = "world/trachea/surface";
/// The planned cut of each cycle (trachea frame).
pub const PATH_PLANNED: &str = "world/trachea/paths/planned";
/// The prediction of the next cut made in each cycle (trachea frame).
pub const PATH_PREDICTED: &str = "world/trachea/paths/predicted";
/// The executed path (tool tip as the arm moved it), world frame.
pub const PATH_EXECUTED: &str = "world/paths/executed";
/// Robots: `world/robots/<robot>/<link>` (Transform3D world_from_link) with the link's shapes
/// at `.../<link>/shape_<i>` (static link_from_shape + primitive).
pub const ROBOTS: &str = "world/robots";
/// The tool tip's latest position.
pub const TOOL_TIP: &str = "world/tool/tip";
/// The tool tip's trace in the current cycle (line strip, re-logged as it grows).
pub const TOOL_TRACE: &str = "world/tool/trace";
/// The gripper pose (`Transform3D` world_from_gripper with axes).
pub const GRIPPER: &str = "world/gripper";
/// Tissue: `world/tissue/<material>` decimated coloured points (see [`crate::TissueMaterial`]).
pub const TISSUE: &str = "world/tissue";
/// Stage changes (text log).
pub const LOG_STAGES: &str = "log/stages";
/// Supervisor decisions and other free-form lines (text log).
pub const LOG_EVENTS: &str = "log/events";
/// Scalars: `metrics/<name>` (units in the name).
pub const METRICS: &str = "metrics";

/// `world/robots/<robot>/<link>`.
pub fn link(robot: &str, link: &str) -> String {
    format!("{ROBOTS}/{robot}/{link}")
}

/// `world/tissue/<material>`.
pub fn tissue(material: &str) -> String {
    format!("{TISSUE}/{material}")
}

/// `metrics/<name>`.
pub fn metric(name: &str) -> String {
    format!("{METRICS}/{name}")
}
