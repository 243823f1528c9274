//! The collision meshes of a robot as rapier colliders.
//!
//! `rapier3d-urdf` is never handed a mesh: without its mesh features it drops one silently,
//! and with them it drops one it cannot load just as silently and resolves no `package://`.
//! The meshes are loaded by [`carina_kinematics::mesh`] instead (errors name link and file),
//! the loader sees each mesh element as an empty box (which it skips, and which keeps the link
//! from being squeezed away as empty), and each mesh becomes one collider on its link's body,
//! at the element's `<origin>`, built from the same blueprint as the primitives (density 0:
//! the URDF's `<inertial>` gives the mass), so that groups, hooks and owners are set on it as
//! on any other collider of the link.
//!
//! The collider is the mesh's **convex hull**. A hull is a solid: a link driven into the plate
//! meets it with a contact normal and depth as a primitive does, where a triangle mesh is a
//! hollow surface (tunnelling, no inside, poor trimesh–trimesh manifolds). It is
//! conservative — it contains the mesh, so a contact is reported no later than with the mesh
//! itself (concave pockets are filled) — and it is cheap and deterministic to build. A convex
//! decomposition would follow concave links more closely at a load-time cost that depends on
//! tuning parameters; an arm's collision meshes are already near-convex per link.

use crate::convert::{pose_to_rapier, vec_to_rapier};
use crate::{Result, SimError};
use carina_core::scene::Scene;
use carina_kinematics::mesh::{CollisionMesh, CollisionMeshes, MeshSearch, collision_meshes};
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfCollider, UrdfRobot};
use std::path::Path;

/// The mesh search path of `scene`: its `robots.mesh_search_path` (relative to the scene
/// file), then `ROS_PACKAGE_PATH`. A listed directory that does not exist is an error naming
/// the field.
pub fn scene_mesh_search(scene: &Scene) -> Result<MeshSearch> {
    let mut dirs = Vec::new();
    for (i, d) in scene.robots.mesh_search_path.iter().enumerate() {
        let dir = scene.resolve(d);
        if !dir.is_dir() {
            return Err(SimError::Scene {
                path: scene.source.clone(),
                field: format!("robots.mesh_search_path[{i}]"),
                message: format!("directory {} does not exist", dir.display()),
            });
        }
        dirs.push(dir);
    }
    Ok(MeshSearch::with_ros_package_path(dirs))
}

/// The collision meshes of the URDF `robot` read from `path`, their links renamed with
/// `prefix` (the merged robot's names); `collision_free_links` (unprefixed) may go without.
pub fn load_meshes(
    robot: &urdf_rs::Robot,
    path: &Path,
    search: &MeshSearch,
    collision_free_links: &[String],
    prefix: &str,
) -> Result<CollisionMeshes> {
    let mut m = collision_meshes(robot, path, search, collision_free_links)?;
    for c in &mut m.meshes {
        c.link = format!("{prefix}{}", c.link);
    }
    for c in &mut m.collision_free {
        c.link = format!("{prefix}{}", c.link);
    }
    Ok(m)
}

/// The copy of `robot` the URDF loader sees: every mesh element, and every element of a
/// collision-free link, an empty box (the loader makes no collider of one).
pub(crate) fn loader_copy(robot: &urdf_rs::Robot, meshes: &CollisionMeshes) -> urdf_rs::Robot {
    let mut copy = robot.clone();
    for link in &mut copy.links {
        let free = meshes.is_collision_free(&link.name);
        for c in &mut link.collision {
            if free || matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }) {
                c.geometry = urdf_rs::Geometry::Box {
                    size: urdf_rs::Vec3([0.0; 3]),
                };
            }
        }
    }
    copy
}

/// Adds each mesh's hull collider to its link in `urdf` (built from `robot`, whose link
/// names the meshes use), from `blueprint`.
pub(crate) fn attach_meshes(
    urdf: &mut UrdfRobot,
    robot: &urdf_rs::Robot,
    meshes: &CollisionMeshes,
    blueprint: &ColliderBuilder,
) -> Result<()> {
    for m in &meshes.meshes {
        let Some(link) = urdf
            .links
            .iter_mut()
            .find(|l| robot.links[l.urdf_link_index].name == m.link)
        else {
            return Err(SimError::Physics(format!(
                "link `{}` of collision mesh {} has no body",
                m.link,
                m.file.display()
            )));
        };
        let mut b = blueprint.clone();
        b.shape = hull(m)?;
        link.colliders.push(UrdfCollider {
            collider: b.position(pose_to_rapier(&m.link_from_mesh)).build(),
            visual: None,
        });
    }
    Ok(())
}

/// The convex hull of a mesh's vertices.
fn hull(m: &CollisionMesh) -> Result<SharedShape> {
    let points: Vec<Vector> = m
        .mesh
        .vertices_m
        .iter()
        .map(|v| vec_to_rapier(&nalgebra::Vector3::from(*v)))
        .collect();
    SharedShape::convex_hull(&points).ok_or_else(|| SimError::Urdf {
        path: m.file.clone(),
        element: format!("<link name=\"{}\"> <collision> {}", m.link, m.index),
        message: "the mesh's vertices span no volume (no convex hull)".into(),
    })
}
