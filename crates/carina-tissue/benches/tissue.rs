//! Benchmarks: building model_1, one 20 mm cautery pass, and the six-cut resection.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use carina_tissue::TissueModel;
use common::*;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::Point3;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let sc = scene("model_1");
    let cautery = sc.cautery;
    let model = TissueModel::from_scene(&sc).unwrap();
    let mut g = c.benchmark_group("tissue");
    g.sample_size(10);
    g.bench_function("build_model_1", |b| {
        b.iter(|| TissueModel::from_scene(black_box(&sc)).unwrap())
    });
    // A 20 mm pass straight across the tumor, 3 mm above the lumen floor, pitched 28.3°.
    let z = -sc.tissue.trachea.inner_radius_m + 0.003;
    let pass = [Point3::new(0.001, -0.01, z), Point3::new(0.001, 0.01, z)];
    let axis = pitched_axis(28.3_f64.to_radians());
    g.bench_function("ablate_20mm_pass_2400_steps_240hz", |b| {
        b.iter_batched(
            || model.clone(),
            |mut m| {
                drive(
                    &mut m,
                    &pass,
                    axis,
                    cautery.power_w,
                    cautery.speed_m_per_s,
                    &cautery,
                )
            },
            BatchSize::LargeInput,
        )
    });
    // Baseline for the coalescing: the same 2400 steps, each applied to the grid at once.
    g.bench_function(
        "ablate_20mm_pass_2400_steps_flush_every_step_baseline",
        |b| {
            b.iter_batched(
                || model.clone(),
                |mut m| {
                    let n = 2400;
                    for s in 0..n {
                        let a = pass[0] + (pass[1] - pass[0]) * (s as f64 / n as f64);
                        let b = pass[0] + (pass[1] - pass[0]) * ((s + 1) as f64 / n as f64);
                        m.ablate_segment(
                            a,
                            b,
                            axis,
                            cautery.power_w,
                            cautery.speed_m_per_s,
                            &cautery,
                        )
                        .unwrap();
                        m.flush_ablation();
                    }
                },
                BatchSize::LargeInput,
            )
        },
    );
    g.bench_function("ablate_20mm_pass_one_call", |b| {
        b.iter_batched(
            || model.clone(),
            |mut m| {
                m.ablate_segment(
                    pass[0],
                    pass[1],
                    axis,
                    cautery.power_w,
                    cautery.speed_m_per_s,
                    &cautery,
                )
                .unwrap()
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("clone_model_1_baseline", |b| {
        b.iter(|| black_box(model.clone()))
    });
    g.bench_function("six_cut_resection_with_retraction_240hz", |b| {
        b.iter_batched(
            || model.clone(),
            |mut m| resection(&mut m, 6, 0.001, &cautery),
            BatchSize::LargeInput,
        )
    });
    g.bench_function("six_cut_ablation_only_240hz", |b| {
        b.iter_batched(
            || model.clone(),
            |mut m| {
                let (lo, hi) = tumor_x_extent(&m);
                for i in 0..6 {
                    let x = hi - (i as f64 + 1.0) * (hi - lo) / 6.0;
                    let mut path = surface_path(&m, x, 0.001, 0.92, 40);
                    drive(
                        &mut m,
                        &path,
                        axis,
                        cautery.power_w,
                        cautery.speed_m_per_s,
                        &cautery,
                    );
                    path.reverse();
                    drive(
                        &mut m,
                        &path,
                        axis,
                        cautery.power_w,
                        cautery.speed_m_per_s,
                        &cautery,
                    );
                }
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("summary_model_1", |b| {
        b.iter(|| model.summary(&carina_tissue::CutGoal { offset_m: 0.001 }))
    });
    g.finish();
}

criterion_group!(tissue, benches);
criterion_main!(tissue);
