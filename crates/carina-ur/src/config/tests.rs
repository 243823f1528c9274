use super::*;
use carina_core::scene::Scene;

const EXAMPLE: &str = include_str!("../../examples/cell.example.toml");

fn parse(text: &str) -> Result<CellConfig> {
    CellConfig::parse(text, Path::new("cell.toml"))
}

fn error(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn example_parses() {
    let c = parse(EXAMPLE).unwrap();
    assert_eq!(c.robots.ur10e.rtde_port, 30004);
    assert!(c.robots.ur10e.host.is_loopback());
    assert!(c.robots.ur5.host.is_loopback());
    assert!(c.safety.max_cut_speed_m_per_s <= 0.0021);
    assert_eq!(c.outputs.cautery.index, 0);
    assert_eq!(c.supervisor.policy, SupervisorPolicy::Interactive);
    assert_eq!(c.planner.cuts, 6);
    assert_eq!(c.planner.tension_per_cut_m, 0.003);
    // The kerf model left out: the scene's defaults.
    let d = CauteryConfig::default();
    assert_eq!(c.cautery.electrode_radius_m, d.electrode_radius_m);
    assert_eq!(c.cautery.efficiency, d.efficiency);
    let p = c.procedure.expect("the example has a procedure");
    assert_eq!(p.grip_x_m, Some(0.011));
}

#[test]
fn a_scenes_shared_tables_mean_the_same_in_a_cell() {
    let scene_text = std::fs::read_to_string(carina_core::fixtures::scene_path("model_1")).unwrap();
    let scene = Scene::parse_str(&scene_text, Path::new("model_1.toml")).unwrap();
    let c = parse(EXAMPLE).unwrap();
    assert_eq!(c.cautery, scene.cautery);
    assert_eq!(c.planner, scene.planner);
    let mut s = scene.supervisor;
    s.policy = SupervisorPolicy::Interactive;
    assert_eq!(c.supervisor, s);
}

#[test]
fn left_out_planner_and_supervisor_take_the_defaults_with_a_person_supervising() {
    let start = EXAMPLE.find("[planner]").unwrap();
    let end = EXAMPLE.find("# The procedure's cell facts").unwrap();
    let text = format!("{}{}", &EXAMPLE[..start], &EXAMPLE[end..]);
    let c = parse(&text).unwrap();
    assert_eq!(c.planner, PlannerConfig::default());
    assert_eq!(c.supervisor, interactive_supervisor());
}

#[test]
fn unknown_field_is_named() {
    let e = error(&EXAMPLE.replace("watchdog_ms", "watchdog_msec"));
    assert!(e.contains("cell.toml") && e.contains("safety"), "{e}");
    assert!(e.contains("watchdog_msec"), "{e}");
}

#[test]
fn the_old_places_of_moved_fields_are_refused_by_name() {
    // The output keying the generator is in [outputs] now.
    let e = error(&EXAMPLE.replace(
        "[cautery]\n",
        "[cautery]\noutput = { kind = \"standard\", index = 0 }\n",
    ));
    assert!(e.contains("cautery") && e.contains("output"), "{e}");
    // The cut speed is cautery.speed_m_per_s, the tension planner.tension_per_cut_m.
    for old in [
        "speed_m_per_s = 0.002",
        "tension_per_cut_m = 0.003",
        "planner = { cuts = 6 }",
    ] {
        let e = error(&EXAMPLE.replace("[procedure]\n", &format!("[procedure]\n{old}\n")));
        assert!(e.contains("procedure"), "{old}: {e}");
    }
}

#[test]
fn hardware_needs_a_person_supervising() {
    let e = error(&EXAMPLE.replace("policy = \"interactive\"", "policy = \"auto\""));
    assert!(e.contains("field `supervisor.policy`"), "{e}");
    // A [supervisor] table without a policy is a scene's default, `auto`: refused too.
    let e = error(&EXAMPLE.replace("policy = \"interactive\"\n", ""));
    assert!(e.contains("field `supervisor.policy`"), "{e}");
}

#[test]
fn bad_values_are_named() {
    let cases = [
        ("power_w = 24.0", "power_w = -1.0", "cautery.power_w"),
        // The panel power: off is not a setting.
        ("power_w = 24.0", "power_w = 0.0", "cautery.power_w"),
        // Faster than the cut speed cap.
        (
            "\nspeed_m_per_s = 0.002\n",
            "\nspeed_m_per_s = 0.01\n",
            "cautery.speed_m_per_s",
        ),
        (
            "tension_per_cut_m = 0.003",
            "tension_per_cut_m = -0.001",
            "planner.tension_per_cut_m",
        ),
        (
            "tension_per_cut_m = 0.003",
            "tension_per_cut_m = nan",
            "planner.tension_per_cut_m",
        ),
        ("offset_m = 0.001", "offset_m = -0.001", "planner.offset_m"),
        ("cuts = 6", "cuts = 0", "planner.cuts"),
        (
            "detection_score_threshold = 0.70",
            "detection_score_threshold = 1.5",
            "supervisor.detection_score_threshold",
        ),
        (
            "cautery = { kind = \"standard\", index = 0 }",
            "cautery = { kind = \"standard\", index = 9 }",
            "outputs.cautery.index",
        ),
        ("grip_x_m = 0.011", "grip_x_m = inf", "procedure.grip_x_m"),
        (
            "grip_x_m = 0.011",
            "grip_x_m = 0.011\ngripper_urdf = \"../../../urdf/gripper.urdf\"",
            "procedure.gripper_pose",
        ),
        (
            "grip_x_m = 0.011",
            "grip_x_m = 0.011\ngripper_pose = { xyz_m = [0.04, 0.0, 0.0] }",
            "procedure.gripper_urdf",
        ),
        (
            "mode = \"manual\"\nmax_retraction_m = 0.03",
            "mode = \"command\"\ncommand = [\"stage\", \"--to\"]\nmax_retraction_m = 0.03\ntimeout_s = 5.0",
            "gripper.command",
        ),
        (
            "mode = \"manual\"\nmax_retraction_m = 0.03",
            "mode = \"command\"\ncommand = []\nmax_retraction_m = 0.03\ntimeout_s = 5.0",
            "gripper.command",
        ),
        (
            "mode = \"manual\"\nmax_retraction_m = 0.03",
            "mode = \"command\"\ncommand = [\"stage\", \"{retraction_m}\"]\nmax_retraction_m = 0.03\ntimeout_s = 0.0",
            "gripper.timeout_s",
        ),
    ];
    for (from, to, field) in cases {
        let text = EXAMPLE.replace(from, to);
        assert_ne!(text, EXAMPLE, "replacement {from} did not apply");
        let e = error(&text);
        assert!(e.contains(&format!("field `{field}`")), "{to}: {e}");
        assert!(e.starts_with("cell.toml: "), "{e}");
    }
}

#[test]
fn a_command_gripper_parses() {
    let text = EXAMPLE.replace(
        "mode = \"manual\"\nmax_retraction_m = 0.03",
        "mode = \"command\"\ncommand = [\"stage\", \"--to\", \"{retraction_m}\"]\nmax_retraction_m = 0.03\ntimeout_s = 5.0",
    );
    let c = parse(&text).unwrap();
    assert_eq!(
        c.gripper,
        GripperConfig::Command {
            command: vec!["stage".into(), "--to".into(), "{retraction_m}".into()],
            max_retraction_m: 0.03,
            timeout_s: 5.0
        }
    );
}
