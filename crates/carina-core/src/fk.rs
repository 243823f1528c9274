//! The forward-kinematics interface shared by guards, planners and backends.

use crate::Pose;

/// Anything that maps joint positions to the tool pose in the arm's base frame.
///
/// Implemented by `carina-kinematics`; used by the Cartesian workspace guard in `carina-hal`
/// without that crate depending on the kinematics implementation.
pub trait ForwardKinematics: Send + Sync {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// `base_from_tcp` for joint positions `q_rad`.
    fn base_from_tcp(&self, q_rad: &[f64]) -> Pose;
}
