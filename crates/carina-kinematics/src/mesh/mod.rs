//! The collision meshes of a URDF, for every consumer (physics, planner, scene check): each
//! `<collision><geometry><mesh filename scale>` is resolved ([`MeshSearch`]: `package://`
//! through a search path as `ROS_PACKAGE_PATH` does, `file://`, absolute, or relative to the
//! URDF) and loaded ([`load_mesh_file`]: STL, OBJ, COLLADA) in metres, in its link's frame.
//!
//! A collision mesh that cannot be loaded is a [`KinematicsError::Mesh`] naming the URDF, the
//! link and the file, unless the caller lists the link as collision-free: then the whole link
//! is reported in [`CollisionMeshes::collision_free`] (its consumer gives it no collision
//! geometry and warns, [`CollisionFreeLink::warning`]).

mod load;
mod resolve;

pub use load::{MAX_MESH_BYTES, MeshData, load_mesh_file};
pub use resolve::{MeshSearch, ROS_PACKAGE_PATH};

use crate::{KinematicsError, Result};
use carina_core::Pose;
use carina_core::pose::pose_from_xyz_rpy;
use std::path::{Path, PathBuf};

/// One loaded `<collision>` mesh of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionMesh {
    /// The link.
    pub link: String,
    /// The element's index among the link's `<collision>` elements.
    pub index: usize,
    /// `link_from_mesh` (the element's `<origin>`).
    pub link_from_mesh: Pose,
    /// The resolved mesh file.
    pub file: PathBuf,
    /// The triangles, in the element's frame (m, `<mesh scale>` applied).
    pub mesh: MeshData,
}

/// A link listed as collision-free whose collision mesh could not be loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CollisionFreeLink {
    /// The link.
    pub link: String,
    /// The mesh `filename` as the URDF writes it.
    pub file: String,
    /// Why it could not be loaded.
    pub reason: String,
}

impl CollisionFreeLink {
    /// The warning a run prints for it, naming the URDF at `urdf`, the link and the file.
    pub fn warning(&self, urdf: &Path) -> String {
        format!(
            "warning: {}: link `{}` is collision-free: its collision mesh `{}` cannot be \
             loaded ({}), and the scene lists the link in collision_free_links",
            urdf.display(),
            self.link,
            self.file,
            self.reason
        )
    }
}

/// The collision meshes of a URDF.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CollisionMeshes {
    /// Every loaded mesh, in file order.
    pub meshes: Vec<CollisionMesh>,
    /// Listed links left without collision geometry (none of their elements, primitive or
    /// mesh, is to be used).
    pub collision_free: Vec<CollisionFreeLink>,
}

impl CollisionMeshes {
    /// Whether `link` was left collision-free.
    pub fn is_collision_free(&self, link: &str) -> bool {
        self.collision_free.iter().any(|c| c.link == link)
    }
}

/// Loads every `<collision>` mesh of `robot` (read from `urdf_path`; relative files are
/// relative to it), resolving `package://` through `search`. A mesh that cannot be resolved
/// or loaded is an error naming the URDF, the link and the file (and the paths tried), unless
/// its link is in `collision_free_links`.
pub fn collision_meshes(
    robot: &urdf_rs::Robot,
    urdf_path: &Path,
    search: &MeshSearch,
    collision_free_links: &[String],
) -> Result<CollisionMeshes> {
    let mut out = CollisionMeshes::default();
    for link in &robot.links {
        let mut loaded = Vec::new();
        let mut failed = None;
        for (index, c) in link.collision.iter().enumerate() {
            let urdf_rs::Geometry::Mesh { filename, scale } = &c.geometry else {
                continue;
            };
            let scale = scale.map_or([1.0; 3], |s| s.0);
            let mesh = search
                .resolve(filename, urdf_path)
                .and_then(|file| load_mesh_file(&file, scale).map(|m| (file, m)));
            match mesh {
                Ok((file, mesh)) => loaded.push(CollisionMesh {
                    link: link.name.clone(),
                    index,
                    link_from_mesh: pose_from_xyz_rpy(*c.origin.xyz, *c.origin.rpy),
                    file,
                    mesh,
                }),
                Err(message) if collision_free_links.contains(&link.name) => {
                    failed = Some(CollisionFreeLink {
                        link: link.name.clone(),
                        file: filename.clone(),
                        reason: message,
                    });
                    break;
                }
                Err(message) => {
                    return Err(KinematicsError::Mesh {
                        path: urdf_path.to_path_buf(),
                        link: link.name.clone(),
                        file: filename.clone(),
                        message,
                    });
                }
            }
        }
        match failed {
            Some(f) => out.collision_free.push(f),
            None => out.meshes.extend(loaded),
        }
    }
    Ok(out)
}

/// How many `<collision>` elements each link has: `(link, primitives, meshes)`, in file
/// order, links without collision elements left out.
pub fn collision_counts(robot: &urdf_rs::Robot) -> Vec<(String, usize, usize)> {
    robot
        .links
        .iter()
        .filter(|l| !l.collision.is_empty())
        .map(|l| {
            let meshes = l
                .collision
                .iter()
                .filter(|c| matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }))
                .count();
            (l.name.clone(), l.collision.len() - meshes, meshes)
        })
        .collect()
}
