use super::*;
use std::io::Write;

fn shipped(name: &str) -> PathBuf {
    crate::fixtures::workspace_root().join("scenes").join(name)
}

fn write_temp(text: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
    f.write_all(text.as_bytes()).unwrap();
    f
}

fn model_1_text() -> String {
    std::fs::read_to_string(shipped("model_1.toml")).unwrap()
}

#[test]
fn all_shipped_scenes_load() {
    for i in 1..=5 {
        let s = Scene::load(shipped(&format!("model_{i}.toml"))).unwrap();
        assert_eq!(s.name, format!("model_{i}"));
        assert!(s.summary().starts_with(&s.name));
        assert!(s.resolve(&s.robots.ur10e.urdf).ends_with("ur10e.urdf"));
    }
}

#[test]
fn unknown_field_names_file_and_field() {
    let text = model_1_text().replace("[cautery]\n", "[cautery]\nvoltage_v = 3.0\n");
    let f = write_temp(&text);
    let err = Scene::load(f.path()).unwrap_err().to_string();
    assert!(err.contains(&f.path().display().to_string()), "{err}");
    assert!(
        err.contains("cautery") && err.contains("voltage_v"),
        "{err}"
    );
}

#[test]
fn wrong_type_names_the_field() {
    let text = model_1_text().replace("power_w = 24.0", "power_w = \"hot\"");
    let f = write_temp(&text);
    let err = Scene::load(f.path()).unwrap_err().to_string();
    assert!(err.contains("cautery.power_w"), "{err}");
}

#[test]
fn missing_file_names_the_path() {
    let err = Scene::load("/nonexistent/scene.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/scene.toml"), "{err}");
}

#[test]
fn toml_syntax_error_is_reported() {
    let f = write_temp("name = \"x\nseed = 1");
    let err = Scene::load(f.path()).unwrap_err().to_string();
    assert!(err.contains("toml syntax"), "{err}");
}

#[test]
fn impossible_dimensions_name_the_field() {
    let cases = [
        (
            "voxel_size_m = 0.00025",
            "voxel_size_m = 0.0",
            "tissue.voxel_size_m",
        ),
        (
            "thickness_m = 0.012",
            "thickness_m = -0.012",
            "tissue.base.thickness_m",
        ),
        (
            "diameter_m = 0.020",
            "diameter_m = 0.090",
            "tissue.tumor.diameter_m",
        ),
        ("power_w = 24.0", "power_w = -1.0", "cautery.power_w"),
        ("cuts = 6", "cuts = 0", "planner.cuts"),
        // A path below the fitted surface would cut into the wall (issue #13).
        ("offset_m = 0.001", "offset_m = -0.001", "planner.offset_m"),
        (
            "offset_m = 0.001",
            "offset_m = 0.001\nscallop_height_m = 0.0",
            "planner.scallop_height_m",
        ),
        (
            "offset_m = 0.001",
            "offset_m = 0.001\ntension_per_cut_m = -0.003",
            "planner.tension_per_cut_m",
        ),
        (
            "offset_m = 0.001",
            "offset_m = 0.001\ntension_per_cut_m = inf",
            "planner.tension_per_cut_m",
        ),
        (
            "offset_m = 0.001",
            "offset_m = 0.001\ntension_force_n = -1.0",
            "planner.tension_force_n",
        ),
        (
            "voxel_size_m = 0.00025",
            "voxel_size_m = 0.00025\ntensile_strength_pa = 0.0",
            "tissue.tensile_strength_pa",
        ),
        (
            "surface_model = \"poly55\"",
            "surface_model = \"spline\"",
            "planner.surface_model",
        ),
        (
            "surface_model = \"poly55\"",
            "surface_model = \"poly55\"\ntool_check = \"sometimes\"",
            "tool_check",
        ),
        (
            "detection_score_threshold = 0.70",
            "detection_score_threshold = 0.70\ntool_offset_limit_m = 0.0",
            "supervisor.tool_offset_limit_m",
        ),
        (
            "detection_score_threshold = 0.70",
            "detection_score_threshold = 0.70\ntool_offset_limit_m = 0.5",
            "supervisor.tool_offset_limit_m",
        ),
    ];
    for (from, to, field) in cases {
        let text = model_1_text().replace(from, to);
        assert_ne!(text, model_1_text(), "replacement {from} did not apply");
        let f = write_temp(&text);
        let err = Scene::load(f.path()).unwrap_err().to_string();
        assert!(err.contains(field), "expected {field} in: {err}");
    }
}

#[test]
fn defaults_fill_optional_tables() {
    let text: String = model_1_text().split("[camera]").next().unwrap().to_string()
        + "[tissue]\npose = { xyz_m = [0.0, 0.0, 0.0] }\nbase = { length_m = 0.075, width_m = 0.05, thickness_m = 0.01 }\n\
           trachea = { length_m = 0.07, inner_radius_m = 0.01, wall_thickness_m = 0.002, hole_radius_m = 0.006 }\n\
           tumor = { diameter_m = 0.02, height_m = 0.008 }\n";
    let s = Scene::parse_str(&text, Path::new("x.toml")).unwrap();
    s.validate().unwrap();
    assert_eq!(s.cautery.power_w, 24.0);
    assert_eq!(s.planner.cuts, 6);
    assert_eq!(s.planner.tension_per_cut_m, 0.003);
    assert_eq!(s.planner.tension_force_n, 1.0);
    assert_eq!(
        s.planner.tool_check,
        crate::scene::ToolCheckMode::FirstCycle
    );
    assert!(s.planner.tool_correction);
    assert_eq!(s.supervisor.tool_offset_limit_m, 0.002);
    assert_eq!(s.tissue.tensile_strength_pa, 0.25e6);
    assert!((s.planner.pitch_rad.to_degrees() - 28.3).abs() < 1e-9);
    assert_eq!(s.tissue.voxel_size_m, 0.00025);
    assert!(s.errors.hand_eye.is_zero());
    assert_eq!(s.sim.joints, crate::scene::JointModel::Kinematic);
}

#[test]
fn the_joint_model_is_read_and_a_bad_one_names_the_field() {
    let text = model_1_text() + "\n[sim]\njoints = \"dynamic\"\n";
    let s = Scene::parse_str(&text, Path::new("x.toml")).unwrap();
    assert_eq!(s.sim.joints, crate::scene::JointModel::Dynamic);
    let f = write_temp(&(model_1_text() + "\n[sim]\njoints = \"floppy\"\n"));
    let err = Scene::load(f.path()).unwrap_err().to_string();
    assert!(
        err.contains("sim.joints") && err.contains("floppy"),
        "{err}"
    );
}
