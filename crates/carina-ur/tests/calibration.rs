//! Each arm's own kinematics calibration: read from the controller's primary interface (or a
//! calibration YAML), the host's FK of `actual_q` lands on the controller's `actual_TCP_pose`;
//! ignored (the nominal table), `hw check` and the cell refuse, saying by how much.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_kinematics::ArmModel;
use carina_ur::calibration::{
    MAX_TCP_DISAGREEMENT_M, calibrated_model, check_agreement, tcp_disagreement,
};
use carina_ur::cell::{check, format_report};
use carina_ur::config::{CalibrationChoice, CellConfig, ControllerConfig};
use carina_ur::fake::{FAKE_CALIBRATION_DELTAS, FakeController};
use carina_ur::primary::read_kinematics_info;
use carina_ur::robot::inspect;
use common::*;
use std::path::Path;
use std::time::Duration;

const T: Duration = Duration::from_secs(2);

fn example_cell() -> CellConfig {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cell.example.toml");
    CellConfig::load(&p).unwrap()
}

fn point_at(r: &mut ControllerConfig, f: &FakeController) {
    r.host = f.rtde_addr().ip();
    r.rtde_port = f.rtde_addr().port();
    r.dashboard_port = f.dashboard_addr().port();
    r.script_port = f.script_addr().port();
    r.primary_port = f.primary_addr().port();
}

fn nominal() -> ArmModel {
    (*ur10e_kinematics()).clone()
}

#[test]
fn the_controllers_calibration_puts_host_fk_on_its_tcp_pose() {
    let f = fake();
    let info = read_kinematics_info(f.primary_addr(), T).unwrap();
    assert_eq!(info.checksum[0], 0x5eed_0001);
    let expected =
        carina_kinematics::DhTable::nominal(&nominal().dh()).plus(&FAKE_CALIBRATION_DELTAS);
    assert_eq!(info.dh, expected);

    let mut cell = example_cell();
    point_at(&mut cell.robots.ur10e, &f);
    let calibrated = calibrated_model("ur10e", &cell.robots.ur10e, &nominal(), T).unwrap();
    let state = inspect(f.rtde_addr(), f.dashboard_addr(), T).unwrap().state;
    let (dt, dr) = tcp_disagreement(&calibrated, &state);
    assert!(
        dt < 1e-6 && dr < 1e-6,
        "calibrated host FK misses by {dt:e} m {dr:e} rad"
    );
    check_agreement("ur10e", &calibrated, &state).unwrap();

    // The nominal table misses it by more than the check allows, and is refused.
    let (dt, _) = tcp_disagreement(&nominal(), &state);
    assert!(dt > MAX_TCP_DISAGREEMENT_M, "{dt:e}");
    let e = check_agreement("ur10e", &nominal(), &state)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ur10e") && e.contains("mm") && e.contains("nominal"),
        "{e}"
    );
    eprintln!(
        "nominal host FK misses the fake's actual_TCP_pose by {:.3} mm",
        dt * 1e3
    );
}

#[test]
fn a_calibration_yaml_gives_the_same_model() {
    let f = fake();
    let info = read_kinematics_info(f.primary_addr(), T).unwrap();
    let from_dh = carina_kinematics::ArmCalibration::from_dh(
        &info.dh,
        nominal().ur_ik().base_from_dh0,
        info.checksum,
    )
    .unwrap();
    // Written in the ROS description's format.
    let mut yaml = String::from("kinematics:\n");
    for (name, o) in carina_kinematics::calibration::YAML_JOINTS
        .iter()
        .zip(&from_dh.joint_origins)
    {
        let (r, p, y) = o.rotation.euler_angles();
        let t = o.translation.vector;
        yaml += &format!(
            "  {name}:\n    x: {:e}\n    y: {:e}\n    z: {:e}\n    roll: {r:e}\n    pitch: {p:e}\n    yaw: {y:e}\n",
            t.x, t.y, t.z
        );
    }
    yaml += "  hash: calib_fake\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ur10e_calibration.yaml");
    std::fs::write(&path, yaml).unwrap();
    let mut cell = example_cell();
    point_at(&mut cell.robots.ur10e, &f);
    cell.robots.ur10e.calibration = CalibrationChoice::File(path.clone());
    let model = calibrated_model("ur10e", &cell.robots.ur10e, &nominal(), T).unwrap();
    let state = inspect(f.rtde_addr(), f.dashboard_addr(), T).unwrap().state;
    let (dt, dr) = tcp_disagreement(&model, &state);
    assert!(dt < 1e-6 && dr < 1e-6, "{dt:e} {dr:e}");
    // A missing file is named.
    cell.robots.ur10e.calibration = CalibrationChoice::File(dir.path().join("none.yaml"));
    let e = calibrated_model("ur10e", &cell.robots.ur10e, &nominal(), T)
        .unwrap_err()
        .to_string();
    assert!(e.contains("none.yaml"), "{e}");
}

#[test]
fn hw_check_reports_the_calibration_and_refuses_when_it_is_ignored() {
    let (a, b) = (fake(), fake());
    let mut cell = example_cell();
    point_at(&mut cell.robots.ur10e, &a);
    point_at(&mut cell.robots.ur5, &b);
    // Both fakes are UR10e controllers; the UR5 entry must name a UR10e description.
    if let Some(p) = &mut cell.procedure {
        p.ur5_urdf = p.ur10e_urdf.clone();
    }
    let reports = check(&cell, T);
    for (name, r) in &reports {
        let text = format_report(name, r.as_ref().unwrap());
        assert!(
            text.contains("calibration: controller (checksum 5eed0001"),
            "{text}"
        );
        assert!(text.contains("frames: "), "{text}");
    }
    cell.robots.ur5.calibration = CalibrationChoice::Nominal;
    let reports = check(&cell, T);
    assert!(reports[0].1.is_ok());
    let e = reports[1].1.as_ref().unwrap_err().to_string();
    assert!(e.contains("ur5") && e.contains("actual_TCP_pose"), "{e}");
    // A controller that sends no calibration is an error saying how to give one.
    let silent = fake_with(carina_ur::fake::FakeConfig {
        kinematics: Some(ur10e_kinematics()),
        ..Default::default()
    });
    point_at(&mut cell.robots.ur5, &silent);
    cell.robots.ur5.calibration = CalibrationChoice::Controller;
    let reports = check(&cell, Duration::from_millis(500));
    let e = reports[1].1.as_ref().unwrap_err().to_string();
    assert!(
        e.contains("kinematics calibration") && e.contains("file"),
        "{e}"
    );
}
