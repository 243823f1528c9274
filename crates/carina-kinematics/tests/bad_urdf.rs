//! Bad URDF input: each error names the file and the offending element.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_kinematics::{KinematicsError, UrIk, load_chain, load_fixed_transform};
use std::io::Write;

const LINKS: &str = r#"<link name="base"/><link name="l1"/><link name="l2"/>"#;

fn joint(name: &str, ty: &str, parent: &str, child: &str, limit: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{ty}"><parent link="{parent}"/><child link="{child}"/>
           <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>{limit}</joint>"#
    )
}

const LIM: &str = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

fn file(body: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".urdf").tempfile().unwrap();
    write!(f, r#"<?xml version="1.0"?><robot name="t">{body}</robot>"#).unwrap();
    f
}

fn err_text(body: &str, base: &str, tip: &str) -> (String, String) {
    let f = file(body);
    let e = load_chain(f.path(), base, tip).unwrap_err();
    (e.to_string(), f.path().display().to_string())
}

fn assert_names(msg: &str, path: &str, element: &str) {
    assert!(
        msg.contains(path),
        "error does not name the file {path}: {msg}"
    );
    assert!(
        msg.contains(element),
        "error does not name `{element}`: {msg}"
    );
}

#[test]
fn good_chain_loads() {
    let body = format!(
        "{LINKS}{}{}",
        joint("j1", "revolute", "base", "l1", LIM),
        joint("j2", "fixed", "l1", "l2", "")
    );
    let f = file(&body);
    let c = load_chain(f.path(), "base", "l2").unwrap();
    assert_eq!(c.dof(), 1);
    assert_eq!(c.elements.len(), 2);
    // Not a UR arm: the IK constructor says so, naming the source.
    let e = UrIk::from_chain(&c).unwrap_err().to_string();
    assert!(
        e.contains("not a UR DH chain") && e.contains(&f.path().display().to_string()),
        "{e}"
    );
}

#[test]
fn missing_file_names_the_file() {
    let e = load_chain("/nonexistent/dir/robot.urdf", "a", "b").unwrap_err();
    assert!(matches!(e, KinematicsError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/dir/robot.urdf"), "{e}");
}

#[test]
fn bad_xml_names_file_and_element() {
    let f = file(
        r#"<link name="base"/><joint name="j1" type="revolute"><parent link="base"/></jointt>"#,
    );
    let e = load_chain(f.path(), "base", "l1").unwrap_err();
    assert!(matches!(e, KinematicsError::Xml { .. }), "{e:?}");
    assert_names(&e.to_string(), &f.path().display().to_string(), "joint");
    // Well-formed XML but a joint without <child>: the parser names the missing field.
    let f = file(
        r#"<link name="base"/><joint name="j1" type="revolute"><parent link="base"/></joint>"#,
    );
    let e = load_chain(f.path(), "base", "l1").unwrap_err().to_string();
    assert_names(&e, &f.path().display().to_string(), "child");
}

#[test]
fn missing_requested_link() {
    let body = format!("{LINKS}{}", joint("j1", "revolute", "base", "l1", LIM));
    let (msg, path) = err_text(&body, "base", "flange");
    assert_names(&msg, &path, "<link name=\"flange\">");
    assert!(msg.contains("requested tip link"), "{msg}");
}

#[test]
fn joint_with_missing_child_link() {
    let body = format!("{LINKS}{}", joint("j1", "revolute", "base", "ghost", LIM));
    let (msg, path) = err_text(&body, "base", "l1");
    assert_names(&msg, &path, "joint `j1` <child link=\"ghost\">");
}

#[test]
fn broken_chain_parent_missing() {
    let body = format!(
        "{LINKS}{}{}",
        joint("j1", "revolute", "base", "l1", LIM),
        joint("j2", "revolute", "nowhere", "l2", LIM)
    );
    let (msg, path) = err_text(&body, "base", "l2");
    assert_names(&msg, &path, "joint `j2` <parent link=\"nowhere\">");
    assert!(msg.contains("broken kinematic chain"), "{msg}");
}

#[test]
fn broken_chain_tip_not_below_base() {
    // l2 hangs off base, not off l1: l2 is not below l1.
    let body = format!(
        "{LINKS}{}{}",
        joint("j1", "revolute", "base", "l1", LIM),
        joint("j2", "revolute", "base", "l2", LIM)
    );
    let (msg, path) = err_text(&body, "l1", "l2");
    assert_names(&msg, &path, "<link name=\"base\">");
    assert!(msg.contains("not below base link `l1`"), "{msg}");
    // A link with no parent joint at all.
    let body = format!("{LINKS}{}", joint("j1", "revolute", "base", "l1", LIM));
    let (msg, path) = err_text(&body, "base", "l2");
    assert_names(&msg, &path, "<link name=\"l2\">");
}

#[test]
fn link_with_two_parents() {
    let body = format!(
        "{LINKS}{}{}",
        joint("j1", "revolute", "base", "l1", LIM),
        joint("j2", "revolute", "l2", "l1", LIM)
    );
    let (msg, path) = err_text(&body, "base", "l1");
    assert_names(&msg, &path, "joint `j2`");
    assert!(msg.contains("also the child of joint `j1`"), "{msg}");
}

#[test]
fn unsupported_joint_type() {
    let body = format!("{LINKS}{}", joint("j1", "floating", "base", "l1", ""));
    let (msg, path) = err_text(&body, "base", "l1");
    assert_names(&msg, &path, "joint `j1`");
    assert!(msg.contains("floating"), "{msg}");
}

#[test]
fn missing_and_inverted_limits() {
    let body = format!("{LINKS}{}", joint("j1", "revolute", "base", "l1", ""));
    let (msg, path) = err_text(&body, "base", "l1");
    assert_names(&msg, &path, "joint `j1` <limit>");
    let inverted = r#"<limit lower="1" upper="-1" effort="1" velocity="1"/>"#;
    let body = format!(
        "{LINKS}{}",
        joint("j1", "prismatic", "base", "l1", inverted)
    );
    let (msg, path) = err_text(&body, "base", "l1");
    assert_names(&msg, &path, "joint `j1` <limit>");
    assert!(msg.contains("inverted"), "{msg}");
    let no_vel = r#"<limit lower="-1" upper="1" effort="1" velocity="0"/>"#;
    let body = format!("{LINKS}{}", joint("j1", "revolute", "base", "l1", no_vel));
    let (msg, path) = err_text(&body, "base", "l1");
    assert_names(&msg, &path, "velocity");
}

#[test]
fn fixed_transform_rejects_moving_joints() {
    let body = format!("{LINKS}{}", joint("j1", "revolute", "base", "l1", LIM));
    let f = file(&body);
    let e = load_fixed_transform(f.path(), "base", "l1")
        .unwrap_err()
        .to_string();
    assert_names(&e, &f.path().display().to_string(), "joint `j1`");
    // Unrelated links: the chain error is reported.
    let body = format!(
        "{LINKS}{}{}",
        joint("j1", "fixed", "base", "l1", ""),
        joint("j2", "fixed", "base", "l2", "")
    );
    let f = file(&body);
    let e = load_fixed_transform(f.path(), "l1", "l2")
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &f.path().display().to_string(),
        "broken kinematic chain",
    );
}
