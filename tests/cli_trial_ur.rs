//! End-to-end: `carina trial --backend ur --config cell.toml` runs the same workflow on the UR
//! backend — RTDE, the uploaded URScript control program, the dashboard, the host-side guards —
//! against two loopback fake controllers (UR10e and UR5), with the camera fed by captures the
//! synthetic camera wrote, and a "person" answering the terminal prompts on stdin.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_kinematics::ArmModel;
use carina_ur::fake::{FakeConfig, FakeController};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;

/// model_1's bases and homes (the captures are rendered from model_1).
const UR10E_HOME: [f64; 6] = [
    -0.605780, -2.343443, 2.126341, 1.192082, 1.598293, -0.525374,
];
/// model_1's UR5 home, as written in the scene (−1.5708 is the scene's rounded −π/2).
#[allow(clippy::approx_constant)]
const UR5_HOME: [f64; 6] = [-2.8200, -1.3644, 0.5940, -0.8004, -1.5708, 1.8924];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fake controller for the arm `kin` (its URDF's kinematics and joint speed limits).
fn fake(kin: ArmModel, home: [f64; 6]) -> FakeController {
    FakeController::start(FakeConfig::for_arm(Arc::new(kin), home).unwrap()).unwrap()
}

fn q(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn cell_toml(
    dir: &Path,
    prep: &Path,
    ur10e: &FakeController,
    ur5: &FakeController,
    cuts: u32,
) -> String {
    let r = root();
    let u = r.join("urdf");
    // Each trigger copies the prepared capture in under a new stem, as a camera SDK's export
    // would: no pose file (the pose comes from the UR5's joints and the hand-eye calibration),
    // the intrinsics last.
    let copy = format!(
        "n=$(ls {{dir}} | grep -c intrinsics.json); for f in {p}/model_1.* {p}/model_1_*; do case \"$f\" in *.pose.json|*.intrinsics.json) continue;; esac; cp \"$f\" \"{{dir}}/cap_$n${{f#{p}/model_1}}\"; done; cp {p}/model_1.intrinsics.json \"{{dir}}/cap_$n.intrinsics.json\"",
        p = prep.display()
    );
    let (xyz, rpy) = hand_eye();
    format!(
        r#"
[robots.ur10e]
host = "127.0.0.1"
rtde_port = {r10}
dashboard_port = {d10}
script_port = {s10}
primary_port = {p10}
base = {{ xyz_m = [-0.55, 0.0, 0.0], rpy_rad = [0.0, 0.0, 3.14159265358979] }}
home_q_rad = [{h10}]

[robots.ur5]
host = "127.0.0.1"
rtde_port = {r5}
dashboard_port = {d5}
script_port = {s5}
primary_port = {p5}
base = {{ xyz_m = [0.45, 0.25, 0.0], rpy_rad = [0.0, 0.0, 3.14159265] }}
home_q_rad = [{h5}]

[safety]
watchdog_ms = 250
state_timeout_ms = 250
max_joint_speed_rad_per_s = 0.6
max_tool_speed_m_per_s = 0.3
max_cut_speed_m_per_s = 0.021
workspace_min_m = [-1.2, -1.2, -0.05]
workspace_max_m = [1.2, 1.2, 1.5]

# Ten times the paper's cut speed, and ridges up to the kerf radius: a cycle's passes over
# model_1's tumor take seconds, not minutes, on the fake controllers' real-time clock.
[cautery]
power_w = 24.0
speed_m_per_s = 0.02

[outputs]
cautery = {{ kind = "standard", index = 0 }}

[gripper]
mode = "manual"
max_retraction_m = 0.03

[camera]
dir = "{cap}"
command = ["sh", "-c", {copy:?}]
timeout_s = 20.0
ur5_flange_from_camera = {{ xyz_m = [{xyz}], rpy_rad = [{rpy}] }}

[planner]
cuts = {cuts}
offset_m = 0.001
pitch_rad = 0.4939
surface_model = "poly55"
tension_per_cut_m = 0.003
scallop_height_m = 0.0005
# The camera here replays one capture of the tissue with the tool at home: no tool to check.
tool_check = "off"

[procedure]
tissue_pose = {{ xyz_m = [0.0, 0.0, 0.0] }}
ur10e_urdf = "{u10}"
tool_urdf = "{tool}"
ur5_urdf = "{u5}"
"#,
        r10 = ur10e.rtde_addr().port(),
        d10 = ur10e.dashboard_addr().port(),
        s10 = ur10e.script_addr().port(),
        p10 = ur10e.primary_addr().port(),
        r5 = ur5.rtde_addr().port(),
        d5 = ur5.dashboard_addr().port(),
        s5 = ur5.script_addr().port(),
        p5 = ur5.primary_addr().port(),
        h10 = q(&UR10E_HOME),
        h5 = q(&UR5_HOME),
        cap = dir.join("captures").display(),
        u10 = u.join("ur10e.urdf").display(),
        tool = u.join("cautery_tool.urdf").display(),
        u5 = u.join("ur5.urdf").display(),
        xyz = q(&xyz),
        rpy = q(&rpy),
    )
}

/// model_1's hand-eye calibration (`ur5_flange_from_camera`), as the simulated cell has it.
fn hand_eye() -> ([f64; 3], [f64; 3]) {
    let scene = carina_core::scene::Scene::load(root().join("scenes/model_1.toml")).unwrap();
    let p = carina_sim::SimBackend::from_scene(&scene)
        .unwrap()
        .calibration()
        .ur5_flange_from_camera;
    let (r, pi, y) = p.rotation.euler_angles();
    let t = p.translation.vector;
    ([t.x, t.y, t.z], [r, pi, y])
}

/// A UR cell of two fake controllers at model_1's homes, its camera fed by the synthetic
/// camera's capture of model_1, planned for `cuts` cuts.
struct Cell {
    dir: tempfile::TempDir,
    prep: PathBuf,
    ur10e: FakeController,
    /// Kept alive for the trial (dropping it stops the controller).
    _ur5: FakeController,
    cfg: PathBuf,
}

fn cell(cuts: u32) -> Cell {
    let dir = tempfile::tempdir().unwrap();
    let prep = dir.path().join("prep");
    // The synthetic camera's capture of model_1 at home stands in for the Zivid export.
    let o = Command::new(env!("CARGO_BIN_EXE_carina"))
        .args(["capture", "scenes/model_1.toml", "--out"])
        .arg(&prep)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::create_dir_all(dir.path().join("captures")).unwrap();

    let u = root().join("urdf");
    let k10 = ArmModel::ur10e_from_urdf(u.join("ur10e.urdf"), Some(&u.join("cautery_tool.urdf")))
        .unwrap();
    let k5 = ArmModel::ur5_from_urdf(u.join("ur5.urdf"), None).unwrap();
    let ur10e = fake(k10, UR10E_HOME);
    let ur5 = fake(k5, UR5_HOME);
    let cfg = dir.path().join("cell.toml");
    std::fs::write(&cfg, cell_toml(dir.path(), &prep, &ur10e, &ur5, cuts)).unwrap();
    Cell {
        dir,
        prep,
        ur10e,
        _ur5: ur5,
        cfg,
    }
}

/// `carina trial --backend ur` on the cell, writing into `out`, all pipes open.
fn spawn_trial(c: &Cell, out: &Path) -> std::process::Child {
    common::ur_trial(&c.cfg, out).spawn().unwrap()
}

#[test]
fn one_cycle_on_the_ur_backend_with_a_person_at_the_terminal() {
    let c = cell(1);
    let (dir, prep, ur10e) = (&c.dir, &c.prep, &c.ur10e);
    let out = dir.path().join("out");
    let mut child = spawn_trial(&c, &out);
    // Accept the segmentation, approve the cut, confirm the gripper pull.
    child.stdin.take().unwrap().write_all(b"a\ny\n\n").unwrap();
    let o = child.wait_with_output().unwrap();
    let t = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{t}");
    assert!(t.contains("accept [a], draw boxes [d], reject [r]"), "{t}");
    assert!(t.contains("approve the cut [y]"), "{t}");
    assert!(
        t.contains("[gripper] Pull the tissue back by 3.0 mm"),
        "{t}"
    );

    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["backend"], "ur");
    assert_eq!(s["workflow"]["completed"], true, "{s}");
    assert_eq!(s["workflow"]["cuts"], 1, "{s}");
    // The controller ran the cut and came home with the cautery output off.
    let q_end = ur10e.q();
    assert!(
        q_end
            .iter()
            .zip(UR10E_HOME)
            .all(|(a, b)| (a - b).abs() < 1e-3),
        "{q_end:?}"
    );
    assert_eq!(ur10e.digital_outputs() & 1, 0, "cautery output off");
    // The run was recorded for the rerun viewer too (read back in tests/cli_recording.rs).
    let rrd = std::fs::metadata(out.join("recording.rrd")).expect("recording.rrd");
    assert!(rrd.len() > 10_000, "{} bytes", rrd.len());
    // The robots are drawn from the URDFs the cell file names, at each workflow event from
    // the controllers' joint states; the cell names no camera mount or gripper.
    let wall_s = s["wall_time_s"].as_f64().unwrap();
    let expect: Vec<String> = [
        "world/robots/ur10e/wrist_3_link/shape_0=2",
        "world/robots/cautery_tool/tcp/shape_0=2",
        "world/robots/ur10e/wrist_3_link>=3",
        "world/robots/cautery_tool/tcp>=3",
        "world/robots/ur5/base_link>=1",
        "world/robots/gripper/gripper_carriage=0",
        "world/tool_check/camera/image/color=0",
    ]
    .map(String::from)
    .to_vec();
    let (ok, vout) = common::verify_rrd(&out.join("recording.rrd"), wall_s + 1.0, &expect);
    assert!(ok, "verify_rrd.py failed:\n{vout}");
    let cut_s = s["workflow"]["stage_clock_s"]["resect"].as_f64().unwrap();
    let len_mm = std::fs::read_to_string(out.join("cycles.csv"))
        .unwrap()
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(3)
        .unwrap()
        .parse::<f64>()
        .unwrap();
    // The cut ran at its speed along the whole path (all passes and the steps between).
    assert!(cut_s > 0.9 * len_mm / 20.0, "{cut_s} s for {len_mm} mm");
    // The capture the workflow used was kept, with the pose measured from the UR5's joints and
    // the hand-eye calibration: the same as the synthetic camera's own (estimated) pose.
    let pose = |p: &Path| {
        let j: carina_core::io::capture::PoseJson =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        j.to_pose(p).unwrap()
    };
    // The prepared capture was rendered on the sim's nominal UR5; the fake UR5 carries its own
    // calibration, which the host read and used: the camera sits where the calibrated arm
    // puts it, `prep · hand_eye⁻¹ · nominal(q)⁻¹ · calibrated(q) · hand_eye`.
    let (xyz, rpy) = hand_eye();
    let flange_from_camera = carina_core::pose::pose_from_xyz_rpy(xyz, rpy);
    let u = root().join("urdf");
    let nominal = ArmModel::ur5_from_urdf(u.join("ur5.urdf"), None).unwrap();
    let table = carina_kinematics::DhTable::nominal(&nominal.dh())
        .plus(&carina_ur::fake::FAKE_CALIBRATION_DELTAS);
    let calibrated = nominal.with_dh_calibration(&table, [0; 6]).unwrap();
    let nominal_from_calibrated =
        nominal.fk_flange(&UR5_HOME).inverse() * calibrated.fk_flange(&UR5_HOME);
    let expected = pose(&prep.join("model_1.pose.json"))
        * flange_from_camera.inverse()
        * nominal_from_calibrated
        * flange_from_camera;
    let (dt, dr) =
        carina_core::pose::pose_distance(&pose(&out.join("cycle_0_0.pose.json")), &expected);
    assert!(
        dt < 1e-5 && dr < 1e-5,
        "measured camera pose off by {dt} m, {dr} rad"
    );
}

#[test]
fn sigint_during_the_second_cut_on_the_ur_backend_stops_safely() {
    let c = cell(2);
    let out = c.dir.path().join("out");
    let mut child = spawn_trial(&c, &out);
    // Both cycles' answers: accept, approve, confirm the pull; stdin stays open.
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(b"a\ny\n\na\ny\n\n").unwrap();
    let stdout = child.stdout.take().unwrap();
    let drain = std::thread::spawn(move || std::io::read_to_string(stdout).unwrap());
    let mut log = String::new();
    let mut sent = false;
    for line in BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        log.push_str(&line);
        log.push('\n');
        if !sent && line.contains("cycle 2/2: resect") {
            // Let the cut start moving before the signal.
            std::thread::sleep(std::time::Duration::from_millis(300));
            let k = Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status()
                .unwrap();
            assert!(k.success());
            sent = true;
        }
    }
    let status = child.wait().unwrap();
    drop(stdin);
    let log = format!("{}{log}", drain.join().unwrap());
    assert!(sent, "the trial never reached cycle 2's cut: {log}");
    assert!(
        !status.success(),
        "an interrupted trial is not a success: {log}"
    );

    // The controller: cautery output off, the arm still.
    assert_eq!(
        c.ur10e.digital_outputs() & 1,
        0,
        "cautery output off: {log}"
    );
    let q0 = c.ur10e.q();
    std::thread::sleep(std::time::Duration::from_millis(200));
    let q1 = c.ur10e.q();
    assert!(
        q0.iter().zip(q1).all(|(a, b)| (a - b).abs() < 1e-9),
        "the UR10e still moves: {q0:?} -> {q1:?}"
    );
    // The record: the completed cycle, and the run marked interrupted in cycle 1.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["workflow"]["ended"]["kind"], "interrupted", "{s}");
    assert_eq!(s["workflow"]["ended"]["cycle"], 1, "{s}");
    assert_eq!(s["workflow"]["cuts"], 1, "{s}");
    let csv = std::fs::read_to_string(out.join("cycles.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows[0].starts_with("0,true,"), "{csv}");
    assert!(rows.len() <= 2, "{csv}");
}

#[test]
fn the_ur_trial_refuses_without_a_procedure_or_with_the_auto_supervisor() {
    let dir = tempfile::tempdir().unwrap();
    let example =
        std::fs::read_to_string(root().join("crates/carina-ur/examples/cell.example.toml"))
            .unwrap();
    let no_proc = &example[..example.find("[procedure]").unwrap()];
    let cfg = dir.path().join("cell.toml");
    std::fs::create_dir_all(dir.path().join("captures")).unwrap();
    std::fs::write(&cfg, no_proc).unwrap();
    let run = |extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_carina"))
            .args(["trial", "--backend", "ur", "--config"])
            .arg(&cfg)
            .args(extra)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let e = run(&[]);
    assert!(e.contains("no [procedure] section"), "{e}");
    std::fs::write(&cfg, &example).unwrap();
    let e = run(&["--supervisor", "auto"]);
    assert!(e.contains("refused on the UR backend"), "{e}");
}

#[test]
fn the_ur_trial_refuses_an_arm_whose_calibration_is_ignored() {
    let c = cell(1);
    // The fakes carry calibrations of their own; the host is told to use the nominal table.
    let text = std::fs::read_to_string(&c.cfg).unwrap().replacen(
        "[robots.ur10e]\n",
        "[robots.ur10e]\ncalibration = \"nominal\"\n",
        1,
    );
    std::fs::write(&c.cfg, text).unwrap();
    let q0 = c.ur10e.q();
    let o = Command::new(env!("CARGO_BIN_EXE_carina"))
        .args(["trial", "--backend", "ur", "--config"])
        .arg(&c.cfg)
        .arg("--out")
        .arg(c.dir.path().join("out"))
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{e}");
    assert!(
        e.contains("ur10e") && e.contains("actual_TCP_pose") && e.contains("nominal"),
        "{e}"
    );
    // Refused before anything was sent: no program, no motion.
    c.ur10e
        .with_model(|m| assert!(m.loaded.is_none(), "a program was sent"));
    assert_eq!(c.ur10e.q(), q0);
}
