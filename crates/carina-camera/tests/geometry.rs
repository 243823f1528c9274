//! Geometry acceptance: exact plane depth, unprojection, labels along rays.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_camera::{
    CameraView, CellFixtures, Primitive, RenderOptions, RenderScene, SensorModel, Surface,
    VoxelVolume, looking_down, render, zivid,
};
use carina_core::Pose;
use carina_core::pose::pose_from_xyz_rpy;
use carina_core::scene::{CameraResolution, Scene};
use nalgebra::{Point2, Point3, Vector3};

fn opts() -> RenderOptions {
    RenderOptions {
        threads: 2,
        seed: 5,
    }
}

/// A flat voxel slab: voxels with k < top are trachea.
struct Slab {
    top: usize,
}

impl VoxelVolume for Slab {
    fn dims(&self) -> [usize; 3] {
        [200, 160, 40]
    }
    fn origin_m(&self) -> Point3<f64> {
        Point3::new(-0.025, -0.02, 0.0)
    }
    fn voxel_size_m(&self) -> f64 {
        0.00025
    }
    fn surface_at(&self, _i: usize, _j: usize, k: usize) -> Surface {
        if k < self.top {
            Surface::Trachea
        } else {
            Surface::None
        }
    }
}

#[test]
fn plane_depth_is_exact_with_noise_off() {
    let mut scene = RenderScene::new();
    scene
        .add_primitive(
            Primitive::cuboid(
                pose_from_xyz_rpy([0.0, 0.0, -0.005], [0.0; 3]),
                [2.0, 2.0, 0.01],
                Surface::Plate,
            ),
            "plate",
        )
        .unwrap();
    let slab = Slab { top: 30 };
    scene.add_volume(&slab, &Pose::identity()).unwrap();
    let view = CameraView {
        intrinsics: zivid::intrinsics(CameraResolution::Sub4x4),
        world_from_camera: looking_down(Point3::origin(), 0.5, 0.3).unwrap(),
    };
    let f = render(&scene, &view, &SensorModel::exact(), &opts()).unwrap();
    assert_eq!(f.stats.valid_points as usize, view.intrinsics.pixel_count());
    let slab_top_z = 30.0 * 0.00025;
    let (mut on_slab, mut worst) = (0, 0.0f64);
    for (d, l) in f.depth_m.iter().zip(&f.label) {
        let want = if *l == 1 { 0.5 - slab_top_z } else { 0.5 };
        on_slab += usize::from(*l == 1);
        worst = worst.max((f64::from(*d) - want).abs());
    }
    assert!(on_slab > 3_000, "{on_slab}");
    eprintln!(
        "plane depth: worst error {worst:.2e} m over {} px",
        f.depth_m.len()
    );
    assert!(worst < 1e-6, "worst depth error {worst} m");
}

#[test]
fn unprojected_depth_recovers_the_true_points() {
    // A tilted camera over a tilted plate: the true hit point of every pixel ray is computed
    // in f64 from the plane equation and compared with the unprojected measured depth.
    let plate_pose = pose_from_xyz_rpy([0.01, -0.02, 0.0], [0.15, -0.1, 0.4]);
    let mut scene = RenderScene::new();
    scene
        .add_primitive(
            Primitive::cuboid(
                plate_pose * nalgebra::Translation3::new(0.0, 0.0, -0.005),
                [1.5, 1.5, 0.01],
                Surface::Plate,
            ),
            "plate",
        )
        .unwrap();
    let world_from_camera =
        pose_from_xyz_rpy([0.05, 0.08, 0.45], [std::f64::consts::PI + 0.2, 0.1, 0.5]);
    let k = zivid::intrinsics(CameraResolution::Sub4x4);
    let view = CameraView {
        intrinsics: k,
        world_from_camera,
    };
    let f = render(&scene, &view, &SensorModel::exact(), &opts()).unwrap();
    let n = plate_pose.rotation * Vector3::z();
    let p0 = plate_pose.translation.vector;
    let (mut worst, mut count) = (0.0f64, 0);
    for v in 0..k.height_px {
        for u in 0..k.width_px {
            let Some(d) = f.rgbd_depth(u, v) else {
                continue;
            };
            let p_cam = k.unproject(&Point2::new(f64::from(u), f64::from(v)), d);
            let got = world_from_camera * p_cam;
            let dir = world_from_camera.rotation
                * k.unproject(&Point2::new(f64::from(u), f64::from(v)), 1.0)
                    .coords;
            let o = world_from_camera.translation.vector;
            let t = (p0 - o).dot(&n) / dir.dot(&n);
            let want = o + dir * t;
            worst = worst.max((got.coords - want).norm());
            count += 1;
        }
    }
    assert!(count > 300_000, "{count}");
    eprintln!("unprojection: worst 3D error {worst:.2e} m over {count} px");
    assert!(worst < 1e-6, "worst 3D error {worst} m");
}

trait DepthAt {
    fn rgbd_depth(&self, u: u32, v: u32) -> Option<f64>;
}

impl DepthAt for carina_camera::SyntheticFrame {
    fn rgbd_depth(&self, u: u32, v: u32) -> Option<f64> {
        let d = self.depth_m[(v * self.intrinsics.width_px + u) as usize];
        d.is_finite().then_some(f64::from(d))
    }
}

fn scene_path(name: &str) -> std::path::PathBuf {
    carina_core::fixtures::workspace_root()
        .join("scenes")
        .join(name)
}

#[test]
fn labels_match_voxel_materials_along_each_ray() {
    let scene = Scene::load(scene_path("model_1.toml")).unwrap();
    let model = carina_tissue::TissueModel::from_scene(&scene).unwrap();
    let world = RenderScene::from_tissue(&model, &CellFixtures::default()).unwrap();
    let mut cam = carina_camera::SyntheticCamera::from_scene(&scene, None).unwrap();
    // 2 × 2 subsampling: from the 0.6 m home the tissue covers ~16 k pixels.
    cam.view.intrinsics = zivid::intrinsics(CameraResolution::Sub2x2);
    let f = render(&world, &cam.view, &SensorModel::exact(), &opts()).unwrap();
    let k = f.intrinsics;
    let w2t = model.world_from_trachea().inverse();
    let vs = model.grid().voxel_size_m();
    let (mut tissue_px, mut checked_bg, mut edge_px) = (0, 0, 0);
    for v in 0..k.height_px {
        for u in 0..k.width_px {
            let i = (v * k.width_px + u) as usize;
            let t = f64::from(f.exact_depth_m[i]);
            let dir = cam.view.world_from_camera.rotation
                * k.unproject(&Point2::new(f64::from(u), f64::from(v)), 1.0)
                    .coords;
            let o = cam.view.world_from_camera.translation.vector;
            let at = |s: f64| w2t * Point3::from(o + dir * s);
            let eps = 0.02 * vs / dir.norm();
            let inside = model.material_at_point(&at(t + eps));
            let label = f.label[i];
            let want = Surface::from_material(inside).label() as u8;
            if inside.is_tissue() {
                tissue_px += 1;
                assert_eq!(
                    label, want,
                    "pixel ({u}, {v}): label {label}, voxel {inside:?}"
                );
                assert!(
                    !model.material_at_point(&at(t - eps)).is_tissue(),
                    "tissue before the hit at ({u}, {v})"
                );
            } else if label != 0 {
                // A ray that grazes a voxel edge or corner: the sample just past the hit can
                // fall in the neighbouring air voxel. Then a voxel within 0.05 voxel of the
                // hit point must carry the label, and such pixels must be rare.
                let p = at(t);
                let d = 0.05 * vs;
                let near = [-d, d].iter().any(|&s| {
                    (0..3).any(|a| {
                        let mut q = p;
                        q[a] += s;
                        Surface::from_material(model.material_at_point(&q)).label() as u8 == label
                    })
                });
                assert!(near, "pixel ({u}, {v}) labelled {label} over {inside:?}");
                edge_px += 1;
            } else {
                // Background pixels: no tissue anywhere along the ray before the hit.
                if (u + v) % 9 == 0 && t.is_finite() {
                    checked_bg += 1;
                    let steps = ((t / (0.3 * vs / dir.norm())) as usize).min(200_000);
                    let start = (t - 0.03).max(0.0);
                    for s in 0..steps {
                        let q = start + (t - start) * s as f64 / steps as f64;
                        assert!(
                            !model.material_at_point(&at(q)).is_tissue(),
                            "missed tissue at ({u}, {v})"
                        );
                    }
                }
            }
        }
    }
    eprintln!(
        "labels: {tissue_px} tissue pixels match their voxels; {edge_px} graze a voxel edge; \
         {checked_bg} background rays marched"
    );
    assert!(edge_px * 200 < tissue_px, "{edge_px} edge pixels");
    assert!(
        tissue_px > 5_000 && checked_bg > 1_000,
        "{tissue_px} {checked_bg}"
    );
}
