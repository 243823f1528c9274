//! Sensor-model acceptance: depth-error statistics and dropout rates match the configuration.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_camera::{
    CameraView, Primitive, RenderOptions, RenderScene, SensorModel, Surface, VoxelVolume,
    looking_down, render, zivid,
};
use carina_core::Pose;
use carina_core::pose::pose_from_xyz_rpy;
use carina_core::scene::{CameraResolution, CameraSensorConfig};
use nalgebra::Point3;

fn plate_scene() -> RenderScene {
    let mut s = RenderScene::new();
    s.add_primitive(
        Primitive::cuboid(
            pose_from_xyz_rpy([0.0, 0.0, -0.005], [0.0; 3]),
            [3.0, 3.0, 0.01],
            Surface::Plate,
        ),
        "plate",
    )
    .unwrap();
    s
}

fn quiet_sensor(sigma_1m: f64) -> SensorModel {
    SensorModel {
        enabled: true,
        depth_noise_std_at_1m_m: sigma_1m,
        params: CameraSensorConfig {
            grazing_min_cos: 0.0,
            specular_dropout_prob: 0.0,
            speckle_dropout_prob: 0.0,
            ..CameraSensorConfig::default()
        },
    }
}

fn error_stats(distance_m: f64, sensor: &SensorModel, seed: u64) -> (f64, f64, usize) {
    let view = CameraView {
        intrinsics: zivid::intrinsics(CameraResolution::Sub4x4),
        world_from_camera: looking_down(Point3::origin(), distance_m, 0.0).unwrap(),
    };
    let f = render(
        &plate_scene(),
        &view,
        sensor,
        &RenderOptions { threads: 2, seed },
    )
    .unwrap();
    let errs: Vec<f64> = f
        .depth_m
        .iter()
        .zip(&f.exact_depth_m)
        .filter(|(d, _)| d.is_finite())
        .map(|(d, e)| f64::from(*d) - f64::from(*e))
        .collect();
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let var = errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt(), errs.len())
}

#[test]
fn depth_error_statistics_match_the_model() {
    let sensor = quiet_sensor(0.0005);
    for (z, seed) in [(0.45, 1u64), (0.8, 2)] {
        let (mean, std, n) = error_stats(z, &sensor, seed);
        let want = sensor.depth_std_m(z);
        eprintln!(
            "z = {z} m: {n} points, mean error {:.4} mm, std {:.4} mm (model {:.4} mm)",
            mean * 1e3,
            std * 1e3,
            want * 1e3
        );
        assert!(n > 300_000);
        assert!((std - want).abs() < 0.1 * want, "std {std} vs {want}");
        assert!(mean.abs() < 0.1 * want, "mean {mean}");
    }
    // Noise off: exact.
    let (mean, std, _) = error_stats(0.45, &SensorModel::exact(), 1);
    assert_eq!((mean, std), (0.0, 0.0));
    // Another seed gives other noise; the same seed the same.
    let a = error_stats(0.45, &sensor, 7);
    assert_eq!(a, error_stats(0.45, &sensor, 7));
    assert_ne!(a, error_stats(0.45, &sensor, 8));
}

/// A wet (trachea) voxel slab covering the view centre.
struct WetSlab;

impl VoxelVolume for WetSlab {
    fn dims(&self) -> [usize; 3] {
        [160, 160, 8]
    }
    fn origin_m(&self) -> Point3<f64> {
        Point3::new(-0.02, -0.02, 0.0)
    }
    fn voxel_size_m(&self) -> f64 {
        0.00025
    }
    fn surface_at(&self, _: usize, _: usize, _: usize) -> Surface {
        Surface::Trachea
    }
}

#[test]
fn dropouts_follow_the_configured_rates() {
    let mut scene = plate_scene();
    scene.add_volume(&WetSlab, &Pose::identity()).unwrap();
    // A floating box casts a projector shadow on the plate.
    scene
        .add_primitive(
            Primitive::cuboid(
                pose_from_xyz_rpy([0.08, 0.0, 0.1], [0.0; 3]),
                [0.02, 0.02, 0.02],
                Surface::Gripper,
            ),
            "box",
        )
        .unwrap();
    let mut sensor = quiet_sensor(0.0);
    sensor.params.speckle_dropout_prob = 0.2;
    let view = CameraView {
        intrinsics: zivid::intrinsics(CameraResolution::Sub4x4),
        world_from_camera: looking_down(Point3::origin(), 0.45, 0.0).unwrap(),
    };
    let f = render(
        &scene,
        &view,
        &sensor,
        &RenderOptions {
            threads: 2,
            seed: 3,
        },
    )
    .unwrap();
    let wet = f.label.iter().filter(|l| **l == 1).count() as f64;
    let rate = f.stats.dropped_speckle as f64 / wet;
    eprintln!(
        "speckle: {rate:.4} of {wet} wet pixels (configured 0.2); shadow: {} px",
        f.stats.dropped_shadow
    );
    assert!((rate - 0.2).abs() < 0.02, "{rate}");
    // The shadow is where the segment to the projector crosses the box (checked per pixel
    // against an independent f64 slab test).
    let k = f.intrinsics;
    let proj = view.world_from_camera * Point3::new(sensor.params.projector_baseline_m, 0.0, 0.0);
    let (mut agree, mut shadowed) = (0usize, 0usize);
    for v in 0..k.height_px {
        for u in 0..k.width_px {
            let i = (v * k.width_px + u) as usize;
            if f.label[i] != 0 || !f.exact_depth_m[i].is_finite() {
                continue;
            }
            let ray = view.world_from_camera.rotation
                * k.unproject(&nalgebra::Point2::new(f64::from(u), f64::from(v)), 1.0)
                    .coords;
            let p = view.world_from_camera.translation.vector + ray * f64::from(f.exact_depth_m[i]);
            let blocked =
                segment_hits_box(&p, &proj.coords, [0.07, -0.01, 0.09], [0.09, 0.01, 0.11]);
            shadowed += usize::from(blocked);
            agree += usize::from(blocked == f.depth_m[i].is_nan());
        }
    }
    let bg = f.label.iter().filter(|l| **l == 0).count();
    assert!(shadowed > 500, "{shadowed}");
    assert!(agree as f64 > 0.999 * bg as f64, "{agree} of {bg}");
}

fn segment_hits_box(
    a: &nalgebra::Vector3<f64>,
    b: &nalgebra::Vector3<f64>,
    lo: [f64; 3],
    hi: [f64; 3],
) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        let inv = 1.0 / d[k];
        let (ta, tb) = ((lo[k] - a[k]) * inv, (hi[k] - a[k]) * inv);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
    }
    t0 <= t1
}
