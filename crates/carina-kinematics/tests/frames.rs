//! UR descriptions in the layout of UR's ROS description (ROS-Industrial frames: REP-103
//! `base_link`, controller `base`, `flange`, `tool0`) answer in the controller's convention,
//! exactly as this project's URDFs do; a description that does not name the controller's
//! frames is refused, naming the links.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::pose::pose_distance;
use carina_kinematics::{ArmFrames, ArmModel, FrameConvention, KinematicsError, parse_robot};
use common::*;
use std::path::{Path, PathBuf};

/// The test copies, written by `urdf/generate_ur_urdf.py --ros-industrial` from the same DH
/// tables as `urdf/`.
fn ros_industrial(model: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/{model}_ros_industrial.urdf"))
}

fn ros_ur10e() -> ArmModel {
    ArmModel::ur10e_from_urdf(ros_industrial("ur10e"), None).unwrap()
}

#[test]
fn frames_are_found_by_name_in_both_layouts() {
    let f = ros_ur10e().frames().cloned().unwrap();
    assert_eq!(f.convention, FrameConvention::RosIndustrial);
    assert_eq!(
        (
            f.base_link.as_str(),
            f.flange_link.as_str(),
            f.root_link.as_str()
        ),
        ("base", "tool0", "base_link")
    );
    // REP-103's base_link is π about z from the controller's base.
    let (dt, dr) = pose_distance(
        &f.base_from_root,
        &carina_core::Pose::rotation(nalgebra::Vector3::z() * std::f64::consts::PI),
    );
    assert!(dt < 1e-12 && dr < 1e-12, "{dt} {dr}");
    let own = ur10e().frames().cloned().unwrap();
    assert_eq!(own.convention, FrameConvention::Carina);
    assert_eq!(
        (own.base_link.as_str(), own.flange_link.as_str()),
        ("base_link", "wrist_3_link")
    );
    assert_eq!(own.base_from_root, carina_core::Pose::identity());
}

#[test]
fn fk_and_ik_agree_with_the_projects_urdfs_over_10000_joint_vectors() {
    for (model, own) in [("ur10e", ur10e()), ("ur5", ur5())] {
        let ros = if model == "ur10e" {
            ros_ur10e()
        } else {
            ArmModel::ur5_from_urdf(ros_industrial(model), None).unwrap()
        };
        let mut r = rng(21);
        let (mut worst_t, mut worst_r) = (0.0_f64, 0.0_f64);
        for k in 0..10_000 {
            let q = random_q(&mut r, &own);
            let (dt, dr) = pose_distance(&own.fk(&q), &ros.fk(&q));
            worst_t = worst_t.max(dt);
            worst_r = worst_r.max(dr);
            if k % 500 == 0 {
                // The closed-form IK read from the ROS layout finds the same joints.
                let back = ros.ik_nearest(&ros.fk(&q), &q).unwrap();
                assert!(
                    max_angle_diff(&back, &q) < 1e-7,
                    "{model}: {back:?} vs {q:?}"
                );
            }
        }
        assert!(
            worst_t < 1e-9 && worst_r < 1e-9,
            "{model}: {worst_t:e} m, {worst_r:e} rad"
        );
    }
}

#[test]
fn the_issue_example_answers_in_the_controllers_frame() {
    // q = (0.3, −1.2, 1.1, −0.5, 1.4, 0.2): (−0.853, −0.467, +0.775) m from the controller and
    // the project's URDF; REP-103's base_link would give (+0.853, +0.467, +0.775).
    let q = [0.3, -1.2, 1.1, -0.5, 1.4, 0.2];
    let p = ros_ur10e().fk_flange(&q).translation.vector;
    let own = ur10e().fk_flange(&q).translation.vector;
    assert!((p - own).norm() < 1e-9, "{p} vs {own}");
    assert!(
        (p.x + 0.853).abs() < 5e-4 && (p.y + 0.467).abs() < 5e-4 && (p.z - 0.775).abs() < 5e-4,
        "{p}"
    );
}

/// The ROS layout with some of its empty links (and the joints to them) removed.
fn without(links: &[&str]) -> String {
    let text = std::fs::read_to_string(ros_industrial("ur10e")).unwrap();
    let mut out: Vec<&str> = Vec::new();
    let mut joint: Vec<&str> = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        if links.iter().any(|l| t == format!("<link name=\"{l}\"/>")) {
            continue;
        }
        if t.starts_with("<joint ") || !joint.is_empty() {
            joint.push(line);
            if t.starts_with("</joint>") {
                let to_removed = joint.iter().any(|j| {
                    links
                        .iter()
                        .any(|l| j.contains(&format!("<child link=\"{l}\"/>")))
                });
                if !to_removed {
                    out.append(&mut joint);
                }
                joint.clear();
            }
            continue;
        }
        out.push(line);
    }
    out.join("\n")
}

fn resolve_err(text: &str) -> String {
    let path = Path::new("vendor/ur10e.urdf");
    let robot = parse_robot(text, path).unwrap();
    let e = ArmFrames::resolve(&robot, path).unwrap_err();
    assert!(matches!(e, KinematicsError::AmbiguousFrames { .. }), "{e}");
    e.to_string()
}

#[test]
fn a_description_without_the_controller_frames_is_refused_naming_the_links() {
    // REP-103 layout without `base`: planning in its base_link would mirror every motion.
    let e = resolve_err(&without(&["base"]));
    assert!(
        e.contains("vendor/ur10e.urdf")
            && e.contains("`base_link_inertia`")
            && e.contains("`base`"),
        "{e}"
    );
    // `base` without `tool0`.
    let e = resolve_err(&without(&["tool0"]));
    assert!(e.contains("`base`") && e.contains("`tool0`"), "{e}");
    // Neither convention's names.
    let e = resolve_err(
        r#"<robot name="x"><link name="a"/><link name="b"/>
           <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#,
    );
    assert!(e.contains("`wrist_3_link`") && e.contains("`tool0`"), "{e}");
    // And the full file still loads.
    let text = std::fs::read_to_string(ros_industrial("ur10e")).unwrap();
    let robot = parse_robot(&text, Path::new("x.urdf")).unwrap();
    assert!(ArmFrames::resolve(&robot, Path::new("x.urdf")).is_ok());
}
