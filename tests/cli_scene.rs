//! End-to-end: `carina scene check` on shipped and broken scenes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{carina, text};
use std::path::{Path, PathBuf};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

#[test]
fn all_shipped_scenes_check_ok() {
    let files: Vec<String> = (1..=5).map(|i| format!("scenes/model_{i}.toml")).collect();
    let args: Vec<&str> = ["scene", "check"]
        .into_iter()
        .chain(files.iter().map(String::as_str))
        .collect();
    let o = carina(&args);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert_eq!(t.lines().filter(|l| l.starts_with("ok ")).count(), 5, "{t}");
    assert!(t.contains("model_3") && t.contains("tumor 16.0 mm"), "{t}");
}

/// Writes a variant of model_1 next to the shipped scenes (so its relative URDF paths resolve).
fn variant(tag: &str, from: &str, to: &str) -> tempfile::TempPath {
    let text = std::fs::read_to_string(scene("model_1.toml")).unwrap();
    let changed = text.replace(from, to);
    assert_ne!(changed, text, "replacement `{from}` did not apply");
    let f = tempfile::Builder::new()
        .prefix(&format!(".test_{tag}_"))
        .suffix(".toml")
        .tempfile_in(scene(""))
        .unwrap();
    std::fs::write(f.path(), changed).unwrap();
    f.into_temp_path()
}

#[test]
fn bad_scenes_fail_naming_file_and_field() {
    let cases = [
        (
            "unknown",
            "seed = 1\n",
            "seed = 1\ncolour = \"red\"\n",
            "colour",
        ),
        ("type", "cuts = 6", "cuts = \"six\"", "planner.cuts"),
        (
            "range",
            "wall_thickness_m = 0.0016",
            "wall_thickness_m = -0.0016",
            "tissue.trachea.wall_thickness_m",
        ),
        (
            "urdf",
            "../urdf/ur5.urdf",
            "../urdf/no_such_arm.urdf",
            "robots.ur5.urdf",
        ),
        (
            "mode",
            "resolution = \"2x2\"",
            "resolution = \"8x8\"",
            "camera.resolution",
        ),
    ];
    for (tag, from, to, field) in cases {
        let path = variant(tag, from, to);
        let p = path.to_str().unwrap();
        let o = carina(&["scene", "check", "scenes/model_2.toml", p]);
        let t = text(&o);
        assert!(!o.status.success(), "{tag}: expected failure: {t}");
        assert!(t.contains(field), "{tag}: expected field `{field}` in: {t}");
        assert!(
            t.contains(path.file_name().unwrap().to_str().unwrap()),
            "{tag}: expected file name in: {t}"
        );
        assert!(
            t.contains("ok    model_2"),
            "{tag}: the good file is still reported: {t}"
        );
        assert!(!t.contains("panicked"), "{t}");
    }
}

/// A URDF of `depth` nested elements (issue #20: 100 000 used to overflow the stack).
fn deep_urdf(depth: usize) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"deep\">\n<link name=\"base_link\">{}{}</link>\n</robot>\n",
        "<visual>".repeat(depth),
        "</visual>".repeat(depth)
    )
}

/// A "billion laughs" URDF (nine levels of ten-fold entity expansion).
fn entity_bomb_urdf() -> String {
    let mut s =
        String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n  <!ENTITY e0 \"lol\">\n");
    for i in 1..10 {
        let refs = format!("&e{};", i - 1).repeat(10);
        s.push_str(&format!("  <!ENTITY e{i} \"{refs}\">\n"));
    }
    s.push_str("]>\n<robot name=\"&e9;\"><link name=\"base_link\"/></robot>\n");
    s
}

/// A model_1 variant whose UR5 URDF is `urdf` (written to a temporary folder).
fn scene_with_ur5_urdf(tag: &str, urdf: &str) -> (tempfile::TempDir, tempfile::TempPath) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(format!("{tag}.urdf"));
    std::fs::write(&file, urdf).unwrap();
    let scene = variant(tag, "../urdf/ur5.urdf", file.to_str().unwrap());
    (dir, scene)
}

/// Runs carina under `/usr/bin/time` when it exists; returns the output and the peak RSS (kB).
fn carina_measured(args: &[&str]) -> (std::process::Output, Option<u64>) {
    let time = Path::new("/usr/bin/time");
    if !time.is_file() {
        return (carina(args), None);
    }
    let o = std::process::Command::new(time)
        .arg("-f")
        .arg("MAXRSS_KB=%M")
        .arg(env!("CARGO_BIN_EXE_carina"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let rss = String::from_utf8_lossy(&o.stderr).lines().find_map(|l| {
        l.strip_prefix("MAXRSS_KB=")
            .and_then(|v| v.trim().parse().ok())
    });
    (o, rss)
}

fn assert_clean_failure(o: &std::process::Output, t: &str) {
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(o.status.signal(), None, "killed by a signal: {t}");
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(!t.contains("panicked") && !t.contains("overflow"), "{t}");
}

#[test]
fn hostile_urdfs_fail_scene_check_naming_the_file_field_and_limit() {
    for (tag, urdf, limit) in [
        ("deep", deep_urdf(100_000), "MAX_URDF_DEPTH"),
        ("bomb", entity_bomb_urdf(), "<!ENTITY"),
    ] {
        let (_dir, scene) = scene_with_ur5_urdf(tag, &urdf);
        let p = scene.to_str().unwrap();
        let start = std::time::Instant::now();
        let (o, rss_kb) = carina_measured(&["scene", "check", p]);
        let wall = start.elapsed();
        let t = text(&o);
        assert_clean_failure(&o, &t);
        let scene_name = scene.file_name().unwrap().to_str().unwrap();
        assert!(
            t.contains(scene_name)
                && t.contains("robots.ur5.urdf")
                && t.contains(&format!("{tag}.urdf"))
                && t.contains(limit),
            "{tag}: {t}"
        );
        // Generous on wall time (a debug binary on a shared machine); the library-level bound
        // (< 1 s CPU, < 50 MB heap) is measured in crates/carina-fuzz/tests/bounds.rs.
        assert!(wall.as_secs_f64() < 10.0, "{tag}: {wall:?}");
        if let Some(kb) = rss_kb {
            assert!(kb < 50 * 1024, "{tag}: peak RSS {kb} kB");
        }
    }
}

#[test]
fn a_trial_on_a_hostile_urdf_scene_ends_with_a_clear_error() {
    let (_dir, scene) = scene_with_ur5_urdf("deep_trial", &deep_urdf(100_000));
    let out = tempfile::tempdir().unwrap();
    let o = carina(&[
        "trial",
        scene.to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    let t = text(&o);
    assert_clean_failure(&o, &t);
    assert!(
        t.contains("deep_trial.urdf") && t.contains("MAX_URDF_DEPTH"),
        "the trial must fail on the URDF (is ONNX Runtime installed? `make venv`): {t}"
    );
}

#[test]
fn scene_check_loads_the_arms_and_the_model_as_a_trial_does() {
    // Home joints outside the URDF limits: only visible once the URDF is loaded.
    let path = variant("home", "home_q_rad = [-0.605780,", "home_q_rad = [-7.0,");
    let o = carina(&["scene", "check", path.to_str().unwrap()]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("robots.ur10e.home_q_rad[0]") && t.contains("limits"),
        "{t}"
    );
    // A URDF that parses but lacks the UR chain the cell needs.
    let path = variant("chain", "../urdf/ur5.urdf", "../urdf/gripper.urdf");
    let o = carina(&["scene", "check", path.to_str().unwrap()]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("robots.ur5.urdf") && t.contains("gripper.urdf"),
        "{t}"
    );
    // The perception model file is checked before ONNX Runtime would see it.
    let junk = tempfile::Builder::new().suffix(".onnx").tempfile().unwrap();
    std::fs::write(junk.path(), b"\x0a\xff\xff\xff\x0f not a model").unwrap();
    let o = carina(&[
        "scene",
        "check",
        "scenes/model_1.toml",
        "--model",
        junk.path().to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("perception model")
            && t.contains(junk.path().file_name().unwrap().to_str().unwrap()),
        "{t}"
    );
}

/// A copy of model_1 in a temporary `scenes/` beside a copy of the shipped `urdf/`, whose
/// gripper (read from `../urdf/gripper.urdf`, not named by the scene) is `gripper`.
fn cell_with_gripper(gripper: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let (scenes, urdf) = (dir.path().join("scenes"), dir.path().join("urdf"));
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::create_dir_all(&urdf).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf");
    for e in std::fs::read_dir(&shipped).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), urdf.join(e.file_name())).unwrap();
    }
    std::fs::write(urdf.join("gripper.urdf"), gripper).unwrap();
    let file = scenes.join("model_1.toml");
    std::fs::copy(scene("model_1.toml"), &file).unwrap();
    (dir, file)
}

#[test]
fn a_gripper_whose_jaws_hold_nothing_fails_scene_check_and_the_trial() {
    let shipped =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/gripper.urdf"))
            .unwrap();
    // Both jaws on the same side of the grip point: there is no gap between them to hold.
    let bad = shipped.replace("xyz=\"-0.03 -0.004 0.02\"", "xyz=\"-0.03 0.003 0.02\"");
    assert_ne!(bad, shipped);
    let (_dir, file) = cell_with_gripper(&bad);
    let f = file.to_str().unwrap();
    let o = carina(&["scene", "check", f]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("gripper.urdf") && t.contains("gripper_jaw_left") && t.contains("overlap"),
        "{t}"
    );
    let out = tempfile::tempdir().unwrap();
    let o = carina(&[
        "trial",
        f,
        "--perception",
        "truth",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("gripper.urdf") && t.contains("overlap"), "{t}");
    assert!(!t.contains("panicked"), "{t}");
}

#[test]
fn missing_scene_file_is_named() {
    let o = carina(&["scene", "check", "scenes/does_not_exist.toml"]);
    let t = text(&o);
    assert!(!o.status.success());
    assert!(
        t.contains("does_not_exist.toml") && t.contains("cannot read"),
        "{t}"
    );
}

#[test]
fn help_lists_subcommands() {
    let o = carina(&["--help"]);
    assert!(o.status.success());
    assert!(text(&o).contains("scene"));
}

#[test]
fn the_frames_of_each_arm_are_reported_and_a_description_without_them_is_refused() {
    let ros = "../crates/carina-kinematics/tests/data/ur10e_ros_industrial.urdf";
    let v = variant(
        "ros_frames",
        "\"../urdf/ur10e.urdf\"",
        &format!("\"{ros}\""),
    );
    let o = carina(&["scene", "check", v.to_str().unwrap()]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("frames of robots.ur10e: ROS-Industrial (base, tool0): base `base`, flange `tool0`, root `base_link`")
            && t.contains("frames of robots.ur5: Carina (base_link, wrist_3_link)"),
        "{t}"
    );
    // The same description without its `base` link: REP-103's base_link alone is refused.
    let dir = tempfile::tempdir().unwrap();
    let text_ros = std::fs::read_to_string(scene("").join(ros)).unwrap();
    let no_base = text_ros
        .replace("  <link name=\"base\"/>\n", "")
        .replace(
            "  <joint name=\"base_link-base_fixed_joint\" type=\"fixed\">\n    <parent link=\"base_link\"/>\n    <child link=\"base\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 3.141592653589793\"/>\n  </joint>\n",
            "",
        );
    assert!(
        !no_base.contains("<link name=\"base\"/>") && !no_base.contains("<child link=\"base\"/>"),
        "the base link was not removed"
    );
    let urdf = dir.path().join("ur10e_no_base.urdf");
    std::fs::write(&urdf, no_base).unwrap();
    let v = variant(
        "ros_no_base",
        "\"../urdf/ur10e.urdf\"",
        &format!("\"{}\"", urdf.display()),
    );
    let o = carina(&["scene", "check", v.to_str().unwrap()]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("robots.ur10e.urdf")
            && t.contains("ur10e_no_base.urdf")
            && t.contains("ambiguous robot frames")
            && t.contains("`base_link_inertia`"),
        "{t}"
    );
}

#[test]
fn scene_check_counts_collision_meshes_per_link_and_names_a_missing_search_dir() {
    let data = "../crates/carina-kinematics/tests/data";
    let from = "[robots.ur10e]\nurdf = \"../urdf/ur10e.urdf\"";
    let v = variant(
        "meshes",
        from,
        &format!(
            "[robots]\nmesh_search_path = [\"{data}/meshes\"]\n\n[robots.ur10e]\nurdf = \"{data}/ur10e_meshes.urdf\""
        ),
    );
    let o = carina(&["scene", "check", v.to_str().unwrap()]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("collision of robots.ur10e: base_link_inertia 1 mesh, shoulder_link 1 mesh, upper_arm_link 3 meshes,")
            && t.contains("collision of robots.ur5: base_link 1 primitive,"),
        "{t}"
    );
    let v = variant(
        "meshes_gone",
        from,
        &format!(
            "[robots]\nmesh_search_path = [\"{data}/no_such_dir\"]\n\n[robots.ur10e]\nurdf = \"{data}/ur10e_meshes.urdf\""
        ),
    );
    let o = carina(&["scene", "check", v.to_str().unwrap()]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("robots.mesh_search_path[0]") && t.contains("no_such_dir"),
        "{t}"
    );
}
