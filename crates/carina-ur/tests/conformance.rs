//! The hal conformance suite against the UR backend talking to the fake controller.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::{CameraIntrinsics, Pose, RgbdFrame};
use carina_hal::conformance::{self, ConformanceConfig};
use carina_hal::{Arm, Cautery};
use carina_ur::WallClock;
use carina_ur::camera::{CaptureCamera, write_capture};
use carina_ur::cell::guard_arm;
use carina_ur::config::CellConfig;
use carina_ur::digital_out::{DigitalOutputGripper, UrCautery};
use common::*;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

fn cell_config() -> CellConfig {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cell.example.toml"),
    )
    .unwrap();
    CellConfig::parse(&text, Path::new("cell.example.toml")).unwrap()
}

#[test]
fn ur_arm_passes_the_conformance_suite() {
    let f = fake();
    let r = robot(&f);
    let clock = WallClock::new();
    conformance::check_clock(&clock).unwrap();
    conformance::check_arm(&r, &clock, &ConformanceConfig::default()).unwrap();
    // The robot really moved on the controller side and ended where it reports.
    let q_fake = f.q();
    let q = r.joint_state().unwrap().positions_rad;
    for i in 0..6 {
        assert!(
            (q_fake[i] - q[i]).abs() < 5e-3,
            "joint {i}: {} vs {}",
            q_fake[i],
            q[i]
        );
    }
    assert!(r.fault().is_none(), "{:?}", r.fault());
}

#[test]
fn guarded_ur_arm_passes_the_conformance_suite() {
    let f = fake();
    let r = robot(&f);
    let cfg = cell_config();
    let cautery: Arc<dyn Cautery> = Arc::new(UrCautery::new(Arc::clone(&r), CAUTERY, 24.0));
    let arm = guard_arm(
        Arc::clone(&r),
        ur10e_kinematics(),
        Pose::identity(),
        &cfg,
        cautery,
    );
    conformance::check_arm(&arm, &WallClock::new(), &ConformanceConfig::default()).unwrap();
}

#[test]
fn cautery_and_gripper_outputs_pass_the_conformance_suite() {
    let f = fake();
    let r = robot(&f);
    let cfg = ConformanceConfig::default();
    let cautery = UrCautery::new(Arc::clone(&r), CAUTERY, cfg.test_power_w);
    conformance::check_cautery(&cautery, &cfg).unwrap();
    // The output on the controller follows.
    cautery.set_power_w(cfg.test_power_w).unwrap();
    assert_eq!(f.digital_outputs() & 1, 1);
    cautery.set_power_w(0.0).unwrap();
    assert_eq!(f.digital_outputs() & 1, 0);
    let gripper = DigitalOutputGripper::new(Arc::clone(&r), GRIPPER, cfg.test_retraction_m);
    conformance::check_gripper(&gripper, &cfg).unwrap();
    assert_eq!(f.digital_outputs() & 2, 0);
}

fn plane_frame() -> RgbdFrame {
    let k = CameraIntrinsics::centered(8, 6, 10.0);
    let mut depth = vec![0.5f32; 48];
    depth[7] = f32::NAN;
    let color = (0..48)
        .map(|i| [i as u8, 2 * i as u8, 255 - i as u8])
        .collect();
    RgbdFrame::new(color, depth, k, Pose::translation(0.1, 0.2, 0.6), 0.0).unwrap()
}

#[test]
fn capture_camera_passes_the_conformance_suite_and_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let frame = plane_frame();
    write_capture(dir.path(), "cap_000", &frame).unwrap();
    let cam = CaptureCamera::new(
        dir.path(),
        Vec::new(),
        Duration::from_millis(300),
        1.0,
        false,
    )
    .unwrap();
    conformance::check_camera(&cam).unwrap();
    // The next capture is not there: a clear timeout, not a hang.
    let e = cam.next_capture().unwrap_err().to_string();
    assert!(e.contains("no new capture"), "{e}");
    write_capture(dir.path(), "cap_001", &frame).unwrap();
    let back = cam.next_capture().unwrap();
    assert_eq!(back.color, frame.color);
    assert_eq!(back.intrinsics, frame.intrinsics);
    assert!(back.depth_m[7].is_nan());
    for (a, b) in back.depth_m.iter().zip(&frame.depth_m) {
        assert!(a.is_nan() && b.is_nan() || (a - b).abs() < 1e-6);
    }
    let (dt, dr) =
        carina_core::pose::pose_distance(&back.world_from_camera, &frame.world_from_camera);
    assert!(dt < 1e-12 && dr < 1e-9);
}

#[test]
fn malformed_captures_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    write_capture(dir.path(), "a", &plane_frame()).unwrap();
    std::fs::write(dir.path().join("a.intrinsics.json"), "{\"width_px\": 8}").unwrap();
    let cam = CaptureCamera::new(
        dir.path(),
        Vec::new(),
        Duration::from_millis(200),
        1.0,
        false,
    )
    .unwrap();
    let e = cam.next_capture().unwrap_err().to_string();
    assert!(e.contains("a.intrinsics.json"), "{e}");
    write_capture(dir.path(), "b", &plane_frame()).unwrap();
    let p = dir.path().join("b.pose.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    v["rotation_xyzw"] = serde_json::json!([0.0, 0.0, 0.0, 2.0]);
    std::fs::write(&p, v.to_string()).unwrap();
    let e = cam.next_capture().unwrap_err().to_string();
    assert!(
        e.contains("b.pose.json") && e.contains("unit quaternion"),
        "{e}"
    );
}

#[test]
fn a_measured_pose_replaces_the_pose_file() {
    let dir = tempfile::tempdir().unwrap();
    let frame = plane_frame();
    // An earlier export without a pose file is skipped like any existing capture.
    write_capture(dir.path(), "old", &frame).unwrap();
    std::fs::remove_file(dir.path().join("old.pose.json")).unwrap();
    let measured = Pose::translation(-0.3, 0.05, 0.7);
    let calls = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counter = calls.clone();
    let cam = CaptureCamera::new(
        dir.path(),
        Vec::new(),
        Duration::from_millis(300),
        1.0,
        true,
    )
    .unwrap()
    .with_pose_source(Box::new(move || {
        counter.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        Ok(measured)
    }))
    .unwrap();
    let e = cam.next_capture().unwrap_err().to_string();
    assert!(
        e.contains("no new capture"),
        "the old export was skipped: {e}"
    );
    // A camera SDK's export: cloud, colour and intrinsics, no pose file.
    write_capture(dir.path(), "zivid_0001", &frame).unwrap();
    std::fs::remove_file(dir.path().join("zivid_0001.pose.json")).unwrap();
    let back = cam.next_capture().unwrap();
    let (dt, dr) = carina_core::pose::pose_distance(&back.world_from_camera, &measured);
    assert!(dt < 1e-12 && dr < 1e-12, "{:?}", back.world_from_camera);
    assert_eq!(back.color, frame.color);
    assert_eq!(calls.load(std::sync::atomic::Ordering::SeqCst), 2);
    // A failing measurement is the capture's error: no frame with a made-up pose.
    let failing = CaptureCamera::new(
        dir.path(),
        Vec::new(),
        Duration::from_millis(100),
        1.0,
        false,
    )
    .unwrap()
    .with_pose_source(Box::new(|| {
        Err(carina_ur::UrError::Fault("ur5 joints unavailable".into()))
    }))
    .unwrap();
    let e = failing.next_capture().unwrap_err().to_string();
    assert!(e.contains("ur5 joints unavailable"), "{e}");
}
