//! Arms whose collision geometry is meshes (the ROS-Industrial-layout test URDFs with prism
//! meshes, `urdf/generate_mesh_test_urdf.py`: STL, OBJ and COLLADA, by `package://` for the
//! UR10e and by relative paths for the UR5) collide as their primitive twins do; a mesh that
//! cannot be loaded is an error naming link and file, unless the scene lists the link as
//! collision-free.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_core::scene::Scene;
use carina_core::{Trajectory, TrajectoryPoint};
use carina_hal::MotionStatus;
use carina_sim::{ArmId, SimCell};
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../carina-kinematics/tests/data")
}

/// `model_1` with both arms from the ROS-Industrial-layout URDFs: `meshes` picks the mesh or
/// the primitive variant.
fn scene(meshes: bool) -> Scene {
    let mut s = common::scene("model_1");
    let v = if meshes { "meshes" } else { "ros_industrial" };
    s.robots.ur10e.urdf = data().join(format!("ur10e_{v}.urdf"));
    s.robots.ur5.urdf = data().join(format!("ur5_{v}.urdf"));
    s.robots.mesh_search_path = vec![data().join("meshes")];
    s
}

#[test]
fn every_mesh_is_a_collider_where_its_primitive_twin_is() {
    let a = SimCell::from_scene(&scene(false)).unwrap();
    let b = SimCell::from_scene(&scene(true)).unwrap();
    let worst = common::worst_collider_offset_m(&a, &b);
    assert!(worst < 1e-5, "colliders differ by up to {worst:e} m");
    assert!(b.load_warnings().is_empty(), "{:?}", b.load_warnings());
}

/// From `q0` to `q1` in `duration_s`, linearly.
fn two_point(q0: &[f64; 6], q1: &[f64; 6], duration_s: f64) -> Trajectory {
    let v: Vec<f64> = q0
        .iter()
        .zip(q1)
        .map(|(a, b)| (b - a) / duration_s)
        .collect();
    let point = |t, q: &[f64; 6]| TrajectoryPoint {
        time_from_start_s: t,
        positions_rad: q.to_vec(),
        velocities_rad_per_s: v.clone(),
    };
    Trajectory {
        points: vec![point(0.0, q0), point(duration_s, q1)],
    }
}

/// Swings the UR10e's wrist down onto the plate behind its base (the tool held up, clear of
/// it): the fault's reason and the time it came (s).
fn wrist_into_the_plate(meshes: bool) -> (String, f64) {
    // Pan π/2 (the arm over the plate's +y half, clear of the tissue and the UR5), upper arm
    // 0.3 rad above horizontal: the elbow opening from 0.68 to 0.985 rad lowers wrist_1's
    // axis from 0.15 m to 0 m above the base, its Ø90 mm housing into the plate (top at
    // −0.02 m); wrist_1 turns with it so that the flange and the tool stay 0.12 m above it.
    let q0 = [std::f64::consts::FRAC_PI_2, -0.3, 0.68, 2.79, 0.0, 0.0];
    let q1 = [std::f64::consts::FRAC_PI_2, -0.3, 0.985, 2.485, 0.0, 0.0];
    let mut s = scene(meshes);
    s.robots.ur10e.home_q_rad = q0;
    let mut cell = SimCell::from_scene(&s).unwrap();
    cell.step_n(4).unwrap();
    assert!(
        cell.fault(ArmId::Ur10e).is_none(),
        "{:?}",
        cell.fault(ArmId::Ur10e)
    );
    let id = cell
        .send_trajectory(ArmId::Ur10e, &two_point(&q0, &q1, 2.0))
        .unwrap();
    for k in 0..(3.0 / cell.dt_s()) as u64 {
        cell.step().unwrap();
        if let MotionStatus::Faulted { reason } = cell.motion_status(ArmId::Ur10e, id).unwrap() {
            return (reason, k as f64 * cell.dt_s());
        }
    }
    panic!("no fault (meshes: {meshes})");
}

#[test]
fn an_arm_link_driven_into_the_plate_faults_with_meshes_as_with_primitives() {
    let (prim, t_prim) = wrist_into_the_plate(false);
    let (mesh, t_mesh) = wrist_into_the_plate(true);
    println!("primitives: {prim} at {t_prim:.3} s; meshes: {mesh} at {t_mesh:.3} s");
    assert!(
        prim.contains("ur10e link `wrist_1_link`") && prim.contains("grounding plate"),
        "{prim}"
    );
    assert_eq!(mesh, prim);
    // The prism hulls circumscribe the cylinders (1.04 × the radius): no later, and close.
    assert!(
        t_mesh <= t_prim + 1e-9 && t_prim - t_mesh < 0.1,
        "{t_prim} {t_mesh}"
    );
}

/// The UR10e mesh URDF copied to a folder of its own with `link`'s first mesh renamed to a
/// file that does not exist.
fn with_missing_mesh(dir: &Path, link: &str) -> PathBuf {
    let text = std::fs::read_to_string(data().join("ur10e_meshes.urdf")).unwrap();
    let from = format!("ur10e/{link}_0.");
    assert!(text.contains(&from));
    let path = dir.join("ur10e_missing.urdf");
    std::fs::write(
        &path,
        text.replacen(&from, &format!("ur10e/{link}_gone."), 1),
    )
    .unwrap();
    path
}

#[test]
fn a_missing_mesh_fails_loading_naming_the_link_and_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = scene(true);
    s.robots.ur10e.urdf = with_missing_mesh(dir.path(), "wrist_1_link");
    let e = SimCell::from_scene(&s).err().expect("loads").to_string();
    println!("{e}");
    assert!(e.contains("ur10e_missing.urdf"), "{e}");
    assert!(e.contains("link `wrist_1_link`"), "{e}");
    assert!(e.contains("wrist_1_link_gone.obj"), "{e}");
    assert!(
        e.contains(&data().join("meshes").display().to_string()),
        "{e}"
    );
}

#[test]
fn a_listed_link_whose_mesh_is_missing_is_collision_free_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = scene(true);
    s.robots.ur10e.urdf = with_missing_mesh(dir.path(), "wrist_1_link");
    s.robots.ur10e.collision_free_links = vec!["wrist_1_link".into()];
    let cell = SimCell::from_scene(&s).unwrap();
    let w = cell.load_warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("link `wrist_1_link` is collision-free") && w[0].contains("_gone.obj"),
        "{w:?}"
    );
    // One collider fewer than with every mesh there (wrist_1_link has one).
    let full = SimCell::from_scene(&scene(true)).unwrap();
    let n = |c: &SimCell| c.physics().colliders.len();
    assert_eq!(n(&cell) + 1, n(&full));
    // A listed link the URDF does not have is a scene error naming the field.
    s.robots.ur10e.collision_free_links = vec!["wrist_1_link".into(), "no_such_link".into()];
    let e = SimCell::from_scene(&s).err().expect("loads").to_string();
    assert!(
        e.contains("robots.ur10e.collision_free_links[1]") && e.contains("no_such_link"),
        "{e}"
    );
}
