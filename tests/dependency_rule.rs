//! The rule that keeps the twin honest: the workflow and everything it depends on never pull in
//! the simulator, the UR backend, rapier, the ground truth (the voxel tissue, the synthetic
//! camera), the trial runners or the recorder (docs/architecture.md, "Who may depend on whom").
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

/// Crates that must stay backend-free (those that exist in this workspace are checked).
const BACKEND_FREE: &[&str] = &[
    "carina-core",
    "carina-hal",
    "carina-kinematics",
    "carina-surface",
    "carina-perception",
    "carina-planner",
    "carina-workflow",
    // The browser console supervises either backend; it must not see the truth either.
    "carina-console",
];
/// parry3d is not here: it is geometry, not the physics engine, and the planner checks cuts
/// against the cell's URDF shapes with it on both backends.
const FORBIDDEN: &[&str] = &[
    "rapier3d",
    "rapier3d-urdf",
    "carina-sim",
    "carina-ur",
    "carina-tissue",
    "carina-camera",
    "carina-trial",
    "carina-viz",
];

fn cargo() -> Command {
    Command::new(env!("CARGO"))
}

fn workspace_members() -> Vec<String> {
    let out = cargo()
        .args(["metadata", "--no-deps", "--format-version", "1"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    v["packages"]
        .as_array()
        .expect("packages array")
        .iter()
        .filter_map(|p| p["name"].as_str().map(str::to_string))
        .collect()
}

fn dependency_names(package: &str) -> Vec<String> {
    let out = cargo()
        .args([
            "tree",
            "-p",
            package,
            "-e",
            "normal,build",
            "--prefix",
            "none",
            "--format",
            "{p}",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree -p {package} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

#[test]
fn workflow_side_crates_never_depend_on_backends() {
    let members = workspace_members();
    let checked: Vec<&str> = BACKEND_FREE
        .iter()
        .copied()
        .filter(|c| members.iter().any(|m| m == c))
        .collect();
    assert!(
        checked.contains(&"carina-hal") && checked.contains(&"carina-core"),
        "core crates missing: {members:?}"
    );
    for package in &checked {
        let deps = dependency_names(package);
        assert!(
            deps.iter().any(|d| d == package),
            "cargo tree output for {package} looks wrong: {deps:?}"
        );
        for bad in FORBIDDEN {
            assert!(
                !deps.iter().any(|d| d == bad),
                "{package} depends on {bad} (directly or transitively)"
            );
        }
    }
}

#[test]
fn the_recorder_sees_only_the_workflow_side() {
    // carina-viz records what the workflow and a backend hand it; it never reaches into one.
    let deps = dependency_names("carina-viz");
    assert!(deps.iter().any(|d| d == "carina-workflow"), "{deps:?}");
    for bad in FORBIDDEN.iter().filter(|b| **b != "carina-viz") {
        assert!(
            !deps.iter().any(|d| d == bad),
            "carina-viz depends on {bad} (directly or transitively)"
        );
    }
}

#[test]
fn the_check_itself_sees_backend_dependencies() {
    // The root package wires the simulator in; if the tree query could not see rapier and
    // carina-sim there, the rule test above would pass vacuously.
    let deps = dependency_names("carina");
    for needed in [
        "carina-sim",
        "rapier3d",
        "carina-ur",
        "carina-tissue",
        "carina-camera",
        "carina-trial",
        "carina-viz",
    ] {
        assert!(
            deps.iter().any(|d| d == needed),
            "{needed} not seen in the tree of `carina`: {deps:?}"
        );
    }
}
