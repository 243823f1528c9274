//! Simulated seconds per wall second of the cell while the tool cuts tissue: the UR10e's
//! electrode (pointing down, as in the cautery test) plunged 3 mm into model_1's tumor and
//! moved sideways across it at 2 mm/s with 24 W, both arms servoing, the gripper, the tissue
//! collider refreshing as the kerf opens, tip tracking recorded — the resect stage of a trial
//! without the workflow. dt from the scene (1/240 s), one thread.
//!
//! For both joint models (`[sim] joints`: the default `kinematic`, and the rapier multibody
//! `dynamic`) it prints the ratio measured directly over one 8 mm pass from a fresh cell (the
//! first pass cuts fresh tissue) and their quotient, then criterion times single steps of
//! back-and-forth passes.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_core::Pose;
use carina_core::scene::{JointModel, Scene};
use carina_hal::MotionStatus;
use carina_kinematics::{CartesianLineSpec, cartesian_line, joint_trajectory};
use carina_sim::{ArmId, SimCell};
use carina_tissue::Material;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use std::time::{Duration, Instant};

/// Sideways travel of one pass (m).
const PASS_M: f64 = 0.008;

use carina_kinematics::q6;

/// Steps until the UR10e motion `id` ends (bounded); returns its status.
fn run(cell: &mut SimCell, id: carina_hal::MotionId, max_s: f64) -> MotionStatus {
    for _ in 0..(max_s / cell.dt_s()) as u64 {
        cell.step().unwrap();
        let st = cell.motion_status(ArmId::Ur10e, id).unwrap();
        if st.is_terminal() {
            return st;
        }
    }
    cell.motion_status(ArmId::Ur10e, id).unwrap()
}

/// A straight tool line from the actual joints, moved by `d_world` (m) at 2 mm/s.
fn line(cell: &SimCell, d_world: Vector3<f64>) -> carina_core::Trajectory {
    let kin = cell.kinematics(ArmId::Ur10e).clone();
    let wfb = cell.world_from_base(ArmId::Ur10e);
    let q = q6(cell.actual_q(ArmId::Ur10e));
    let start = kin.fk(&q);
    let end = Translation3::from(wfb.inverse_transform_vector(&d_world)) * start;
    cartesian_line(&kin, &start, &end, &q, &CartesianLineSpec::default()).unwrap()
}

/// model_1's cell, its joints moved by `joints`, with the electrode 3 mm deep in the tumor at
/// the start of a pass, energized.
fn cell_in_the_tumor(joints: JointModel) -> SimCell {
    let p = carina_core::fixtures::scene_path("model_1");
    let mut scene = Scene::load(&p).unwrap();
    scene.sim.joints = joints;
    let mut cell = SimCell::from_scene(&scene).unwrap();
    let kin = cell.kinematics(ArmId::Ur10e).clone();
    let wfb = cell.world_from_base(ArmId::Ur10e);
    let wft = cell.tissue().world_from_trachea();
    let t = &scene.tissue;
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let top = wft
        * Point3::new(
            -0.004,
            -PASS_M / 2.0,
            -t.trachea.inner_radius_m + t.tumor.height_m,
        );
    let above = Pose::from_parts(
        Translation3::from(top.coords + Vector3::new(0.0, 0.0, 0.004)),
        rot,
    );
    // The UR5 turns its camera away, the UR10e pans and goes 0.1 m above, then descends.
    let p0 = cell.actual_q(ArmId::Ur5).to_vec();
    let mut p1 = p0.clone();
    p1[0] += 1.2;
    let l5 = cell.joint_limits(ArmId::Ur5).clone();
    let away = joint_trajectory(&[p0, p1], &l5, 0.008).unwrap();
    cell.send_trajectory(ArmId::Ur5, &away).unwrap();
    cell.step_n(960).unwrap();
    let high = Translation3::new(0.0, 0.0, 0.1) * above;
    let elbow_z = |q: &[f64; 6]| {
        let poses = kin.chain().link_poses(q).unwrap();
        let names = kin.chain().link_names();
        let i = names.iter().position(|n| *n == "forearm_link").unwrap();
        (wfb * poses[i]).translation.z
    };
    let q0 = q6(cell.actual_q(ArmId::Ur10e));
    let q1 = kin
        .ik_all(&(wfb.inverse() * high))
        .into_iter()
        .max_by(|a, b| elbow_z(a).total_cmp(&elbow_z(b)))
        .unwrap();
    let mut qm = q0;
    qm[0] = q1[0];
    let limits = cell.joint_limits(ArmId::Ur10e).clone();
    let approach =
        joint_trajectory(&[q0.to_vec(), qm.to_vec(), q1.to_vec()], &limits, 0.008).unwrap();
    let id = cell.send_trajectory(ArmId::Ur10e, &approach).unwrap();
    assert_eq!(run(&mut cell, id, 20.0), MotionStatus::Succeeded);
    let qh = q6(cell.actual_q(ArmId::Ur10e));
    let spec = CartesianLineSpec {
        speed_m_per_s: 0.02,
        ..CartesianLineSpec::default()
    };
    let down = cartesian_line(&kin, &kin.fk(&qh), &(wfb.inverse() * above), &qh, &spec).unwrap();
    let id = cell.send_trajectory(ArmId::Ur10e, &down).unwrap();
    assert_eq!(run(&mut cell, id, 10.0), MotionStatus::Succeeded);
    // Plunge 7 mm (3 mm into the tumor) energized.
    cell.set_power_w(24.0).unwrap();
    let plunge = line(&cell, Vector3::new(0.0, 0.0, -0.007));
    let id = cell.send_trajectory(ArmId::Ur10e, &plunge).unwrap();
    assert_eq!(run(&mut cell, id, 10.0), MotionStatus::Succeeded);
    cell.record_tip_track(true);
    cell
}

/// Runs one 8 mm pass from a fresh cell with `joints`; prints and returns simulated s per wall s.
fn measured_pass(joints: JointModel) -> f64 {
    let mut cell = cell_in_the_tumor(joints);
    let tumor0 = cell.tissue().volume_mm3(Material::Tumor);
    let pass = line(&cell, Vector3::new(0.0, PASS_M, 0.0));
    let id = cell.send_trajectory(ArmId::Ur10e, &pass).unwrap();
    let s0 = cell.steps();
    let t0 = Instant::now();
    assert_eq!(run(&mut cell, id, 10.0), MotionStatus::Succeeded);
    let wall = t0.elapsed().as_secs_f64();
    let steps = cell.steps() - s0;
    let simulated = steps as f64 * cell.dt_s();
    let removed = tumor0 - cell.tissue().volume_mm3(Material::Tumor);
    assert!(removed > 1.0, "the pass removed only {removed} mm³");
    assert!(
        cell.events()
            .iter()
            .all(|e| !matches!(e, carina_sim::SimEvent::Fault { .. })),
        "{:?}",
        cell.events()
    );
    let ratio = simulated / wall;
    println!(
        "cutting real-time ratio, {joints:?} joints (8 mm pass at 2 mm/s, 24 W, {removed:.1} mm³ tumor removed): {simulated:.2} simulated s in {wall:.3} wall s = {ratio:.1}x real time ({:.1} us/step)",
        wall / steps as f64 * 1e6
    );
    ratio
}

/// Criterion: single steps of back-and-forth passes (later passes widen the kerf).
fn bench_steps(c: &mut Criterion, joints: JointModel) {
    let mut cell = cell_in_the_tumor(joints);
    let mut dir = 1.0;
    let mut motion = None;
    let name = format!("cell_step_240hz_cutting_{joints:?}").to_lowercase();
    c.bench_function(&name, |b| {
        b.iter(|| {
            let done =
                motion.is_none_or(|id| cell.motion_status(ArmId::Ur10e, id).unwrap().is_terminal());
            if done {
                let pass = line(&cell, Vector3::new(0.0, dir * PASS_M, 0.0));
                motion = Some(cell.send_trajectory(ArmId::Ur10e, &pass).unwrap());
                dir = -dir;
            }
            cell.step().unwrap()
        })
    });
}

fn bench(c: &mut Criterion) {
    let dynamic = measured_pass(JointModel::Dynamic);
    let kinematic = measured_pass(JointModel::Kinematic);
    println!(
        "kinematic / dynamic joints, same pass, same process: {:.2}x",
        kinematic / dynamic
    );
    bench_steps(c, JointModel::Dynamic);
    bench_steps(c, JointModel::Kinematic);
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(5)).sample_size(20);
    targets = bench
}
criterion_main!(benches);
