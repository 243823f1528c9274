//! Same scene + seed → bit-identical joint trajectories (same binary).
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_core::scene::Scene;
use carina_kinematics::joint_trajectory;
use carina_sim::{ArmId, SimCell};

/// FNV-1a over the f64 bits of both arms' actual joints after every step, plus the reported
/// (noisy) UR10e joints.
fn run_hash(scene: &Scene, seconds: f64) -> u64 {
    let mut cell = SimCell::from_scene(scene).unwrap();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for id in [ArmId::Ur10e, ArmId::Ur5] {
        let q0 = cell.actual_q(id).to_vec();
        let mut q1 = q0.clone();
        q1[0] += 0.05;
        q1[3] -= 0.08;
        q1[5] += 0.1;
        let limits = cell.joint_limits(id).clone();
        let t = joint_trajectory(&[q0, q1], &limits, 0.008).unwrap();
        cell.send_trajectory(id, &t).unwrap();
    }
    let n = (seconds / cell.dt_s()) as u64;
    for _ in 0..n {
        cell.step().unwrap();
        for id in [ArmId::Ur10e, ArmId::Ur5] {
            for &q in cell.actual_q(id) {
                eat(q);
            }
        }
        for q in cell.measured_state(ArmId::Ur10e).positions_rad {
            eat(q);
        }
    }
    h
}

#[test]
fn two_runs_of_one_scene_are_bit_identical() {
    let mut scene = common::scene("model_2");
    scene.errors.encoder_noise_rad = 1e-5;
    let a = run_hash(&scene, 1.5);
    let b = run_hash(&scene, 1.5);
    println!("FIGURE determinism: hash {a:#018x} / {b:#018x}");
    assert_eq!(a, b);
    // The hash sees the seed (through the encoder noise): a different seed differs.
    scene.seed += 1;
    let c = run_hash(&scene, 1.5);
    assert_ne!(a, c);
}
