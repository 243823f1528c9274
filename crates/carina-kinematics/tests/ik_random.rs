//! Closed-form IK against FK on 10 000 seeded random configurations per arm.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::pose::pose_distance;
use carina_kinematics::{ArmModel, UrDh};
use common::*;

struct Stats {
    max_pos_m: f64,
    max_rot_rad: f64,
    max_orig_diff_rad: f64,
    solution_counts: [usize; 9],
}

fn check_arm(arm: &ArmModel, seed: u64, samples: usize, tcp: bool) -> Stats {
    let mut rng = rng(seed);
    let mut st = Stats {
        max_pos_m: 0.0,
        max_rot_rad: 0.0,
        max_orig_diff_rad: 0.0,
        solution_counts: [0; 9],
    };
    for n in 0..samples {
        let q = random_q(&mut rng, arm);
        let pose = if tcp { arm.fk(&q) } else { arm.fk_flange(&q) };
        let sols = if tcp {
            arm.ik_all(&pose)
        } else {
            arm.ik_all_flange(&pose)
        };
        assert!(
            !sols.is_empty() && sols.len() <= 8,
            "sample {n}: {} solutions for q = {q:?}",
            sols.len()
        );
        st.solution_counts[sols.len()] += 1;
        for s in &sols {
            assert!(s.iter().all(|v| v.is_finite()));
            assert!(
                arm.limits().position_violation(s).is_none(),
                "{s:?} outside limits"
            );
            let back = if tcp { arm.fk(s) } else { arm.fk_flange(s) };
            let (dt, dr) = pose_distance(&back, &pose);
            st.max_pos_m = st.max_pos_m.max(dt);
            st.max_rot_rad = st.max_rot_rad.max(dr);
            assert!(
                dt < 1e-9 && dr < 1e-9,
                "sample {n}: q = {q:?}, solution {s:?}: {dt:e} m, {dr:e} rad"
            );
        }
        let best = sols
            .iter()
            .map(|s| max_angle_diff(s, &q))
            .fold(f64::INFINITY, f64::min);
        st.max_orig_diff_rad = st.max_orig_diff_rad.max(best);
        assert!(
            best < 1e-7,
            "sample {n}: q = {q:?} not among the solutions (closest {best:e} rad): {sols:?}"
        );
        // The nearest branch to the configuration itself is that configuration, same 2π turn.
        let near = if tcp {
            arm.ik_nearest(&pose, &q)
        } else {
            arm.ik_nearest_flange(&pose, &q)
        }
        .unwrap();
        let d = near
            .iter()
            .zip(&q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            d < 1e-7,
            "sample {n}: ik_nearest moved {d:e} rad from {q:?} to {near:?}"
        );
    }
    eprintln!(
        "seed {seed}: max FK error {:.2e} m / {:.2e} rad, original found within {:.2e} rad, solution counts {:?}",
        st.max_pos_m, st.max_rot_rad, st.max_orig_diff_rad, st.solution_counts
    );
    st
}

#[test]
fn ur10e_ik_reproduces_fk_for_10000_random_configurations() {
    let arm = ur10e();
    assert_eq!(arm.dh(), UrDh::UR10E);
    let st = check_arm(&arm, 10, 10_000, false);
    // Most random poses have all 8 branches; for the others some shoulder/wrist branch puts the
    // wrist point beyond the elbow's reach.
    assert!(st.solution_counts[8] > 5_000, "{:?}", st.solution_counts);
}

#[test]
fn ur5_ik_reproduces_fk_for_10000_random_configurations() {
    let arm = ur5();
    let st = check_arm(&arm, 5, 10_000, false);
    assert!(st.solution_counts[8] > 5_000, "{:?}", st.solution_counts);
}

#[test]
fn tcp_variant_removes_the_tool_transform() {
    let arm = ur10e_with_cautery();
    assert!(arm.flange_from_tcp().translation.vector.norm() > 0.2);
    check_arm(&arm, 77, 2_000, true);
}
