//! Which links of a UR description are the controller's frames.
//!
//! The UR controller reports and commands poses in its `base` frame and its tool flange
//! (`tool0`: DH frame 6). Descriptions name these differently:
//!
//! * **Carina** (this project's `urdf/ur*.urdf`): the root `base_link` *is* the controller's
//!   base and `wrist_3_link` is the flange (`tool0`, where present, is fixed to it at
//!   identity); there is no `base`, `flange` or `base_link_inertia` link.
//! * **ROS-Industrial** (the xacro output of UR's ROS description): the root `base_link`
//!   follows REP-103 and is π about z from the controller's base, which is the link `base`
//!   (fixed to `base_link`); `tool0` is the controller's flange, `flange` is rotated from it.
//!
//! [`ArmFrames::resolve`] picks the frames by these names and refuses a description that has
//! some of a convention's links but not the ones that fix the controller's frames: planning in
//! REP-103's `base_link` would send the arm to the mirror point of the one planned.

use crate::chain::{ChainElement, JointKind, SerialChain};
use crate::urdf_load::chain_from_robot;
use crate::{KinematicsError, Result};
use carina_core::Pose;
use nalgebra::Vector3;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::Path;
use urdf_rs::Robot;

/// The naming convention a UR description follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameConvention {
    /// This project's URDFs: `base_link` (root) and `wrist_3_link`.
    Carina,
    /// UR's ROS description: `base` and `tool0`, root `base_link` (REP-103).
    RosIndustrial,
}

impl fmt::Display for FrameConvention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FrameConvention::Carina => "Carina (base_link, wrist_3_link)",
            FrameConvention::RosIndustrial => "ROS-Industrial (base, tool0)",
        })
    }
}

/// The controller's frames in one UR description.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmFrames {
    /// The link that is the controller's base frame.
    pub base_link: String,
    /// The link that is the controller's tool flange (DH frame 6, zero TCP offset).
    pub flange_link: String,
    /// The URDF's root link (where a physics loader anchors the robot).
    pub root_link: String,
    /// `base_from_root` (identity when the root is the base).
    pub base_from_root: Pose,
    /// Which naming convention matched.
    pub convention: FrameConvention,
}

/// Links that belong to the ROS-Industrial layout without fixing the controller's frames.
const ROS_INDUSTRIAL_ONLY: [&str; 2] = ["base_link_inertia", "flange"];

impl ArmFrames {
    /// Finds the controller's base and flange links of `robot` (`path` names the file in
    /// errors); see the [module docs](self).
    pub fn resolve(robot: &Robot, path: &Path) -> Result<Self> {
        let links: BTreeSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        let has = |n: &str| links.contains(n);
        let ambiguous = |message: String| KinematicsError::AmbiguousFrames {
            path: path.to_path_buf(),
            message,
        };
        let (base, flange, convention) = if has("base") && has("tool0") {
            ("base", "tool0", FrameConvention::RosIndustrial)
        } else if has("base") {
            return Err(ambiguous(
                "has link `base` but no `tool0`: the controller's flange frame must be named \
                 (ROS-Industrial: `base` and `tool0`)"
                    .into(),
            ));
        } else if let Some(other) = ROS_INDUSTRIAL_ONLY.iter().find(|n| has(n)) {
            return Err(ambiguous(format!(
                "has the ROS-Industrial link `{other}` but no `base`: its `base_link` would be \
                 REP-103's (π about z from the controller's base); add the `base` and `tool0` \
                 links of UR's description"
            )));
        } else if has("base_link") && has("wrist_3_link") {
            ("base_link", "wrist_3_link", FrameConvention::Carina)
        } else {
            return Err(ambiguous(
                "names neither `base` and `tool0` (ROS-Industrial) nor `base_link` and \
                 `wrist_3_link` (Carina): cannot tell which links are the controller's frames"
                    .into(),
            ));
        };
        let root = root_link(robot, path, base)?;
        let base_from_root = if root == base {
            Pose::identity()
        } else {
            let chain = chain_from_robot(robot, path, &root, base)?;
            if let Some(e) = chain.elements.iter().find(|e| e.kind != JointKind::Fixed) {
                return Err(ambiguous(format!(
                    "joint `{}` between the root `{root}` and the base `{base}` moves; the \
                     controller's base must be fixed to the root",
                    e.joint_name
                )));
            }
            chain.fk(&[]).inverse()
        };
        Ok(Self {
            base_link: base.to_owned(),
            flange_link: flange.to_owned(),
            root_link: root,
            base_from_root,
            convention,
        })
    }

    /// The serial chain from the controller's base to its flange. Where the base is not
    /// above the flange (ROS-Industrial: `base` hangs off `base_link`), the chain runs from
    /// the root and starts with `base_from_root` as one fixed element.
    pub fn chain(&self, robot: &Robot, path: &Path) -> Result<SerialChain> {
        match chain_from_robot(robot, path, &self.base_link, &self.flange_link) {
            Ok(c) => Ok(c),
            Err(KinematicsError::BrokenChain { .. }) => {
                let mut c = chain_from_robot(robot, path, &self.root_link, &self.flange_link)?;
                c.elements.insert(
                    0,
                    ChainElement {
                        joint_name: format!("{}_from_{}", self.base_link, self.root_link),
                        child_link: self.root_link.clone(),
                        parent_from_joint: self.base_from_root,
                        kind: JointKind::Fixed,
                        axis: Vector3::z_axis(),
                        limit: None,
                    },
                );
                c.base_link = self.base_link.clone();
                Ok(c)
            }
            Err(e) => Err(e),
        }
    }
}

impl fmt::Display for ArmFrames {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: base `{}`, flange `{}`, root `{}`",
            self.convention, self.base_link, self.flange_link, self.root_link
        )
    }
}

/// The root of the tree that holds `link`: walk parent joints up (a loop is an error). One
/// map of child → parent, so a URDF of many joints costs one pass, not one per link.
fn root_link(robot: &Robot, path: &Path, link: &str) -> Result<String> {
    let parent: BTreeMap<&str, &str> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j.parent.link.as_str()))
        .collect();
    let mut current = link;
    let mut seen = BTreeSet::new();
    while let Some(&up) = parent.get(current) {
        if !seen.insert(current) {
            return Err(KinematicsError::BrokenChain {
                path: path.to_path_buf(),
                element: format!("<link name=\"{current}\">"),
                message: "the joints form a loop".into(),
            });
        }
        current = up;
    }
    Ok(current.to_owned())
}
