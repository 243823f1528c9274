//! A URDF robot as a recording draws it: the primitive visuals of every link below a root
//! link, and each link's pose from the joint positions (one kinematic chain per link, so a
//! gripper's two jaws on one carriage are posed as well as an arm's serial links).

use crate::recorder::Recorder;
use crate::robot::{LinkShape, link_shapes_from_urdf};
use crate::{Result, VizError};
use carina_core::Pose;
use carina_kinematics::SerialChain;
use std::collections::BTreeSet;
use std::path::Path;

/// A robot of a recording: `world/robots/<name>/<link>` for every link under the root that
/// has a primitive visual.
#[derive(Debug, Clone)]
pub struct RecordedRobot {
    name: String,
    shapes: Vec<LinkShape>,
    /// `root_from_link` of every drawn link; `None` for the root itself.
    chains: Vec<(String, Option<SerialChain>)>,
    meshes_skipped: usize,
}

impl RecordedRobot {
    /// Reads the URDF at `path` and keeps the links at or below `root_link` (joints walked
    /// parent to child) that have a primitive visual. Mesh visuals are counted, not drawn.
    pub fn from_urdf(name: &str, path: &Path, root_link: &str) -> Result<Self> {
        let kin = |e: carina_kinematics::KinematicsError| VizError::Robot {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let robot = carina_kinematics::read_robot(path).map_err(kin)?;
        if !robot.links.iter().any(|l| l.name == root_link) {
            return Err(VizError::Robot {
                path: path.to_path_buf(),
                message: format!("no link named {root_link:?} (the root to draw from)"),
            });
        }
        let below = descendants(&robot, root_link);
        let (mut shapes, meshes_skipped) = link_shapes_from_urdf(&robot);
        shapes.retain(|s| below.contains(s.link.as_str()));
        let drawn: BTreeSet<&str> = shapes.iter().map(|s| s.link.as_str()).collect();
        let mut chains = Vec::new();
        for link in drawn {
            let chain = if link == root_link {
                None
            } else {
                Some(
                    carina_kinematics::chain_from_robot(&robot, path, root_link, link)
                        .map_err(kin)?,
                )
            };
            chains.push((link.to_owned(), chain));
        }
        Ok(Self {
            name: name.to_owned(),
            shapes,
            chains,
            meshes_skipped,
        })
    }

    /// A robot drawn as one rigid link (e.g. a tool's primitives already posed in its tip
    /// frame): `world/robots/<name>/<link>`.
    pub fn rigid(name: &str, link: &str, shapes: &[carina_kinematics::LinkShape]) -> Self {
        let shapes = shapes
            .iter()
            .map(|s| LinkShape {
                link: link.to_owned(),
                link_from_shape: s.pose,
                geometry: s.shape,
                rgba: crate::robot::rgba_u8(s.rgba),
            })
            .collect();
        Self {
            name: name.to_owned(),
            shapes,
            chains: vec![(link.to_owned(), None)],
            meshes_skipped: 0,
        }
    }

    /// The robot's name (its entity is `world/robots/<name>`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The shapes drawn.
    pub fn shapes(&self) -> &[LinkShape] {
        &self.shapes
    }

    /// Visuals that were meshes and are not drawn.
    pub fn meshes_skipped(&self) -> usize {
        self.meshes_skipped
    }

    /// `world_from_link` of every drawn link for joint positions `q` (the root's moving joints
    /// from the root down, in chain order; a link's chain takes the first values it needs,
    /// missing ones are 0).
    pub fn world_from_links(&self, world_from_root: &Pose, q: &[f64]) -> Vec<(&str, Pose)> {
        self.chains
            .iter()
            .map(|(link, chain)| {
                let root_from_link = chain.as_ref().map_or(Pose::identity(), |c| c.fk(q));
                (link.as_str(), world_from_root * root_from_link)
            })
            .collect()
    }
}

/// Names of `root` and every link below it.
fn descendants<'a>(robot: &'a urdf_rs::Robot, root: &'a str) -> BTreeSet<&'a str> {
    let mut out = BTreeSet::from([root]);
    let mut grew = true;
    while grew {
        grew = false;
        for j in &robot.joints {
            if out.contains(j.parent.link.as_str()) && out.insert(j.child.link.as_str()) {
                grew = true;
            }
        }
    }
    out
}

impl Recorder {
    /// Logs a robot's shapes once (static), under `world/robots/<name>`.
    pub fn log_recorded_robot(&self, robot: &RecordedRobot) {
        self.log_robot_geometry(&robot.name, &robot.shapes);
    }

    /// Logs a robot's link poses for `world_from_root` and joint positions `q`, rate-limited
    /// as [`Recorder::log_link_poses`]; whether this call was due.
    pub fn log_robot_pose(&self, robot: &RecordedRobot, world_from_root: &Pose, q: &[f64]) -> bool {
        self.log_link_poses(&robot.name, &robot.world_from_links(world_from_root, q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn urdf(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../urdf")
            .join(name)
    }

    #[test]
    fn the_gripper_jaws_ride_the_carriage() {
        let g = RecordedRobot::from_urdf("gripper", &urdf("gripper.urdf"), "gripper_base").unwrap();
        let at = |q: f64| -> Vec<(String, Pose)> {
            g.world_from_links(&Pose::identity(), &[q])
                .into_iter()
                .map(|(l, p)| (l.to_owned(), p))
                .collect()
        };
        let (closed, open) = (at(0.0), at(0.02));
        assert!(closed.len() >= 3, "{closed:?}");
        for ((link, a), (_, b)) in closed.iter().zip(&open) {
            let dx = b.translation.vector.x - a.translation.vector.x;
            let want = if link == "gripper_base" { 0.0 } else { 0.02 };
            assert!((dx - want).abs() < 1e-12, "{link}: moved {dx} m");
        }
    }

    #[test]
    fn an_arm_has_its_links_and_a_bad_root_is_named() {
        let arm = RecordedRobot::from_urdf("ur10e", &urdf("ur10e.urdf"), "base_link").unwrap();
        let links: BTreeSet<&str> = arm.shapes().iter().map(|s| s.link.as_str()).collect();
        assert!(
            links.contains("wrist_3_link") && links.contains("base_link"),
            "{links:?}"
        );
        let poses = arm.world_from_links(&Pose::identity(), &[0.0; 6]);
        assert_eq!(poses.len(), links.len());
        let e = RecordedRobot::from_urdf("x", &urdf("ur10e.urdf"), "nope").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("ur10e.urdf") && msg.contains("nope"), "{msg}");
    }
}
