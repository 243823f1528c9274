//! A robot (arm + tool, or the gripper stage) as a rapier multibody built from URDF.
//!
//! The arm URDF and its tool URDF are merged into one `urdf_rs::Robot` (the tool's links and
//! joints are prefixed `tool/` and its root is bolted to the arm's flange by a fixed joint), then
//! handed to `rapier3d-urdf` with fixed roots and `squeeze_empty_fixed_links = true`: empty
//! frame links (`tool0`, the tool's `flange` and `tcp`) are dropped, which makes each
//! multibody shorter and the step ~20 % faster. Moving joints are looked up by URDF name; the
//! tool centre point is computed by forward kinematics of the URDF chain, not read from a
//! body. Under the `dynamic` joint model (`[sim] joints`) moving joints are driven by
//! acceleration-based joint motors on `JointAxis::AngX` (revolute) / `LinX` (prismatic) — the
//! loader maps each URDF axis to the joint's local x — with the URDF effort as the motor's
//! force cap; under the default `kinematic` one [`PhysRobot::move_to`] places them at their
//! set-points each step and the multibody serves only for forward kinematics. Collision meshes
//! are not left to the loader: see [`crate::robot_mesh`].

use crate::convert::pose_to_rapier;
use crate::robot_mesh::{attach_meshes, loader_copy};
use crate::{Result, SimError};
use carina_core::Pose;
use carina_core::scene::JointModel;
use carina_kinematics::CollisionMeshes;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use std::path::Path;
use urdf_rs::{Joint, JointType, LinkName, Robot};

/// Prefix given to the tool's links and joints in the merged robot.
pub const TOOL_PREFIX: &str = "tool/";

/// Motor gains of the joint servo (acceleration-based model: stiffness 1/s², damping 1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoGains {
    /// Position gain (1/s²).
    pub stiffness: f32,
    /// Velocity gain (1/s).
    pub damping: f32,
}

impl Default for ServoGains {
    /// Stiffness 1e8, damping 2e4: the values measured to track a 2 mm/s line within 0.012 mm
    /// at 1/240 s with 4 substeps.
    fn default() -> Self {
        Self {
            stiffness: 1.0e8,
            damping: 2.0e4,
        }
    }
}

/// One collider of a robot and the URDF link it belongs to.
#[derive(Debug, Clone)]
pub struct RobotCollider {
    /// The rapier collider.
    pub handle: ColliderHandle,
    /// The URDF link name (tool links carry [`TOOL_PREFIX`]).
    pub link: String,
}

/// A robot inserted in the physics world.
#[derive(Debug, Clone)]
pub struct PhysRobot {
    /// Handle of the first moving joint (identifies the multibody).
    pub(crate) anchor: MultibodyJointHandle,
    /// Multibody link id of each moving joint, in `joint_names` order.
    pub(crate) link_ids: Vec<usize>,
    /// Whether each joint is prismatic (else revolute).
    pub(crate) prismatic: Vec<bool>,
    /// Colliders with their link names.
    pub(crate) colliders: Vec<RobotCollider>,
}

/// Reads a URDF file as `rapier3d-urdf` would (errors name the file).
pub fn read_urdf(path: &Path) -> Result<Robot> {
    Ok(carina_kinematics::read_robot(path)?)
}

/// Merges `tool` into `arm`: tool names get [`TOOL_PREFIX`], and a fixed joint `tool_mount`
/// bolts the tool's `tool_root_link` to the arm's `flange_link`.
pub fn merge_tool(
    arm: &Robot,
    arm_path: &Path,
    flange_link: &str,
    tool: &Robot,
    tool_path: &Path,
    tool_root_link: &str,
) -> Result<Robot> {
    if !arm.links.iter().any(|l| l.name == flange_link) {
        return Err(SimError::Urdf {
            path: arm_path.to_path_buf(),
            element: format!("<link name=\"{flange_link}\">"),
            message: "the flange link the tool is mounted on does not exist".into(),
        });
    }
    if !tool.links.iter().any(|l| l.name == tool_root_link) {
        return Err(SimError::Urdf {
            path: tool_path.to_path_buf(),
            element: format!("<link name=\"{tool_root_link}\">"),
            message: "the tool's mounting link does not exist".into(),
        });
    }
    let mut merged = arm.clone();
    for l in &tool.links {
        let mut l = l.clone();
        l.name = format!("{TOOL_PREFIX}{}", l.name);
        merged.links.push(l);
    }
    for j in &tool.joints {
        let mut j = j.clone();
        j.name = format!("{TOOL_PREFIX}{}", j.name);
        j.parent.link = format!("{TOOL_PREFIX}{}", j.parent.link);
        j.child.link = format!("{TOOL_PREFIX}{}", j.child.link);
        merged.joints.push(j);
    }
    merged.joints.push(Joint {
        name: "tool_mount".into(),
        joint_type: JointType::Fixed,
        origin: urdf_rs::Pose::default(),
        parent: LinkName {
            link: flange_link.into(),
        },
        child: LinkName {
            link: format!("{TOOL_PREFIX}{tool_root_link}"),
        },
        axis: urdf_rs::Axis::default(),
        limit: urdf_rs::JointLimit::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    });
    Ok(merged)
}

/// rapier3d-urdf 0.36 squeezes an *empty* root link away and anchors its fixed children at
/// the loader's shift, dropping their joint origins: REP-103's empty `base_link` with
/// `base_link_inertia` at Rz(π) would stand rotated by π. An empty root therefore gets a token
/// mass (1 kg, 1e-3 kg·m²) in the copy the loader sees, so that it stays the anchor; the root
/// is fixed, so the mass moves nothing. `None` when no root is empty.
fn anchor_empty_roots(robot: &Robot) -> Option<Robot> {
    let children: std::collections::HashSet<&str> =
        robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let is_root = |l: &urdf_rs::Link| !children.contains(l.name.as_str());
    let is_empty = |l: &urdf_rs::Link| {
        let i = &l.inertial.inertia;
        l.visual.is_empty()
            && l.collision.is_empty()
            && l.inertial.mass.value == 0.0
            && [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz] == [0.0; 6]
    };
    if !robot.links.iter().any(|l| is_root(l) && is_empty(l)) {
        return None;
    }
    let mut copy = robot.clone();
    for l in copy.links.iter_mut().filter(|l| is_root(l) && is_empty(l)) {
        l.inertial.mass.value = 1.0;
        let i = &mut l.inertial.inertia;
        (i.ixx, i.iyy, i.izz) = (1e-3, 1e-3, 1e-3);
    }
    Some(copy)
}

/// What to insert and how.
pub struct RobotSpec<'a> {
    /// The (merged) robot description.
    pub robot: &'a Robot,
    /// The file it came from (for error messages).
    pub path: &'a Path,
    /// `world_from_root`: where the URDF's root link stands (the controller's base composed
    /// with [`carina_kinematics::ArmModel::base_from_root`]).
    pub world_from_root: Pose,
    /// Moving joints to drive, in order.
    pub joint_names: &'a [String],
    /// Initial joint positions (rad or m), one per joint.
    pub q0: &'a [f64],
    /// Motor force/torque caps (N·m or N), one per joint.
    pub max_effort: &'a [f64],
    /// Servo gains.
    pub gains: ServoGains,
    /// The robot's loaded collision meshes (link names as in `robot`) and its collision-free
    /// links ([`crate::robot_mesh::load_meshes`]).
    pub meshes: &'a CollisionMeshes,
}

impl PhysRobot {
    /// Inserts the robot into `world` at its base pose and initial joint positions.
    pub fn insert(world: &mut PhysicsWorld, spec: &RobotSpec<'_>) -> Result<PhysRobot> {
        let n = spec.joint_names.len();
        if spec.q0.len() != n || spec.max_effort.len() != n {
            return Err(SimError::Physics(format!(
                "{}: {} joints but {} initial positions / {} efforts",
                spec.path.display(),
                n,
                spec.q0.len(),
                spec.max_effort.len()
            )));
        }
        let options = UrdfLoaderOptions {
            make_roots_fixed: true,
            squeeze_empty_fixed_links: true,
            enable_joint_collisions: false,
            shift: pose_to_rapier(&spec.world_from_root),
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            ..UrdfLoaderOptions::default()
        };
        let anchored = anchor_empty_roots(spec.robot);
        let for_loader = loader_copy(anchored.as_ref().unwrap_or(spec.robot), spec.meshes);
        let blueprint = options.collider_blueprint.clone();
        let mut urdf = UrdfRobot::from_robot(&for_loader, options, Path::new("."));
        attach_meshes(&mut urdf, spec.robot, spec.meshes, &blueprint)?;
        // Names of the link of every collider, before insertion consumes the robot.
        let link_names: Vec<String> = urdf
            .links
            .iter()
            .map(|l| spec.robot.links[l.urdf_link_index].name.clone())
            .collect();
        let joint_names: Vec<String> = urdf
            .joints
            .iter()
            .map(|j| spec.robot.joints[j.urdf_joint_index].name.clone())
            .collect();
        let handles = urdf.insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            UrdfMultibodyOptions::empty(),
        );
        let mut colliders = Vec::new();
        for (link, name) in handles.links.iter().zip(&link_names) {
            for c in &link.colliders {
                colliders.push(RobotCollider {
                    handle: c.handle,
                    link: name.clone(),
                });
            }
        }
        let mut link_ids = Vec::with_capacity(n);
        let mut prismatic = Vec::with_capacity(n);
        let mut anchor = None;
        for name in spec.joint_names {
            let Some(k) = joint_names.iter().position(|j| j == name) else {
                return Err(SimError::Urdf {
                    path: spec.path.to_path_buf(),
                    element: format!("<joint name=\"{name}\">"),
                    message: "joint not found".into(),
                });
            };
            let Some(h) = handles.joints[k].joint else {
                return Err(SimError::Physics(format!(
                    "{}: joint `{name}` could not be inserted into a multibody",
                    spec.path.display()
                )));
            };
            let Some((_, link_id)) = world.multibody_joints.get(h) else {
                return Err(SimError::Physics(format!(
                    "joint `{name}` has no multibody"
                )));
            };
            let urdf_joint = spec.robot.joints.iter().find(|j| &j.name == name);
            let is_prismatic = urdf_joint.is_some_and(|j| j.joint_type == JointType::Prismatic);
            link_ids.push(link_id);
            prismatic.push(is_prismatic);
            anchor.get_or_insert(h);
        }
        let Some(anchor) = anchor else {
            return Err(SimError::Physics(format!(
                "{}: no moving joint to drive",
                spec.path.display()
            )));
        };
        let robot = PhysRobot {
            anchor,
            link_ids,
            prismatic,
            colliders,
        };
        robot.configure_motors(world, spec.max_effort, spec.gains)?;
        robot.set_positions(world, spec.q0)?;
        Ok(robot)
    }

    fn axis(&self, i: usize) -> JointAxis {
        if self.prismatic[i] {
            JointAxis::LinX
        } else {
            JointAxis::AngX
        }
    }

    fn configure_motors(
        &self,
        world: &mut PhysicsWorld,
        effort: &[f64],
        gains: ServoGains,
    ) -> Result<()> {
        let (mb, _) = self.multibody_mut(world)?;
        for (i, &id) in self.link_ids.iter().enumerate() {
            let axis = self.axis(i);
            let Some(link) = mb.link_mut(id) else {
                return Err(SimError::Physics(format!("missing multibody link {id}")));
            };
            let data = &mut link.joint.data;
            data.set_motor_model(axis, MotorModel::AccelerationBased);
            data.set_motor(axis, 0.0, 0.0, gains.stiffness, gains.damping);
            data.set_motor_max_force(axis, effort[i] as f32);
        }
        Ok(())
    }

    pub(crate) fn multibody_mut<'w>(
        &self,
        world: &'w mut PhysicsWorld,
    ) -> Result<(&'w mut Multibody, usize)> {
        world
            .multibody_joints
            .get_mut(self.anchor)
            .ok_or_else(|| SimError::Physics("robot multibody vanished".into()))
    }

    pub(crate) fn multibody<'w>(&self, world: &'w PhysicsWorld) -> Result<&'w Multibody> {
        world
            .multibody_joints
            .get(self.anchor)
            .map(|(mb, _)| mb)
            .ok_or_else(|| SimError::Physics("robot multibody vanished".into()))
    }

    /// The world's rigid bodies and this robot's multibody, borrowed together.
    fn bodies_and_multibody<'w>(
        &self,
        world: &'w mut PhysicsWorld,
    ) -> Result<(&'w mut RigidBodySet, &'w mut Multibody)> {
        let PhysicsWorld {
            bodies,
            multibody_joints,
            ..
        } = world;
        match multibody_joints.get_mut(self.anchor) {
            Some((mb, _)) => Ok((bodies, mb)),
            None => Err(SimError::Physics("robot multibody vanished".into())),
        }
    }

    /// Teleports the joints to `q` (at rest) and updates the link bodies.
    pub fn set_positions(&self, world: &mut PhysicsWorld, q: &[f64]) -> Result<()> {
        let current = self.positions(world)?;
        let (bodies, mb) = self.bodies_and_multibody(world)?;
        // The first forward kinematics fixes the root's dof count (a fixed root still counts
        // six before it).
        mb.forward_kinematics(bodies, true);
        let mut disp = vec![0.0_f32; mb.ndofs()];
        for (i, &id) in self.link_ids.iter().enumerate() {
            let Some(link) = mb.link(id) else {
                return Err(SimError::Physics(format!("missing multibody link {id}")));
            };
            disp[link.assembly_id()] = (q[i] - current[i]) as Real;
        }
        mb.apply_displacements(&disp);
        for v in mb.generalized_velocity_mut().iter_mut() {
            *v = 0.0;
        }
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
        Ok(())
    }

    /// One step's command under `joints`: kinematic joints are placed at `q`
    /// ([`Self::move_to`]); dynamic ones get `q` and the feed-forward `qd` as their motors'
    /// targets ([`Self::set_targets`]).
    pub fn follow(
        &self,
        world: &mut PhysicsWorld,
        joints: JointModel,
        q: &[f64],
        qd: &[f64],
        gains: ServoGains,
    ) -> Result<()> {
        match joints {
            JointModel::Kinematic => self.move_to(world, q),
            JointModel::Dynamic => self.set_targets(world, q, qd, gains),
        }
    }

    /// Places the joints at `q` for one step of the kinematic joint model: the displacement
    /// from the current joints, one forward kinematics of the chain, the link bodies moved
    /// (their velocities and mass properties are left alone: no dynamics are integrated, so
    /// nothing reads them).
    pub fn move_to(&self, world: &mut PhysicsWorld, q: &[f64]) -> Result<()> {
        let (bodies, mb) = self.bodies_and_multibody(world)?;
        let mut disp = vec![0.0_f32; mb.ndofs()];
        for (i, &id) in self.link_ids.iter().enumerate() {
            let Some(link) = mb.link(id) else {
                return Err(SimError::Physics(format!("missing multibody link {id}")));
            };
            let current = link.joint().coords()[self.coord(i)];
            disp[link.assembly_id()] = q[i] as Real - current;
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(bodies, true);
        // Writing each link's pose through `set_position` flags it as a user change, so
        // rapier's collision detection moves the link's colliders with it.
        for link in mb.links() {
            if let Some(rb) = bodies.get_mut(link.rigid_body_handle()) {
                rb.set_position(*link.local_to_world(), false);
            }
        }
        Ok(())
    }

    /// Joint coordinate index in `coords()` for joint `i`.
    fn coord(&self, i: usize) -> usize {
        if self.prismatic[i] { 0 } else { 3 }
    }

    /// Actual joint positions (rad or m).
    pub fn positions(&self, world: &PhysicsWorld) -> Result<Vec<f64>> {
        let mb = self.multibody(world)?;
        self.link_ids
            .iter()
            .enumerate()
            .map(|(i, &id)| {
                mb.link(id)
                    .map(|l| l.joint().coords()[self.coord(i)] as f64)
                    .ok_or_else(|| SimError::Physics(format!("missing multibody link {id}")))
            })
            .collect()
    }

    /// Sets the servo targets (position and feed-forward velocity per joint).
    pub fn set_targets(
        &self,
        world: &mut PhysicsWorld,
        q: &[f64],
        qd: &[f64],
        gains: ServoGains,
    ) -> Result<()> {
        let (mb, _) = self.multibody_mut(world)?;
        for (i, &id) in self.link_ids.iter().enumerate() {
            let axis = self.axis(i);
            let Some(link) = mb.link_mut(id) else {
                return Err(SimError::Physics(format!("missing multibody link {id}")));
            };
            link.joint.data.set_motor(
                axis,
                q[i] as Real,
                qd[i] as Real,
                gains.stiffness,
                gains.damping,
            );
        }
        Ok(())
    }

    /// Colliders with their link names.
    pub fn colliders(&self) -> &[RobotCollider] {
        &self.colliders
    }

    /// `world_from_link` of every rigid body link, by URDF link name (f32 precision).
    pub fn link_pose(&self, world: &PhysicsWorld, collider: ColliderHandle) -> Option<Pose> {
        world
            .colliders
            .get(collider)
            .map(|c| crate::convert::pose_from_rapier(c.position()))
    }
}
