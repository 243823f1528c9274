//! The staged shader `render` uses gives the same frames, bit for bit, as the reference shader
//! that takes one pixel at a time (`render_per_pixel`): on model_1 as imaged at the start, and
//! with the gripper jaws and the cautery tool in view (shadows, the tool's cylinders), with the
//! sensor model on and off, on one and two threads, compiled for every instruction set this
//! CPU runs (`Simd`: baseline, AVX2, AVX-512).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_camera::{
    RenderOptions, SensorModel, Simd, SyntheticCamera, SyntheticFrame, cautery_tool, gripper_jaws,
    render, render_per_pixel, render_staged, scene_world,
};
use carina_core::Pose;
use carina_core::nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use carina_core::scene::{CameraResolution, Scene};

fn same_bits(a: &SyntheticFrame, b: &SyntheticFrame) -> bool {
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    bits(&a.depth_m) == bits(&b.depth_m)
        && bits(&a.exact_depth_m) == bits(&b.exact_depth_m)
        && a.color == b.color
        && a.label == b.label
        && a.stats == b.stats
}

#[test]
fn the_staged_shader_renders_the_reference_shaders_frames_bit_for_bit() {
    let mut scene = Scene::load(carina_core::fixtures::scene_path("model_1")).unwrap();
    scene.camera.resolution = CameraResolution::Sub4x4;
    let plain = scene_world(&scene).unwrap();
    let mut busy = plain.clone();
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
    let cam = SyntheticCamera::from_scene(&scene, None).unwrap();
    for (world, name) in [(&plain, "plain"), (&busy, "gripper and tool")] {
        for sensor in [cam.sensor, SensorModel::exact()] {
            for threads in [1, 2] {
                let opts = RenderOptions { threads, seed: 5 };
                let reference = render_per_pixel(world, &cam.view, &sensor, &opts).unwrap();
                assert!(
                    reference.stats.valid_points > 100_000,
                    "{name}: {:?}",
                    reference.stats
                );
                let widest = render(world, &cam.view, &sensor, &opts).unwrap();
                assert!(same_bits(&widest, &reference), "{name}: render");
                for simd in Simd::ALL.into_iter().filter(|s| s.is_available()) {
                    let staged = render_staged(world, &cam.view, &sensor, &opts, simd).unwrap();
                    assert!(
                        same_bits(&staged, &reference),
                        "{name}, sensor on: {}, {threads} threads, {}: {:?} vs {:?}",
                        sensor.enabled,
                        simd.name(),
                        staged.stats,
                        reference.stats
                    );
                }
            }
        }
    }
}

#[test]
fn a_shader_this_cpu_cannot_run_is_an_error_and_the_baseline_always_runs() {
    assert!(Simd::Baseline.is_available());
    assert!(Simd::detect().is_available());
    let scene = Scene::load(carina_core::fixtures::scene_path("model_1")).unwrap();
    let world = scene_world(&scene).unwrap();
    let cam = SyntheticCamera::from_scene(&scene, None).unwrap();
    let opts = RenderOptions {
        threads: 1,
        seed: 1,
    };
    for simd in Simd::ALL.into_iter().filter(|s| !s.is_available()) {
        let e = render_staged(&world, &cam.view, &cam.sensor, &opts, simd).unwrap_err();
        assert!(e.to_string().contains(simd.name()), "{e}");
    }
}
