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
