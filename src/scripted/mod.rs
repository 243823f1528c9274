//! The open-loop scripted resection on the simulated cell: the whole chain except perception.
//!
//! Cut paths are planned by `carina-planner` on the **ground-truth** trachea surface (plus the
//! scene's offset) instead of a fitted one, and no detector runs; everything else is the real
//! chain: the UR10e and its tool loaded from URDF, closed-form IK and timed trajectories, the
//! hal safety guards, the rapier cell tracking the trajectories, ablation along the *actual*
//! tip track, gripper retraction, the synthetic camera, and the paper's outcome metrics.

pub mod plan;
pub mod report;
