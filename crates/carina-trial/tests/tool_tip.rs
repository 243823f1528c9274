//! The tool check's tip detector on rendered frames: the electrode (its URDF visuals) is
//! rendered with the structured-light sensor model at known offsets from where the detector
//! believes it is, over tissue, with char beside the tip and a gripper jaw hiding part of the
//! electrode, and the offsets are recovered.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_camera::{
    CameraView, Primitive, RenderOptions, RenderScene, SensorModel, Surface, looking_down, render,
    tool_from_shapes, zivid,
};
use carina_core::scene::{CameraConfig, CameraResolution};
use carina_core::{Pose, RgbdFrame};
use carina_planner::{TipView, ToolModel, estimate_tip_offset, trachea_from_tool_rotation};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

/// The electrode pitched as it cuts, tip 10 mm over a tissue floor, seen from 0.6 m above.
struct Bench {
    shapes: Vec<carina_kinematics::LinkShape>,
    model: ToolModel,
    believed: Pose,
    view: CameraView,
}

fn bench() -> Bench {
    let path = carina_core::fixtures::urdf_path("cautery_tool.urdf");
    let shapes = carina_kinematics::tool_visual_shapes(&path).unwrap();
    let model = ToolModel::from_shapes(&shapes).unwrap();
    let believed = Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.010),
        trachea_from_tool_rotation(28.3_f64.to_radians()),
    );
    let view = CameraView {
        intrinsics: zivid::intrinsics(CameraResolution::Sub2x2),
        world_from_camera: looking_down(Point3::origin(), 0.6, 0.0).unwrap(),
    };
    Bench {
        shapes,
        model,
        believed,
        view,
    }
}

/// Renders the tool moved by `seen_from_believed`, with the floor, char beside the tip and,
/// when `jaw`, a steel jaw over the middle of the electrode.
fn capture(b: &Bench, seen_from_believed: &Pose, jaw: bool, seed: u64) -> RgbdFrame {
    let mut scene = RenderScene::new();
    let floor = Primitive::cuboid(
        Pose::translation(0.0, 0.0, -0.002),
        [0.08, 0.08, 0.004],
        Surface::Trachea,
    );
    scene.add_primitive(floor, "floor").unwrap();
    let char_patch = Primitive::cuboid(
        Pose::translation(0.003, 0.004, 0.0005),
        [0.006, 0.004, 0.001],
        Surface::Char,
    );
    scene.add_primitive(char_patch, "char").unwrap();
    if jaw {
        // Over the electrode 12 mm up from the tip, 3 mm wide: it hides a band across it.
        let c = b.believed * Point3::new(0.0, 0.0, -0.012);
        let jaw = Primitive::cuboid(
            Pose::translation(c.x, c.y, c.z + 0.006),
            [0.003, 0.02, 0.002],
            Surface::Gripper,
        );
        scene.add_primitive(jaw, "jaw").unwrap();
    }
    for (i, p) in tool_from_shapes(&(seen_from_believed * b.believed), &b.shapes)
        .into_iter()
        .enumerate()
    {
        scene.add_primitive(p, &format!("tool {i}")).unwrap();
    }
    let sensor = SensorModel::from_config(&CameraConfig::default());
    let f = render(
        &scene,
        &b.view,
        &sensor,
        &RenderOptions { threads: 2, seed },
    )
    .unwrap();
    RgbdFrame::new(f.color, f.depth_m, f.intrinsics, f.world_from_camera, 0.0).unwrap()
}

fn view_of(frame: &RgbdFrame, roi: Point3<f64>) -> TipView {
    TipView {
        camera_in_world: frame.world_from_camera.translation.vector.into(),
        roi_center_in_world: roi,
        roi_radius_m: 0.035,
    }
}

fn estimate(b: &Bench, frame: &RgbdFrame) -> carina_planner::Result<carina_planner::TipEstimate> {
    let roi = b.believed * Point3::new(0.0, 0.0, -0.02);
    let cloud = carina_perception::tool_points(frame, b.model.chroma, &roi, 0.035).unwrap();
    estimate_tip_offset(&cloud.points_m, &b.believed, &b.model, &view_of(frame, roi))
}

/// `T(tip + d) · R(ω) · T(−tip)` about the believed tip.
fn motion(b: &Bench, d_m: Vector3<f64>, w_rad: Vector3<f64>) -> Pose {
    let tip = b.believed.translation.vector;
    Translation3::from(tip + d_m)
        * UnitQuaternion::from_scaled_axis(w_rad)
        * Translation3::from(-tip)
}

#[test]
fn known_offsets_are_recovered_to_a_tenth_of_a_millimetre() {
    let b = bench();
    for (k, d_mm) in [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, -0.7, 0.0],
        [0.0, 0.0, 1.0],
        [3.0, 2.0, -1.5],
    ]
    .into_iter()
    .enumerate()
    {
        let d = Vector3::from(d_mm) * 1e-3;
        let frame = capture(&b, &motion(&b, d, Vector3::zeros()), false, k as u64);
        let e = estimate(&b, &frame).unwrap();
        let err = (e.offset_world_m - d).norm();
        assert!(
            err < 1e-4,
            "offset {d_mm:?} mm: error {:.3} mm ({e:?})",
            err * 1e3
        );
        assert!(e.sigma_world_m.max() < 1e-4, "{e:?}");
    }
}

#[test]
fn a_rotated_tool_gives_its_tip_not_its_centroid() {
    let b = bench();
    // 1° about the world x axis and a 1 mm shift: the tip moves 1 mm, the shaft 25 mm up
    // another ≈ 0.4 mm.
    let d = Vector3::new(0.0, 0.001, 0.0);
    let w = Vector3::new(1.0_f64.to_radians(), 0.0, 0.0);
    let frame = capture(&b, &motion(&b, d, w), false, 7);
    let e = estimate(&b, &frame).unwrap();
    assert!((e.offset_world_m - d).norm() < 1e-4, "{e:?}");
    // The rotation across the electrode is pinned down; about the vertical, where the
    // electrode is nearly symmetric, it is measured more loosely (its σ says so).
    assert!((e.rotation_world_rad.x - w.x).abs() < 1e-3, "{e:?}");
    let off = (e.rotation_world_rad - w).abs();
    assert!(
        (0..3).all(|k| off[k] < 3.0 * e.sigma_rotation_rad[k] + 2e-4),
        "{e:?}"
    );
}

#[test]
fn a_jaw_over_the_electrode_and_char_beside_it_do_not_move_the_estimate() {
    let b = bench();
    let d = Vector3::new(0.0008, -0.0005, 0.0003);
    let frame = capture(&b, &motion(&b, d, Vector3::zeros()), true, 11);
    let e = estimate(&b, &frame).unwrap();
    assert!((e.offset_world_m - d).norm() < 1.5e-4, "{e:?}");
}

#[test]
fn no_tool_in_view_is_an_error_not_an_estimate() {
    let b = bench();
    // The tool far outside the sphere the detector looks in.
    let frame = capture(&b, &Pose::translation(0.2, 0.0, 0.0), false, 3);
    let err = estimate(&b, &frame).unwrap_err();
    assert!(err.to_string().contains("tool points"), "{err}");
}
