//! IK and FK throughput: closed-form UR IK (all solutions) and URDF-chain FK per second.
#![allow(missing_docs)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_kinematics::ArmModel;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const N: usize = 1000;

fn arms() -> Vec<(&'static str, ArmModel)> {
    let dir = carina_core::fixtures::urdf_dir();
    vec![
        (
            "ur10e",
            ArmModel::ur10e_from_urdf(dir.join("ur10e.urdf"), None).unwrap(),
        ),
        (
            "ur5",
            ArmModel::ur5_from_urdf(dir.join("ur5.urdf"), None).unwrap(),
        ),
    ]
}

fn samples(arm: &ArmModel, seed: u64) -> Vec<[f64; 6]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let l = arm.limits();
    (0..N)
        .map(|_| std::array::from_fn(|i| rng.random_range(l.lower_rad[i]..l.upper_rad[i])))
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("kinematics");
    g.throughput(Throughput::Elements(N as u64));
    for (name, arm) in arms() {
        let qs = samples(&arm, 42);
        let poses: Vec<_> = qs.iter().map(|q| arm.fk_flange(q)).collect();
        g.bench_function(format!("{name}_fk_chain"), |b| {
            b.iter(|| {
                qs.iter()
                    .map(|q| arm.fk_flange(black_box(q)).translation.x)
                    .sum::<f64>()
            })
        });
        g.bench_function(format!("{name}_fk_dh"), |b| {
            b.iter(|| {
                qs.iter()
                    .map(|q| arm.ur_ik().fk(black_box(q)).translation.x)
                    .sum::<f64>()
            })
        });
        g.bench_function(format!("{name}_ik_closed_form_all"), |b| {
            b.iter(|| {
                poses
                    .iter()
                    .map(|p| arm.ur_ik().solve(black_box(p), &[0.0; 6]).len())
                    .sum::<usize>()
            })
        });
        g.bench_function(format!("{name}_ik_all_within_limits"), |b| {
            b.iter(|| {
                poses
                    .iter()
                    .map(|p| arm.ik_all_flange(black_box(p)).len())
                    .sum::<usize>()
            })
        });
        g.bench_function(format!("{name}_ik_nearest"), |b| {
            b.iter(|| {
                poses
                    .iter()
                    .zip(&qs)
                    .map(|(p, q)| arm.ik_nearest_flange(black_box(p), q).unwrap()[0])
                    .sum::<f64>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
