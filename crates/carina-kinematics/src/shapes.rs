//! The primitive shapes of a URDF (`<visual>` or `<collision>` boxes, cylinders, spheres),
//! posed in one link's frame with the moving joints at zero, and their colours: what a
//! renderer draws and what a detector fits, read from the same file.

use crate::urdf_load::{chain_from_robot, read_robot};
use crate::{KinematicsError, Result};

use carina_core::Pose;
use carina_core::pose::pose_from_xyz_rpy;
use std::path::Path;

/// A URDF primitive, centred on its own frame (a cylinder runs along its z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UrdfShape {
    /// A box of full size `size_m`.
    Box {
        /// Full extents along x, y, z (m).
        size_m: [f64; 3],
    },
    /// A cylinder along z from `-length_m/2` to `+length_m/2`.
    Cylinder {
        /// Radius (m).
        radius_m: f64,
        /// Length (m).
        length_m: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius_m: f64,
    },
}

/// Which elements of a link to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShapeSet {
    /// `<visual>`: what a camera sees.
    Visual,
    /// `<collision>`: what must not touch.
    Collision,
}

/// One primitive of a URDF, posed in the root link's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// `link[k]`: the link and the element's index in it.
    pub name: String,
    /// `root_from_shape`.
    pub pose: Pose,
    /// The primitive.
    pub shape: UrdfShape,
    /// The visual's material colour (RGBA in [0, 1]) when it names one with a colour, inline
    /// or defined at the top of the file.
    pub rgba: Option<[f64; 4]>,
}

/// One `<visual>` or `<collision>` element of a link, in the link's own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkElement {
    /// The link.
    pub link: String,
    /// The element's index among the link's elements of its kind.
    pub index: usize,
    /// `link_from_shape` (the element's `<origin>`).
    pub link_from_shape: Pose,
    /// The primitive; `None` for a mesh.
    pub shape: Option<UrdfShape>,
    /// The visual's material colour (RGBA in [0, 1]) when it names one with a colour, inline
    /// or defined at the top of the file.
    pub rgba: Option<[f64; 4]>,
}

/// Every element of `set` of every link of a parsed URDF, in file order.
pub fn link_elements(robot: &urdf_rs::Robot, set: ShapeSet) -> Vec<LinkElement> {
    let named = |name: &str| {
        robot
            .materials
            .iter()
            .find(|m| m.name == name)
            .and_then(|m| m.color.as_ref())
            .map(|c| c.rgba.0)
    };
    let mut out = Vec::new();
    for link in &robot.links {
        let elements: Vec<(
            &urdf_rs::Pose,
            &urdf_rs::Geometry,
            Option<&urdf_rs::Material>,
        )> = match set {
            ShapeSet::Visual => link
                .visual
                .iter()
                .map(|v| (&v.origin, &v.geometry, v.material.as_ref()))
                .collect(),
            ShapeSet::Collision => link
                .collision
                .iter()
                .map(|c| (&c.origin, &c.geometry, None))
                .collect(),
        };
        for (index, (origin, geometry, material)) in elements.into_iter().enumerate() {
            let shape = match geometry {
                urdf_rs::Geometry::Box { size } => Some(UrdfShape::Box { size_m: size.0 }),
                urdf_rs::Geometry::Cylinder { radius, length } => Some(UrdfShape::Cylinder {
                    radius_m: *radius,
                    length_m: *length,
                }),
                urdf_rs::Geometry::Sphere { radius } => {
                    Some(UrdfShape::Sphere { radius_m: *radius })
                }
                _ => None,
            };
            let rgba = material.and_then(|m| {
                m.color
                    .as_ref()
                    .map(|c| c.rgba.0)
                    .or_else(|| named(&m.name))
            });
            out.push(LinkElement {
                link: link.name.clone(),
                index,
                link_from_shape: pose_from_xyz_rpy(*origin.xyz, *origin.rpy),
                shape,
                rgba,
            });
        }
    }
    out
}

/// The primitives of every link of the URDF at `path` reachable from `root_link`, posed in
/// `root_link`'s frame with every moving joint at 0. A mesh is an error naming the file and
/// the element.
pub fn link_shapes(path: &Path, root_link: &str, set: ShapeSet) -> Result<Vec<LinkShape>> {
    let robot = read_robot(path)?;
    let mut out = Vec::new();
    for e in link_elements(&robot, set) {
        let name = format!("{}[{}]", e.link, e.index);
        let Some(shape) = e.shape else {
            return Err(KinematicsError::UnsupportedGeometry {
                path: path.to_path_buf(),
                element: format!("<link name=\"{}\"> element {}", e.link, e.index),
                message: "a mesh is not supported (box, cylinder, sphere)".into(),
            });
        };
        let root_from_link = if e.link == root_link {
            Pose::identity()
        } else {
            let chain = chain_from_robot(&robot, path, root_link, &e.link)?;
            chain.fk(&vec![0.0; chain.dof()])
        };
        out.push(LinkShape {
            name,
            pose: root_from_link * e.link_from_shape,
            shape,
            rgba: e.rgba,
        });
    }
    Ok(out)
}

/// The visual primitives of a cautery tool URDF (root `flange`, tip `tcp`), posed from the tip:
/// `tcp_from_shape`.
pub fn tool_visual_shapes(path: &Path) -> Result<Vec<LinkShape>> {
    let tcp_from_flange = crate::load_fixed_transform(path, "tcp", "flange")?;
    let mut shapes = link_shapes(path, "flange", ShapeSet::Visual)?;
    for s in &mut shapes {
        s.pose = tcp_from_flange * s.pose;
    }
    Ok(shapes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tool_visuals_end_at_the_tip_with_their_colours() {
        let path = carina_core::fixtures::urdf_path("cautery_tool.urdf");
        let shapes = tool_visual_shapes(&path).unwrap();
        assert_eq!(shapes.len(), 4, "{shapes:?}");
        // The bare needle: Ø0.8 × 5 mm, its far end at the tcp.
        let needle = shapes
            .iter()
            .find(|s| matches!(s.shape, UrdfShape::Cylinder { radius_m, .. } if radius_m < 0.001))
            .unwrap();
        let z = needle.pose.translation.vector;
        assert!(
            (z - nalgebra::Vector3::new(0.0, 0.0, -0.0025)).norm() < 1e-9,
            "{z}"
        );
        assert!(needle.rgba.is_some());
    }
}
