//! Shared helpers of the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use carina_core::Pose;
use carina_core::scene::Scene;
use carina_hal::MotionStatus;
use carina_kinematics::{CartesianLineSpec, cartesian_line, joint_trajectory};
use carina_sim::{ArmId, SimCell};
use nalgebra::Translation3;

/// A shipped scene by name (`model_1`).
pub fn scene(name: &str) -> Scene {
    Scene::load(carina_core::fixtures::scene_path(name)).unwrap()
}

pub use carina_kinematics::q6;

/// Steps the cell until the UR10e motion `id` ends or `max_s` of sim time pass.
pub fn run(cell: &mut SimCell, id: carina_hal::MotionId, max_s: f64) -> MotionStatus {
    for _ in 0..(max_s / cell.dt_s()) as u64 {
        cell.step().unwrap();
        let st = cell.motion_status(ArmId::Ur10e, id).unwrap();
        if st.is_terminal() {
            return st;
        }
    }
    cell.motion_status(ArmId::Ur10e, id).unwrap()
}

/// Brings the UR10e tool to `above` (world): the UR5 turns its camera away, the UR10e pans,
/// goes to 0.1 m above on the highest-elbow branch, then descends in a straight line.
pub fn approach_from_above(cell: &mut SimCell, above: &Pose) {
    let kin = cell.kinematics(ArmId::Ur10e).clone();
    let wfb = cell.world_from_base(ArmId::Ur10e);
    let high = Translation3::new(0.0, 0.0, 0.1) * above;
    // The UR5 turns its camera away first (the arms would meet above the tissue).
    let p0 = cell.actual_q(ArmId::Ur5).to_vec();
    let mut p1 = p0.clone();
    p1[0] += 1.2;
    let l5 = cell.joint_limits(ArmId::Ur5).clone();
    let away = joint_trajectory(&[p0, p1], &l5, 0.008).unwrap();
    cell.send_trajectory(ArmId::Ur5, &away).unwrap();
    cell.step_n(960).unwrap();
    let q0 = q6(cell.actual_q(ArmId::Ur10e));
    // The branch with the elbow highest above the plate (keeps the arm clear of the cell).
    let elbow_z = |q: &[f64; 6]| {
        let poses = kin.chain().link_poses(q).unwrap();
        let names = kin.chain().link_names();
        let i = names.iter().position(|n| *n == "forearm_link").unwrap();
        (wfb * poses[i]).translation.z
    };
    let q1 = kin
        .ik_all(&(wfb.inverse() * high))
        .into_iter()
        .max_by(|a, b| elbow_z(a).total_cmp(&elbow_z(b)))
        .unwrap();
    let limits = cell.joint_limits(ArmId::Ur10e).clone();
    // Pan first, then the rest.
    let mut qm = q0;
    qm[0] = q1[0];
    let approach =
        joint_trajectory(&[q0.to_vec(), qm.to_vec(), q1.to_vec()], &limits, 0.008).unwrap();
    let id = cell.send_trajectory(ArmId::Ur10e, &approach).unwrap();
    assert_eq!(
        run(cell, id, 20.0),
        MotionStatus::Succeeded,
        "{:?}",
        cell.events()
    );
    // Straight down to `above`.
    let qh = q6(cell.actual_q(ArmId::Ur10e));
    let spec = CartesianLineSpec {
        speed_m_per_s: 0.02,
        ..CartesianLineSpec::default()
    };
    let down = cartesian_line(&kin, &kin.fk(&qh), &(wfb.inverse() * *above), &qh, &spec).unwrap();
    let id = cell.send_trajectory(ArmId::Ur10e, &down).unwrap();
    assert_eq!(
        run(cell, id, 10.0),
        MotionStatus::Succeeded,
        "{:?}",
        cell.events()
    );
}

/// Every collider's world position, sorted.
pub fn collider_positions(cell: &SimCell) -> Vec<[f64; 3]> {
    let mut v: Vec<[f64; 3]> = cell
        .physics()
        .colliders
        .iter()
        .map(|(_, c)| {
            let t = c.position().translation;
            [f64::from(t.x), f64::from(t.y), f64::from(t.z)]
        })
        .collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

/// The largest coordinate difference (m) between two cells' colliders, matched in sorted
/// order; their counts must agree.
pub fn worst_collider_offset_m(a: &SimCell, b: &SimCell) -> f64 {
    let (pa, pb) = (collider_positions(a), collider_positions(b));
    assert_eq!(
        pa.len(),
        pb.len(),
        "the cells have different numbers of colliders"
    );
    pa.iter()
        .zip(&pb)
        .map(|(x, y)| (0..3).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}
