//! End-to-end: `carina robot fk|ik` round trip and bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::carina;
use std::process::Output;

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

#[test]
fn fk_then_ik_recovers_the_joints() {
    for arm in ["ur10e", "ur5"] {
        let q = ["0.3", "-1.2", "1.1", "-1.4", "-1.6", "0.2"];
        let mut args = vec!["robot", "fk", "--arm", arm];
        args.extend(q);
        let o = carina(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let pose: Vec<String> = stdout(&o).split_whitespace().map(str::to_string).collect();
        assert_eq!(pose.len(), 6);
        let mut ik = vec!["robot", "ik", "--arm", arm];
        ik.extend(pose.iter().map(String::as_str));
        ik.push("--near");
        ik.extend(q);
        let o = carina(&ik);
        let out = stdout(&o);
        assert!(
            o.status.success(),
            "{out}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let best = out
            .lines()
            .find(|l| l.starts_with('*') && l.contains("fk error"))
            .expect("a starred solution");
        let got: Vec<f64> = best[1..]
            .split_whitespace()
            .take(6)
            .map(|x| x.parse().unwrap())
            .collect();
        for (g, w) in got.iter().zip(q) {
            // fk prints 9 decimals, so the round trip is good to about 1e-8.
            assert!(
                (g - w.parse::<f64>().unwrap()).abs() < 1e-6,
                "{arm}: {got:?} vs {q:?}\n{out}"
            );
        }
    }
}

#[test]
fn unreachable_pose_is_an_error_not_a_panic() {
    let o = carina(&["robot", "ik", "--arm", "ur5", "5", "0", "0", "0", "0", "0"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("unreachable") || err.contains("no solution"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn wrong_joint_count_is_refused() {
    let o = carina(&["robot", "fk", "--arm", "ur10e", "0", "1"]);
    assert!(!o.status.success());
}

#[test]
fn joints_outside_limits_are_refused() {
    let o = carina(&[
        "robot", "fk", "--arm", "ur10e", "0", "0", "4.0", "0", "0", "0",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("elbow_joint"), "{err}");
}

/// The case: UR's ROS-layout UR10e (REP-103 `base_link`) answers in the controller's
/// frame, as the project's URDF does, and says which frames it used.
#[test]
fn a_ros_layout_urdf_answers_in_the_controllers_frame() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        root.join("crates/carina-kinematics/tests/data/ur10e_ros_industrial.urdf"),
        dir.path().join("ur10e.urdf"),
    )
    .unwrap();
    let q = ["0.3", "-1.2", "1.1", "-0.5", "1.4", "0.2"];
    let fk = |dir: &str| {
        let mut args = vec!["robot", "fk", "--flange", "--urdf-dir", dir];
        args.extend(q);
        let o = carina(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (stdout(&o), String::from_utf8_lossy(&o.stderr).to_string())
    };
    let (ros, said) = fk(dir.path().to_str().unwrap());
    let (own, _) = fk(root.join("urdf").to_str().unwrap());
    assert!(said.contains("ROS-Industrial (base, tool0)"), "{said}");
    let nums = |s: &str| -> Vec<f64> { s.split_whitespace().map(|v| v.parse().unwrap()).collect() };
    let (a, b) = (nums(&ros), nums(&own));
    assert!(
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9),
        "{ros} vs {own}"
    );
    assert!(
        (a[0] + 0.853).abs() < 5e-4 && (a[1] + 0.467).abs() < 5e-4,
        "{ros}"
    );
}
