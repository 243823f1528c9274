//! Collision checks of a planned cut against the cell's own geometry, before it runs.
//!
//! The shapes are the URDF `<collision>` boxes, cylinders and spheres as parry3d shapes, and
//! its meshes as their convex hulls, as the simulator collides them (loaded by
//! [`carina_kinematics::mesh`]; parry is geometry, not the physics engine: the planner uses
//! it on both backends). The
//! tool's solids are posed from the tip; the obstacles (gripper jaws and carriage, …) are
//! posed in the trachea frame. A cut is checked at every tip sample with the tool at the
//! cutting orientation; the approach and leave slide along the electrode axis, so the tip is
//! their foremost point and the cut's own samples bound them.

use crate::tool::trachea_from_tool_rotation;
use crate::{PlannedPath, PlannerError, Result};
use carina_core::Pose;
use carina_core::pose::pose_from_xyz_rpy;
use carina_kinematics::mesh::{CollisionMeshes, MeshSearch, collision_meshes};
use carina_kinematics::{chain_from_robot, read_robot};
use nalgebra::{Isometry3, Translation3};
use parry3d::math::{Pose as PPose, Rot3, Vec3};
use parry3d::shape::{Ball, Capsule, Cuboid, SharedShape};
use std::path::Path;

/// One collision shape of a robot, posed in some frame.
#[derive(Clone)]
pub struct Solid {
    /// `link[k]` of the URDF it came from.
    pub name: String,
    /// `frame_from_solid` (the URDF element's own frame: a cylinder runs along its z).
    pub pose: Pose,
    /// The shape, in millimetres (the planner's parry query unit).
    pub shape: SharedShape,
}

impl std::fmt::Debug for Solid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solid")
            .field("name", &self.name)
            .field("pose", &self.pose)
            .finish_non_exhaustive()
    }
}

/// The unit of every parry query (1 mm in metres): parry's GJK works to absolute tolerances
/// meant for metre-sized shapes, and at the metre scale it reports millimetre shapes 5 mm
/// apart as touching (measured with parry3d 0.31, f32); in millimetres it is exact.
pub(crate) const UNIT_M: f64 = 1e-3;

/// A length in query units.
fn q(len_m: f64) -> f32 {
    (len_m / UNIT_M) as f32
}

pub(crate) fn to_parry(p: &Pose) -> PPose {
    let r = p.rotation.quaternion();
    let t = p.translation.vector;
    PPose::from_parts(
        Vec3::new(q(t.x), q(t.y), q(t.z)),
        Rot3::from_xyzw(r.i as f32, r.j as f32, r.k as f32, r.w as f32).normalize(),
    )
}

/// Where the collision meshes of a URDF are found and which links may go without: the
/// scene's mesh search path and an arm's `collision_free_links`, read as the simulator reads
/// them (a listed link whose mesh cannot be loaded has no solids; the simulator warns).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshLookup {
    /// The `package://` search path.
    pub search: MeshSearch,
    /// Links that may go without collision geometry.
    pub collision_free_links: Vec<String>,
}

impl MeshLookup {
    /// The collision meshes of `robot`, read from `path`.
    pub fn load(&self, robot: &urdf_rs::Robot, path: &Path) -> Result<CollisionMeshes> {
        Ok(collision_meshes(
            robot,
            path,
            &self.search,
            &self.collision_free_links,
        )?)
    }
}

/// The collision solids of the URDF at `path`, posed in `root_link`'s frame, with the moving
/// joints at `joints` (name → position; unnamed ones at 0). Meshes are found relative to the
/// URDF, or through `ROS_PACKAGE_PATH`; one that cannot be loaded is an error.
pub fn urdf_solids(path: &Path, root_link: &str, joints: &[(&str, f64)]) -> Result<Vec<Solid>> {
    let robot = read_robot(path)?;
    let lookup = MeshLookup {
        search: MeshSearch::with_ros_package_path(Vec::new()),
        collision_free_links: Vec::new(),
    };
    let meshes = lookup.load(&robot, path)?;
    let mut out = Vec::new();
    for link in &robot.links {
        if link.collision.is_empty() {
            continue;
        }
        let root_from_link = if link.name == root_link {
            Pose::identity()
        } else {
            let chain = chain_from_robot(&robot, path, root_link, &link.name)?;
            let q: Vec<f64> = chain
                .moving_joints()
                .map(|e| {
                    joints
                        .iter()
                        .find(|(n, _)| *n == e.joint_name)
                        .map_or(0.0, |j| j.1)
                })
                .collect();
            chain.fk(&q)
        };
        for mut solid in link_solids(link, path, &meshes)? {
            solid.pose = root_from_link * solid.pose;
            out.push(solid);
        }
    }
    Ok(out)
}

/// The `<collision>` solids of one URDF link, posed in the link's frame (`path` names the
/// file in errors), its meshes from `meshes` (none for a link left collision-free there).
pub(crate) fn link_solids(
    link: &urdf_rs::Link,
    path: &Path,
    meshes: &CollisionMeshes,
) -> Result<Vec<Solid>> {
    let mut out = Vec::new();
    if meshes.is_collision_free(&link.name) {
        return Ok(out);
    }
    for (k, c) in link.collision.iter().enumerate() {
        let o = &c.origin;
        let link_from_geom = pose_from_xyz_rpy(*o.xyz, *o.rpy);
        let name = format!("{}[{k}]", link.name);
        let (shape, geom_from_shape) = match &c.geometry {
            urdf_rs::Geometry::Box { size } => (
                SharedShape::new(Cuboid::new(Vec3::new(
                    q(size[0] / 2.0),
                    q(size[1] / 2.0),
                    q(size[2] / 2.0),
                ))),
                Pose::identity(),
            ),
            urdf_rs::Geometry::Cylinder { radius, length } => {
                // As a capsule along z (the cylinder plus its radius at the ends: a little
                // conservative, and robust in parry's distance query at millimetre sizes).
                let h = q(length / 2.0);
                let capsule =
                    Capsule::new(Vec3::new(0.0, 0.0, -h), Vec3::new(0.0, 0.0, h), q(*radius));
                (SharedShape::new(capsule), Pose::identity())
            }
            urdf_rs::Geometry::Sphere { radius } => {
                (SharedShape::new(Ball::new(q(*radius))), Pose::identity())
            }
            urdf_rs::Geometry::Mesh { filename, .. } => (
                mesh_hull(meshes, link, k, filename, path)?,
                Pose::identity(),
            ),
            other => {
                return Err(PlannerError::invalid(
                    "urdf_solids",
                    format!("{}: {name}", path.display()),
                    format!(
                        "collision geometry {other:?} is not supported (box, cylinder, sphere)"
                    ),
                ));
            }
        };
        out.push(Solid {
            name,
            pose: link_from_geom * geom_from_shape,
            shape,
        });
    }
    Ok(out)
}

/// The convex hull (query units) of the loaded mesh of `link`'s collision element `k`.
fn mesh_hull(
    meshes: &CollisionMeshes,
    link: &urdf_rs::Link,
    k: usize,
    filename: &str,
    path: &Path,
) -> Result<SharedShape> {
    let field = || format!("{}: {}[{k}] mesh `{filename}`", path.display(), link.name);
    let Some(m) = meshes
        .meshes
        .iter()
        .find(|m| m.link == link.name && m.index == k)
    else {
        return Err(PlannerError::invalid(
            "urdf_solids",
            field(),
            "mesh not loaded",
        ));
    };
    let points: Vec<Vec3> = m
        .mesh
        .vertices_m
        .iter()
        .map(|v| Vec3::new(q(v[0]), q(v[1]), q(v[2])))
        .collect();
    SharedShape::convex_hull(&points).ok_or_else(|| {
        PlannerError::invalid(
            "urdf_solids",
            field(),
            "the mesh's vertices span no volume (no convex hull)",
        )
    })
}

/// The cautery tool's solids posed from its tip: `tcp_from_solid` for the tool URDF at
/// `path` (root `flange`, tip `tcp`).
pub fn tool_solids(path: &Path) -> Result<Vec<Solid>> {
    let tcp_from_flange = carina_kinematics::load_fixed_transform(path, "tcp", "flange")?;
    let mut solids = urdf_solids(path, "flange", &[])?;
    for s in &mut solids {
        s.pose = tcp_from_flange * s.pose;
    }
    Ok(solids)
}

/// A collision a plan would run into.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// The tool solid.
    pub tool: String,
    /// The obstacle.
    pub obstacle: String,
    /// Index of the tip sample in the path.
    pub sample: usize,
    /// Their separation (m; 0 when they overlap).
    pub distance_m: f64,
}

/// The first tip sample of `path` at which a tool solid (posed from the tcp) comes within
/// `margin_m` of an obstacle (posed in the trachea frame), the tool at `pitch_rad`.
pub fn first_collision(
    path: &PlannedPath,
    pitch_rad: f64,
    tool_from_tcp: &[Solid],
    obstacles_in_trachea: &[Solid],
    margin_m: f64,
) -> Option<Collision> {
    let rot = trachea_from_tool_rotation(pitch_rad);
    let obstacles: Vec<(PPose, &Solid)> = obstacles_in_trachea
        .iter()
        .map(|o| (to_parry(&o.pose), o))
        .collect();
    for (sample, p) in path.points_in_trachea.iter().enumerate() {
        let trachea_from_tcp = Isometry3::from_parts(Translation3::from(p.coords), rot);
        for t in tool_from_tcp {
            let pt = to_parry(&(trachea_from_tcp * t.pose));
            for (po, o) in &obstacles {
                // An unsupported pair counts as touching: a check that cannot tell says no.
                let d = parry3d::query::distance(&pt, t.shape.as_ref(), po, o.shape.as_ref())
                    .map_or(0.0, |d| f64::from(d.distance) * UNIT_M);
                if d < margin_m {
                    return Some(Collision {
                        tool: t.name.clone(),
                        obstacle: o.name.clone(),
                        sample,
                        distance_m: d,
                    });
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parry_distance_between_a_needle_and_a_jaw_in_query_units() {
        // A needle beside a jaw, 5 mm apart: the case parry gets wrong at the metre scale.
        let c = SharedShape::new(Capsule::new(
            Vec3::new(0.0, 0.0, q(-0.0025)),
            Vec3::new(0.0, 0.0, q(0.0025)),
            q(0.0004),
        ));
        let b = SharedShape::new(Cuboid::new(Vec3::new(q(0.003), q(0.002), q(0.0125))));
        let pc = to_parry(&Pose::translation(0.0026, -0.0017, -0.0057));
        let pb = to_parry(&Pose::translation(0.011, -0.004, 0.0065));
        let d = parry3d::query::distance(&pc, c.as_ref(), &pb, b.as_ref()).unwrap();
        // From the needle's axis at (2.6, −1.7) mm to the jaw's edge at (8, −2) mm, less its radius.
        let expect_m = (0.0054_f64.powi(2) + 0.0003_f64.powi(2)).sqrt() - 0.0004;
        assert!(
            (f64::from(d.distance) * UNIT_M - expect_m).abs() < 1e-6,
            "{d:?}"
        );
    }
}
