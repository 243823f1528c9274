//! Mesh collision elements become convex solids where their primitive twins stand (the
//! ROS-Industrial-layout test URDFs of carina-kinematics, with and without prism meshes).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::Pose;
use carina_kinematics::{ArmModel, MeshSearch};
use carina_planner::{MeshLookup, Solid, standing_arm_solids};
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../carina-kinematics/tests/data")
}

fn solids(file: &str, lookup: &MeshLookup) -> carina_planner::Result<Vec<Solid>> {
    let urdf = data().join(file);
    let arm = ArmModel::ur10e_from_urdf(&urdf, None).unwrap();
    let q = [0.3, -1.2, 1.1, -0.4, 1.0, 0.2];
    standing_arm_solids("ur10e", &arm, &urdf, lookup, None, &q, &Pose::identity())
}

#[test]
fn mesh_hulls_stand_where_the_primitives_do_and_hold_them() {
    let lookup = MeshLookup {
        search: MeshSearch {
            package_dirs: vec![data().join("meshes")],
        },
        collision_free_links: Vec::new(),
    };
    let prim = solids("ur10e_ros_industrial.urdf", &lookup).unwrap();
    let mesh = solids("ur10e_meshes.urdf", &lookup).unwrap();
    assert_eq!(prim.len(), 9);
    assert_eq!(prim.len(), mesh.len());
    for (p, m) in prim.iter().zip(&mesh) {
        assert_eq!(p.name, m.name);
        let d = (p.pose.translation.vector - m.pose.translation.vector).norm();
        assert!(d < 1e-12 && p.pose.rotation.angle_to(&m.pose.rotation) < 1e-12);
        // The primitive is a capsule of the cylinder (query units, mm); the mesh its
        // 12-sided circumscribing prism.
        let cap = p.shape.as_capsule().expect("a capsule");
        let (r, half) = (cap.radius, cap.half_height());
        let hull = m.shape.as_convex_polyhedron().expect("a convex hull");
        let e = hull.local_aabb().half_extents();
        assert!(
            e.x >= r * 0.999 && e.x <= r * 1.036,
            "{}: {e:?} r {r}",
            p.name
        );
        assert!(
            (e.z - half).abs() < 1e-3 * half,
            "{}: {e:?} half {half}",
            p.name
        );
    }
}

#[test]
fn a_mesh_that_cannot_be_found_names_link_and_file() {
    let e = solids("ur10e_meshes.urdf", &MeshLookup::default())
        .expect_err("loads without a search path")
        .to_string();
    assert!(
        e.contains("ur10e_meshes.urdf") && e.contains("link `base_link_inertia`"),
        "{e}"
    );
    assert!(
        e.contains("package://carina_ur_test_description/meshes/ur10e/base_link_inertia_0.stl"),
        "{e}"
    );
    // Listed as collision-free, that link has no solids and the others load.
    let mut lookup = MeshLookup {
        search: MeshSearch {
            package_dirs: vec![data().join("nowhere")],
        },
        collision_free_links: Vec::new(),
    };
    assert!(solids("ur10e_meshes.urdf", &lookup).is_err());
    lookup.collision_free_links = ["base_link_inertia", "shoulder_link", "upper_arm_link"]
        .map(String::from)
        .to_vec();
    lookup.collision_free_links.extend(
        [
            "forearm_link",
            "wrist_1_link",
            "wrist_2_link",
            "wrist_3_link",
        ]
        .map(String::from),
    );
    assert!(solids("ur10e_meshes.urdf", &lookup).unwrap().is_empty());
}
