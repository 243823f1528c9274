//! End-to-end capture of a shipped scene, file read-back, bad input, and the cell layout.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_camera::{
    CameraMount, CameraView, RenderOptions, RenderScene, SensorModel, SyntheticCamera, render,
    scene_world, write_frame, zivid,
};
use carina_core::io::capture::{PngPixels, read_capture, read_png};
use carina_core::scene::{CameraResolution, Scene};
use nalgebra::Point3;
use std::path::{Path, PathBuf};

fn scene_path(name: &str) -> PathBuf {
    carina_core::fixtures::workspace_root()
        .join("scenes")
        .join(name)
}

#[test]
fn model_1_capture_reads_back_in_standard_formats() {
    let mut scene = Scene::load(scene_path("model_1.toml")).unwrap();
    scene.camera.resolution = CameraResolution::Sub4x4;
    let world = scene_world(&scene).unwrap();
    let cam = SyntheticCamera::from_scene(&scene, None).unwrap();
    // The home pose looks down at the tissue from the Zivid's optimal range (350–900 mm).
    let z = cam.view.world_from_camera.translation.z;
    assert!((0.35..=0.9).contains(&z), "camera height {z}");
    let f = cam
        .capture(
            &world,
            &RenderOptions {
                threads: 2,
                seed: 1,
            },
        )
        .unwrap();
    assert!(
        f.label.contains(&1) && f.label.contains(&2),
        "trachea and tumor in view"
    );
    let dir = tempfile::tempdir().unwrap();
    let paths = write_frame(&f, dir.path(), "model_1", 1, &cam.sensor).unwrap();
    let valid = f.stats.valid_points as usize;
    assert!(valid > 100_000);
    for p in [paths.pcd(), paths.ply()] {
        let c = carina_core::io::read_point_cloud(&p).unwrap();
        assert_eq!(c.valid_count(), valid, "{}", p.display());
        assert_eq!(c.organized, Some((612, 512)));
    }
    match read_png(&paths.color_png(), 612, 512).unwrap() {
        PngPixels::Rgb8(c) => assert_eq!(c, f.color),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        read_png(&paths.depth_png(), 612, 512).unwrap(),
        PngPixels::Gray16(_)
    ));
    assert_eq!(
        read_png(&paths.label_png(), 612, 512).unwrap(),
        PngPixels::Gray8(f.label.clone())
    );
    let back = read_capture(&paths).unwrap();
    assert_eq!(back.valid_depth_count(), valid);
    assert_eq!(back.intrinsics, f.intrinsics);
    let meta = std::fs::read_to_string(dir.path().join("model_1.meta.json")).unwrap();
    assert!(meta.contains("\"empty\": false"), "{meta}");
}

#[test]
fn a_camera_that_sees_nothing_gives_an_empty_marked_frame() {
    let scene = Scene::load(scene_path("model_1.toml")).unwrap();
    let world = scene_world(&scene).unwrap();
    let up = carina_core::pose::pose_from_xyz_rpy([0.0, 0.0, 0.5], [0.0; 3]); // optical +z = world up
    let view = CameraView {
        intrinsics: zivid::intrinsics(CameraResolution::Sub4x4),
        world_from_camera: up,
    };
    let f = render(
        &world,
        &view,
        &SensorModel::exact(),
        &RenderOptions {
            threads: 1,
            seed: 0,
        },
    )
    .unwrap();
    assert!(
        f.is_empty() && f.depth_m.iter().all(|d| d.is_nan()) && f.label.iter().all(|l| *l == 0)
    );
    let dir = tempfile::tempdir().unwrap();
    write_frame(&f, dir.path(), "nothing", 0, &SensorModel::exact()).unwrap();
    let meta = std::fs::read_to_string(dir.path().join("nothing.meta.json")).unwrap();
    assert!(meta.contains("\"empty\": true"));
    // An empty scene too.
    let f = render(
        &RenderScene::new(),
        &view,
        &SensorModel::exact(),
        &RenderOptions::default(),
    )
    .unwrap();
    assert!(f.is_empty());
}

#[test]
fn bad_input_is_a_clear_error() {
    let text = std::fs::read_to_string(scene_path("model_1.toml"))
        .unwrap()
        .replace("resolution = \"2x2\"", "resolution = \"3x3\"");
    let err = Scene::parse_str(&text, Path::new("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("camera.resolution"), "{err}");
    let mut view = CameraView {
        intrinsics: zivid::intrinsics(CameraResolution::Sub4x4),
        world_from_camera: carina_camera::looking_down(Point3::origin(), 0.4, 0.0).unwrap(),
    };
    view.intrinsics.fx_px = 0.0;
    let err = render(
        &RenderScene::new(),
        &view,
        &SensorModel::exact(),
        &RenderOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("fx_px"), "{err}");
    view.intrinsics = zivid::intrinsics(CameraResolution::Sub4x4);
    view.world_from_camera.translation.vector.x = f64::NAN;
    assert!(
        render(
            &RenderScene::new(),
            &view,
            &SensorModel::exact(),
            &RenderOptions::default()
        )
        .is_err()
    );
    let mut sensor = SensorModel::exact();
    sensor.params.speckle_dropout_prob = 1.5;
    view.world_from_camera = carina_core::Pose::identity();
    let err = render(
        &RenderScene::new(),
        &view,
        &sensor,
        &RenderOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("camera.sensor.speckle_dropout_prob"), "{err}");
    assert!(zivid::parse_resolution("16x16").is_err());
    // A missing mount URDF names the file.
    let mut scene = Scene::load(scene_path("model_1.toml")).unwrap();
    scene.camera.mount_urdf = "does_not_exist.urdf".into();
    let err = SyntheticCamera::from_scene(&scene, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("does_not_exist.urdf"), "{err}");
}

#[test]
fn ur10e_at_home_is_out_of_the_camera_view() {
    for m in 1..=5 {
        let scene = Scene::load(scene_path(&format!("model_{m}.toml"))).unwrap();
        let cam = SyntheticCamera::from_scene(&scene, None).unwrap();
        let mount = CameraMount::from_scene(&scene).unwrap();
        assert!(
            mount
                .world_from_camera(&scene.robots.ur5.home_q_rad)
                .translation
                .z
                > 0.3
        );
        let tool = scene.resolve(Path::new("../urdf/cautery_tool.urdf"));
        let arm = carina_kinematics::ArmModel::ur10e_from_urdf(
            scene.resolve(&scene.robots.ur10e.urdf),
            Some(tool.as_path()),
        )
        .unwrap();
        let q = scene.robots.ur10e.home_q_rad;
        let base = scene.robots.ur10e.base.to_pose();
        let mut pts: Vec<Point3<f64>> = arm
            .chain()
            .link_poses(&q)
            .unwrap()
            .iter()
            .map(|p| base * Point3::from(p.translation.vector))
            .collect();
        pts.push(base * Point3::from(arm.fk(&q).translation.vector));
        let k = cam.view.intrinsics;
        let camera_from_world = cam.view.world_from_camera.inverse();
        for p in pts.iter().skip(1) {
            let q = camera_from_world * p;
            // Links (and the 5 mm-radius tool, with margin) stay out of the image.
            let visible = k.project(&q).is_some_and(|px| {
                let margin = 0.1 * k.fx_px / q.z.max(0.05);
                px.x > -margin
                    && px.y > -margin
                    && px.x < f64::from(k.width_px) + margin
                    && px.y < f64::from(k.height_px) + margin
            });
            assert!(!visible, "model_{m}: UR10e point {p:?} is in view");
        }
    }
}
