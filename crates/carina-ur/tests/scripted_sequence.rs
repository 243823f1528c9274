//! A sequence written only against the hal traits — capture, reach-in, a straight 2 mm/s line
//! with the cautery on, retract home, each motion through `carina_hal::sequence::run_motion`
//! as the workflow's Reach-in / Resect / Retract stages run it — end to end against the UR
//! backend (fake controller + capture camera), and the same function against the hal dummies.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::{JointLimits, Pose, RgbdFrame, Trajectory};
use carina_hal::dummy::{DummyArm, DummyCamera, DummyCautery, ManualClock};
use carina_hal::guard::capped;
use carina_hal::sequence::run_motion;
use carina_hal::{Arm, Cautery, Clock, HalError, RgbdCamera};
use carina_kinematics::{CartesianLineSpec, cartesian_line, joint_trajectory};
use carina_ur::WallClock;
use carina_ur::camera::{CaptureCamera, write_capture};
use carina_ur::cell::guard_arm;
use carina_ur::config::CellConfig;
use carina_ur::digital_out::UrCautery;
use common::*;
use nalgebra::{Translation3, Vector3};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

/// The planned motions of the sequence.
struct Plan {
    reach: Trajectory,
    cut: Trajectory,
    home: Trajectory,
    power_w: f64,
}

/// What the sequence observed.
#[derive(Debug)]
struct Outcome {
    valid_depth_px: usize,
    q_after_reach: Vec<f64>,
    q_after_cut: Vec<f64>,
    q_after_home: Vec<f64>,
    cautery_on_during_cut: bool,
}

/// The sequence, on the hal traits only; any error switches the cautery off and stops the arm
/// (`carina_hal::safety::guarded`) before it is returned.
fn scripted_sequence(
    arm: &dyn Arm,
    cautery: &dyn Cautery,
    camera: &dyn RgbdCamera,
    clock: &dyn Clock,
    plan: &Plan,
) -> carina_hal::Result<Outcome> {
    let margin = Duration::from_secs(5);
    carina_hal::safety::guarded(cautery, &[arm], || {
        let frame = camera.capture()?;
        let q_after_reach = run_motion(arm, clock, &plan.reach, margin)?;
        cautery.set_power_w(plan.power_w)?;
        let t_on = clock.now();
        let q_after_cut = run_motion(arm, clock, &plan.cut, margin)?;
        cautery.set_power_w(0.0)?;
        let energized_s = (clock.now() - t_on).as_secs_f64();
        let q_after_home = run_motion(arm, clock, &plan.home, margin)?;
        Ok(Outcome {
            valid_depth_px: frame.valid_depth_count(),
            q_after_reach,
            q_after_cut,
            q_after_home,
            cautery_on_during_cut: (energized_s - plan.cut.duration_s()).abs() < 0.1,
        })
    })
}

/// The host's model of the fake UR10e: its URDF with the fake's own calibration, as
/// `carina_ur::calibration::calibrated_model` reads it from the primary interface
/// (tests/calibration.rs checks that reading).
fn kin() -> Arc<carina_kinematics::ArmModel> {
    let nominal = ur10e_kinematics();
    let table = carina_kinematics::DhTable::nominal(&nominal.dh())
        .plus(&carina_ur::fake::FAKE_CALIBRATION_DELTAS);
    Arc::new(nominal.with_dh_calibration(&table, [0; 6]).unwrap())
}

/// Reach 4 cm down from home, cut 4 mm along +x at 2 mm/s, return home.
fn plan(limits: &JointLimits, speed_m_per_s: f64) -> (Plan, Pose, Pose) {
    let k = kin();
    let home_pose = k.fk(&HOME);
    let start = Translation3::from(Vector3::new(0.0, 0.0, -0.04)) * home_pose;
    let end = Translation3::from(Vector3::new(0.004, 0.0, 0.0)) * start;
    let q_reach = k.ik_nearest(&start, &HOME).unwrap();
    let reach = joint_trajectory(&[HOME.to_vec(), q_reach.to_vec()], limits, 0.008).unwrap();
    let spec = CartesianLineSpec {
        speed_m_per_s,
        ..CartesianLineSpec::default()
    };
    let cut = cartesian_line(&k, &start, &end, &q_reach, &spec).unwrap();
    let q_end: Vec<f64> = cut.points.last().unwrap().positions_rad.clone();
    let home = joint_trajectory(&[q_end, HOME.to_vec()], limits, 0.008).unwrap();
    (
        Plan {
            reach,
            cut,
            home,
            power_w: 24.0,
        },
        start,
        end,
    )
}

fn cell_config() -> CellConfig {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cell.example.toml");
    CellConfig::parse(&std::fs::read_to_string(&p).unwrap(), &p).unwrap()
}

/// A capture rendered by the synthetic camera (carina-camera) of shipped scene model_1 at the
/// 4 × 4 subsampled resolution, computed once per test binary.
fn synthetic_capture() -> RgbdFrame {
    static FRAME: std::sync::OnceLock<RgbdFrame> = std::sync::OnceLock::new();
    FRAME
        .get_or_init(|| {
            let path = carina_core::fixtures::scene_path("model_1");
            let mut scene = carina_core::scene::Scene::load(path).unwrap();
            scene.camera.resolution = carina_core::scene::CameraResolution::Sub4x4;
            let cam = carina_camera::SyntheticCamera::from_scene(&scene, None).unwrap();
            let world = carina_camera::scene_world(&scene).unwrap();
            let opts = carina_camera::RenderOptions {
                threads: 1,
                seed: 7,
            };
            let f = cam.capture(&world, &opts).unwrap();
            f.to_rgbd(cam.view.world_from_camera, 0.0).unwrap()
        })
        .clone()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn scripted_sequence_runs_on_the_ur_backend_against_the_fake() {
    let f = fake();
    let r = robot(&f);
    let cfg = cell_config();
    let cautery = Arc::new(UrCautery::new(Arc::clone(&r), CAUTERY, cfg.cautery.power_w));
    let c: Arc<dyn Cautery> = cautery.clone();
    let arm = guard_arm(Arc::clone(&r), kin(), Pose::identity(), &cfg, c);
    let dir = tempfile::tempdir().unwrap();
    write_capture(dir.path(), "capture_0000", &synthetic_capture()).unwrap();
    let camera =
        CaptureCamera::new(dir.path(), Vec::new(), Duration::from_secs(2), 1.0, false).unwrap();
    let limits = capped(r.joint_limits(), 0.08);
    let (plan, start, end) = plan(&limits, 0.002);

    let out = scripted_sequence(&arm, &*cautery, &camera, &WallClock::new(), &plan).unwrap();

    assert_eq!(out.valid_depth_px, synthetic_capture().valid_depth_count());
    assert!(out.valid_depth_px > 100_000, "{}", out.valid_depth_px);
    assert!(out.cautery_on_during_cut);
    assert_eq!(f.digital_outputs() & 1, 0, "cautery off at the end");
    let k = kin();
    let q6 = |q: &[f64]| -> [f64; 6] { std::array::from_fn(|i| q[i]) };
    let (d_start, _) = carina_core::pose::pose_distance(&k.fk(&q6(&out.q_after_reach)), &start);
    let (d_end, _) = carina_core::pose::pose_distance(&k.fk(&q6(&out.q_after_cut)), &end);
    assert!(
        d_start < 1e-3 && d_end < 1e-3,
        "tool off the line: {d_start} m / {d_end} m"
    );
    // The controller's own TCP pose agrees with the host's FK of the measured joints.
    let s = r.state().unwrap();
    let fk_now = k.fk(&s.actual_q);
    let (d, _) = carina_core::pose::pose_distance(&s.actual_tcp_pose.to_isometry(), &fk_now);
    assert!(d < 1e-9, "{d}");
    assert!(max_diff(&out.q_after_home, &HOME) < 1e-3);
    assert!(r.fault().is_none(), "{:?}", r.fault());
}

#[test]
fn a_cut_faster_than_the_cut_speed_cap_is_refused_before_anything_moves() {
    let f = fake();
    let r = robot(&f);
    let cfg = cell_config();
    let cautery = Arc::new(UrCautery::new(Arc::clone(&r), CAUTERY, 24.0));
    let c: Arc<dyn Cautery> = cautery.clone();
    let arm = guard_arm(Arc::clone(&r), kin(), Pose::identity(), &cfg, c);
    let dir = tempfile::tempdir().unwrap();
    write_capture(dir.path(), "c", &synthetic_capture()).unwrap();
    let camera =
        CaptureCamera::new(dir.path(), Vec::new(), Duration::from_secs(2), 1.0, false).unwrap();
    let (plan, _, _) = plan(&capped(r.joint_limits(), 0.08), 0.004);
    let e = scripted_sequence(&arm, &*cautery, &camera, &WallClock::new(), &plan).unwrap_err();
    assert!(
        matches!(e, HalError::ToolSpeed { limit_m_per_s, .. } if (limit_m_per_s - 0.0021).abs() < 1e-12),
        "{e}"
    );
    assert_eq!(
        f.digital_outputs() & 1,
        0,
        "guarded() switched the cautery off"
    );
    assert_eq!(cautery.power_w().unwrap(), 0.0);
}

#[test]
fn the_same_sequence_runs_on_the_hal_dummies() {
    let clock = Arc::new(ManualClock::new());
    let limits = capped(ur10e_limits(), 0.08);
    let arm = DummyArm::new("ur10e", limits.clone(), HOME.to_vec(), clock.clone()).unwrap();
    let cautery = DummyCautery::new(50.0);
    let camera = DummyCamera::new(synthetic_capture(), clock.clone());
    let (plan, _, _) = plan(&limits, 0.002);
    let out = scripted_sequence(&arm, &cautery, &camera, &*clock, &plan).unwrap();
    assert!(out.cautery_on_during_cut);
    assert!(max_diff(&out.q_after_home, &HOME) < 1e-9);
}

#[test]
fn guards_refuse_workspace_and_joint_speed_violations_before_sending() {
    let f = fake();
    let r = robot(&f);
    let mut cfg = cell_config();
    let c: Arc<dyn Cautery> = Arc::new(UrCautery::new(Arc::clone(&r), CAUTERY, 24.0));
    // A box whose ceiling is 5 cm above the tool at home.
    let z_home = kin().fk(&HOME).translation.vector.z;
    cfg.safety.workspace_max_m[2] = z_home + 0.05;
    let arm = guard_arm(Arc::clone(&r), kin(), Pose::identity(), &cfg, c);
    let k = kin();
    let up = Translation3::from(Vector3::new(0.0, 0.0, 0.10)) * k.fk(&HOME);
    let q_up = k.ik_nearest(&up, &HOME).unwrap();
    let limits = capped(r.joint_limits(), 0.08);
    let t = joint_trajectory(&[HOME.to_vec(), q_up.to_vec()], &limits, 0.008).unwrap();
    let e = arm.send_trajectory(&t).unwrap_err();
    assert!(matches!(e, HalError::Workspace { axis: 'z', .. }), "{e}");
    // Joint speed above the cell's cap (0.5 rad/s): the same path at robot speed limits.
    let fast = joint_trajectory(
        &[HOME.to_vec(), q_reach_down(&k).to_vec()],
        &r.joint_limits(),
        0.008,
    )
    .unwrap();
    let e = arm.send_trajectory(&fast).unwrap_err();
    assert!(
        matches!(
            e,
            HalError::JointVelocityLimit { .. } | HalError::ToolSpeed { .. }
        ),
        "{e}"
    );
    std::thread::sleep(Duration::from_millis(100));
    assert!(max_diff(&f.q(), &HOME) < 1e-12, "nothing moved");
}

fn q_reach_down(k: &carina_kinematics::ArmModel) -> [f64; 6] {
    let down = Translation3::from(Vector3::new(0.0, 0.0, -0.2)) * k.fk(&HOME);
    k.ik_nearest(&down, &HOME).unwrap()
}
