//! Render speed of model_1 at 1224 × 1024 (2 × 2 mode): frames/s (1 / time) and rays/s
//! (criterion's element throughput; rays = primary + projector rays of one frame), with 2
//! threads and with 1 thread; the same view mid-procedure (gripper jaws and cautery tool in
//! view) with 2 threads; the Zivid's full 2448 × 2048 resolution with 2 threads; the scene
//! build (tissue model + ray-casting acceleration) and the acceleration alone (what a
//! camera pays per capture of a changed tissue). At both resolutions the reference shader
//! (`render_per_pixel`, one pixel at a time; the same frames bit for bit) runs in the same
//! group as the baseline of the staged shader `render` uses.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_camera::{
    CellFixtures, RenderOptions, RenderScene, Simd, SyntheticCamera, cautery_tool, gripper_jaws,
    render_per_pixel, render_staged, scene_world,
};
use carina_core::Pose;
use carina_core::nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use carina_core::scene::{CameraResolution, Scene};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// Rays (primary + projector) of one frame of `world`.
fn rays_of(cam: &SyntheticCamera, world: &RenderScene) -> u64 {
    let opts = RenderOptions {
        threads: 1,
        seed: 1,
    };
    cam.capture(world, &opts).unwrap().stats.rays
}

/// The staged shader compiled for each instruction set this CPU runs, on 2 threads
/// (`2_threads` above is the widest of them).
fn per_simd(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    world: &RenderScene,
    cam: &SyntheticCamera,
) {
    let opts = RenderOptions {
        threads: 2,
        seed: 1,
    };
    for simd in Simd::ALL.into_iter().filter(|s| s.is_available()) {
        g.bench_function(format!("2_threads_{}", simd.name()), |b| {
            b.iter(|| render_staged(world, &cam.view, &cam.sensor, &opts, simd).unwrap())
        });
    }
}

fn bench(c: &mut Criterion) {
    let path = carina_core::fixtures::scene_path("model_1");
    let mut scene = Scene::load(path).unwrap();
    scene.camera.resolution = CameraResolution::Sub2x2;
    let world = scene_world(&scene).unwrap();
    let cam = SyntheticCamera::from_scene(&scene, None).unwrap();
    let rays = rays_of(&cam, &world);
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
    per_simd(&mut g, &world, &cam);
    g.bench_function("2_threads_per_pixel_reference", |b| {
        let opts = RenderOptions {
            threads: 2,
            seed: 1,
        };
        b.iter(|| render_per_pixel(&world, &cam.view, &cam.sensor, &opts).unwrap())
    });
    g.finish();
    // Mid-procedure: the gripper jaws holding the tumor's proximal end and the cautery tool at
    // the tumor, pitched 28.3° — both in view and casting shadows on the tissue.
    let mut busy = world.clone();
    let grip = Pose::from_parts(
        Translation3::new(-0.012, 0.0, 0.004),
        UnitQuaternion::identity(),
    );
    for (i, jaw) in gripper_jaws(&grip, 0.006).into_iter().enumerate() {
        busy.add_primitive(jaw, &format!("jaw {i}")).unwrap();
    }
    let pitch = 28.3_f64.to_radians();
    let handle = Vector3::new(pitch.cos(), 0.0, pitch.sin());
    for (i, p) in cautery_tool(Point3::new(0.004, 0.0, -0.004), handle)
        .into_iter()
        .enumerate()
    {
        busy.add_primitive(p, &format!("tool {i}")).unwrap();
    }
    let busy_rays = rays_of(&cam, &busy);
    let mut g = c.benchmark_group("render_model_1_1224x1024_gripper_and_tool");
    g.sample_size(10);
    g.throughput(Throughput::Elements(busy_rays));
    g.bench_function("2_threads", |b| {
        b.iter(|| {
            cam.capture(
                &busy,
                &RenderOptions {
                    threads: 2,
                    seed: 1,
                },
            )
            .unwrap()
        })
    });
    g.finish();
    let mut full_scene = scene.clone();
    full_scene.camera.resolution = CameraResolution::Full;
    let full_cam = SyntheticCamera::from_scene(&full_scene, None).unwrap();
    let full_rays = rays_of(&full_cam, &world);
    let mut g = c.benchmark_group("render_model_1_2448x2048");
    g.sample_size(10);
    g.throughput(Throughput::Elements(full_rays));
    g.bench_function("2_threads", |b| {
        b.iter(|| {
            full_cam
                .capture(
                    &world,
                    &RenderOptions {
                        threads: 2,
                        seed: 1,
                    },
                )
                .unwrap()
        })
    });
    per_simd(&mut g, &world, &full_cam);
    g.bench_function("2_threads_per_pixel_reference", |b| {
        let opts = RenderOptions {
            threads: 2,
            seed: 1,
        };
        b.iter(|| render_per_pixel(&world, &full_cam.view, &full_cam.sensor, &opts).unwrap())
    });
    g.finish();
    let mut g = c.benchmark_group("scene_build_model_1");
    g.sample_size(10);
    g.bench_function("tissue_model_and_accel", |b| {
        b.iter(|| scene_world(&scene).unwrap())
    });
    let model = carina_tissue::TissueModel::from_scene(&scene).unwrap();
    g.bench_function("accel_only", |b| {
        b.iter(|| RenderScene::from_tissue(&model, &CellFixtures::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
