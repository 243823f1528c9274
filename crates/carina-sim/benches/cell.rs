//! Simulated seconds per wall second of the whole cell: both arms tracking, gripper, tissue
//! collider, cautery bookkeeping (off), no camera renders; dt from the scene (1/240 s), one
//! thread.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_core::scene::Scene;
use carina_kinematics::joint_trajectory;
use carina_sim::{ArmId, SimCell};
use criterion::{Criterion, criterion_group, criterion_main};
use std::time::{Duration, Instant};

fn cell() -> SimCell {
    let p = carina_core::fixtures::scene_path("model_1");
    let scene = Scene::load(&p).unwrap();
    let mut cell = SimCell::from_scene(&scene).unwrap();
    for id in [ArmId::Ur10e, ArmId::Ur5] {
        let q0 = cell.actual_q(id).to_vec();
        let mut q1 = q0.clone();
        q1[0] += 0.05;
        q1[4] += 0.05;
        let limits = cell.joint_limits(id).clone();
        let t = joint_trajectory(&[q0, q1], &limits, 0.008).unwrap();
        cell.send_trajectory(id, &t).unwrap();
    }
    cell
}

fn bench(c: &mut Criterion) {
    // The ratio, measured directly over 10 simulated seconds.
    // Two consecutive 10 s windows of one cell: the first includes the arms' moves and the
    // cold start, the second the cell holding position.
    let mut sim = cell();
    let steps = (10.0 / sim.dt_s()) as u64;
    for window in ["first", "second"] {
        let t0 = Instant::now();
        sim.step_n(steps).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        let simulated = steps as f64 * sim.dt_s();
        println!(
            "cell real-time ratio ({window} 10 s): {simulated:.1} simulated s in {wall:.3} wall s = {:.1}x real time ({:.1} us/step)",
            simulated / wall,
            wall / steps as f64 * 1e6
        );
    }
    let mut sim = cell();
    c.bench_function("cell_step_240hz", |b| b.iter(|| sim.step().unwrap()));
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(5)).sample_size(20);
    targets = bench
}
criterion_main!(benches);
