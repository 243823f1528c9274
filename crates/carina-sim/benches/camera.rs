//! The trial's camera path: `SimCamera::capture_with_labels` on model_1's cell (render scene
//! from the current tissue, gripper jaws and tool, render with the sensor model, labels, the
//! `RgbdFrame` handed over), at the scene's 1224 × 1024, on 1 thread (what `SimCamera::new`
//! uses) and on 2 threads.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_core::scene::Scene;
use carina_sim::SimBackend;
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let p = carina_core::fixtures::scene_path("model_1");
    let scene = Scene::load(&p).unwrap();
    let backend = SimBackend::from_scene(&scene).unwrap();
    let mut g = c.benchmark_group("sim_camera_capture_with_labels_1224x1024");
    g.sample_size(10);
    for threads in [1usize, 2] {
        let cam = backend.camera.clone().with_threads(threads);
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| cam.capture_with_labels().unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
