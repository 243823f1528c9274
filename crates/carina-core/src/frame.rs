//! Named coordinate frames of the cell.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A coordinate frame a point or pose is expressed in.
///
/// * `World`: the cell frame (z up, on the grounding plate).
/// * `Ur10eBase` / `Ur5Base`: the robots' base frames (DH frame 0).
/// * `Tcp`: the cautery electrode tip.
/// * `Camera`: the camera's optical frame (+z forward, +x right, +y down).
/// * `Trachea`: +x along the airway, +y across it, +z up out of the lumen surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// The cell (world) frame.
    World,
    /// UR10e base frame.
    Ur10eBase,
    /// UR5 base frame.
    Ur5Base,
    /// Cautery tool centre point (electrode tip).
    Tcp,
    /// Camera optical frame.
    Camera,
    /// Trachea frame.
    Trachea,
}

impl fmt::Display for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Frame::World => "world",
            Frame::Ur10eBase => "ur10e_base",
            Frame::Ur5Base => "ur5_base",
            Frame::Tcp => "tcp",
            Frame::Camera => "camera",
            Frame::Trachea => "trachea",
        };
        f.write_str(name)
    }
}
