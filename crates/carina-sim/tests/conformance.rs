//! The sim backend passes the carina-hal conformance suite.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_hal::RgbdCamera;
use carina_hal::conformance::{self, ConformanceConfig};
use carina_sim::{ArmId, SimArm, SimBackend};

#[test]
fn sim_backend_passes_the_hal_conformance_suite() {
    let mut scene = common::scene("model_1");
    // The smallest mode keeps the render quick in the test profile.
    scene.camera.resolution = carina_core::scene::CameraResolution::Sub4x4;
    let b = SimBackend::from_scene(&scene).unwrap();
    let cfg = ConformanceConfig::default();
    conformance::check_clock(&b.clock).unwrap();
    conformance::check_arm(&b.ur10e, &b.clock, &cfg).unwrap();
    conformance::check_arm(&b.ur5, &b.clock, &cfg).unwrap();
    // The unguarded arms too (the guards must not be what makes them pass).
    conformance::check_arm(&SimArm::new(b.cell(), ArmId::Ur10e), &b.clock, &cfg).unwrap();
    conformance::check_cautery(&b.cautery, &cfg).unwrap();
    conformance::check_gripper(&b.gripper, &cfg).unwrap();
    let t0 = std::time::Instant::now();
    conformance::check_camera(&b.camera).unwrap();
    println!("capture 612x512: {:?}", t0.elapsed());
    // The camera sees the tissue: its frame carries the estimated pose, rendering used the
    // actual one; without injected errors they agree to f32 precision of the joints.
    let f = b.camera.capture().unwrap();
    assert!(f.valid_depth_count() > 1000, "{}", f.valid_depth_count());
    let (actual, estimated) = b.with_cell(|c| {
        (
            c.actual_world_from_camera(),
            c.estimated_world_from_camera(),
        )
    });
    let (dt, _) = carina_core::pose::pose_distance(&actual, &estimated);
    assert!(
        dt < 1e-9
            && (f.world_from_camera.translation.vector - estimated.translation.vector).norm()
                < 1e-9
    );
    b.with_cell(|c| assert!(c.events().is_empty(), "{:?}", c.events()));
}
