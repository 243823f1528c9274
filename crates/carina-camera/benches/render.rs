//! Render speed of model_1 at 1224 × 1024 (2 × 2 mode): frames/s (1 / time) and rays/s
//! (criterion's element throughput; rays = primary + projector rays of one frame), with 2
//! threads and with 1 thread.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_camera::{RenderOptions, SyntheticCamera, scene_world};
use carina_core::scene::{CameraResolution, Scene};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/model_1.toml");
    let mut scene = Scene::load(path).unwrap();
    scene.camera.resolution = CameraResolution::Sub2x2;
    let world = scene_world(&scene).unwrap();
    let cam = SyntheticCamera::from_scene(&scene, None).unwrap();
    let rays = cam
        .capture(
            &world,
            &RenderOptions {
                threads: 1,
                seed: 1,
            },
        )
        .unwrap()
        .stats
        .rays;
    let mut g = c.benchmark_group("render_model_1_1224x1024");
    g.sample_size(10);
    g.throughput(Throughput::Elements(rays));
    for threads in [2usize, 1] {
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| {
                cam.capture(&world, &RenderOptions { threads, seed: 1 })
                    .unwrap()
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("scene_build_model_1");
    g.sample_size(10);
    g.bench_function("tissue_model_and_accel", |b| {
        b.iter(|| scene_world(&scene).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
