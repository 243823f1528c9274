use super::*;
use carina_core::nalgebra::{Point3, Vector3};
use carina_core::{CameraIntrinsics, Pose, pose::pose_from_xyz_rpy};

fn intrinsics(w: u32, h: u32) -> CameraIntrinsics {
    CameraIntrinsics {
        width_px: w,
        height_px: h,
        fx_px: 500.0,
        fy_px: 400.0,
        cx_px: 3.5,
        cy_px: 2.0,
    }
}

fn plane_frame(depth: f32, pose: Pose) -> RgbdFrame {
    let k = intrinsics(8, 5);
    let color = (0..k.pixel_count()).map(|i| [i as u8, 0, 0]).collect();
    RgbdFrame::new(color, vec![depth; k.pixel_count()], k, pose, 0.0).unwrap()
}

#[test]
fn masked_cloud_of_a_plane_lands_at_known_world_points() {
    let world_from_camera = pose_from_xyz_rpy([0.1, -0.2, 0.5], [std::f64::consts::PI, 0.0, 0.3]);
    let mut frame = plane_frame(0.4, world_from_camera);
    frame.depth_m[2 * 8 + 6] = f32::NAN; // a hole: no point even though masked
    let mut mask = Mask::empty(8, 5);
    for i in [0, 2 * 8 + 6, 4 * 8 + 7, 3 * 8 + 1] {
        mask.data[i] = true;
    }
    let cloud = masked_cloud(&frame, &mask).unwrap();
    assert_eq!(cloud.frame, Frame::World);
    assert_eq!(cloud.organized, None);
    assert_eq!(cloud.len(), 3);
    let d = f64::from(0.4f32);
    for (p, (u, v)) in cloud
        .points_m
        .iter()
        .zip([(0.0, 0.0), (1.0, 3.0), (7.0, 4.0)])
    {
        // Hand-written pinhole model, then the pose as rotation + translation.
        let in_camera = Vector3::new((u - 3.5) * d / 500.0, (v - 2.0) * d / 400.0, d);
        let expected =
            world_from_camera.rotation * in_camera + world_from_camera.translation.vector;
        assert!((p.coords - expected).norm() < 1e-12, "{p} vs {expected}");
    }
    // The camera looks down (roll = pi) from z = 0.5: the plane 0.4 m away is at z = 0.1.
    assert!(cloud.points_m.iter().all(|p| (p.z - 0.1).abs() < 1e-6));
    assert_eq!(cloud.colors.as_ref().unwrap()[2], [(4 * 8 + 7) as u8, 0, 0]);
}

#[test]
fn masked_cloud_rejects_a_mask_of_another_size() {
    let frame = plane_frame(0.4, Pose::identity());
    let err = masked_cloud(&frame, &Mask::empty(4, 5)).unwrap_err();
    assert!(
        err.to_string().contains("masked_cloud mask is 4 x 5"),
        "{err}"
    );
}

#[test]
fn masked_cloud_skips_non_positive_depth() {
    let mut frame = plane_frame(0.4, Pose::identity());
    frame.depth_m[0] = 0.0;
    frame.depth_m[1] = -1.0;
    let cloud = masked_cloud(&frame, &Mask::from_data(8, 5, vec![true; 40]).unwrap()).unwrap();
    assert_eq!(cloud.len(), 38);
    assert!(cloud.points_m.iter().all(|p| *p != Point3::origin()));
}

fn bx(x0: f64, y0: f64, x1: f64, y1: f64) -> Box2 {
    Box2 {
        min_x_px: x0,
        min_y_px: y0,
        max_x_px: x1,
        max_y_px: y1,
    }
}

#[test]
fn box_iou_cases() {
    assert_eq!(
        box_iou(&bx(0.0, 0.0, 2.0, 2.0), &bx(0.0, 0.0, 2.0, 2.0)),
        1.0
    );
    assert_eq!(
        box_iou(&bx(0.0, 0.0, 2.0, 2.0), &bx(2.0, 0.0, 4.0, 2.0)),
        0.0
    );
    // 1 x 2 overlap of two 2 x 2 boxes: 2 / (4 + 4 - 2).
    assert!((box_iou(&bx(0.0, 0.0, 2.0, 2.0), &bx(1.0, 0.0, 3.0, 2.0)) - 1.0 / 3.0).abs() < 1e-12);
    // Contained box: 1 / 16.
    assert!((box_iou(&bx(0.0, 0.0, 4.0, 4.0), &bx(1.0, 1.0, 2.0, 2.0)) - 1.0 / 16.0).abs() < 1e-12);
    assert_eq!(
        box_iou(&bx(0.0, 0.0, 0.0, 0.0), &bx(0.0, 0.0, 0.0, 0.0)),
        0.0
    );
}

#[test]
fn mask_iou_cases() {
    let a = Mask::from_data(3, 1, vec![true, true, false]).unwrap();
    let b = Mask::from_data(3, 1, vec![false, true, true]).unwrap();
    assert_eq!(mask_iou(&a, &b), Some(1.0 / 3.0));
    assert_eq!(mask_iou(&a, &a), Some(1.0));
    assert_eq!(mask_iou(&a, &Mask::empty(3, 1)), Some(0.0));
    assert_eq!(mask_iou(&Mask::empty(3, 1), &Mask::empty(3, 1)), None);
    assert_eq!(
        mask_iou(&a, &Mask::empty(1, 3)),
        None,
        "size mismatch has no IoU"
    );
}

#[test]
fn mask_minus_and_mask_box() {
    let a = Mask::from_data(3, 2, vec![true, true, false, false, true, true]).unwrap();
    let b = Mask::from_data(3, 2, vec![false, true, false, false, false, true]).unwrap();
    let d = mask_minus(&a, &b).unwrap();
    assert_eq!(d.data, vec![true, false, false, false, true, false]);
    assert_eq!(mask_box(&d), Some(bx(0.0, 0.0, 2.0, 2.0)));
    assert_eq!(mask_box(&Mask::empty(3, 2)), None);
    assert!(mask_minus(&a, &Mask::empty(2, 3)).is_err());
}
