//! End-to-end: `carina trial` writes `recording.rrd` beside `summary.json`, which rerun-sdk of
//! the same version (the project's `.venv`) reads back with the entities of the run —
//! `crates/carina-viz/scripts/verify_rrd.py`, which also runs `rerun rrd verify` and checks the
//! timelines; `--no-record` writes none and changes nothing else; a recording that cannot be
//! written loses none of the other results.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{carina, text, verify_rrd as verify, verify_rrd_with as verify_with};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};

/// A truth-perception sim trial of model_1 (no ONNX Runtime needed) into `out`.
fn trial(out: &Path, cuts: u32, extra: &[&str]) -> std::process::Output {
    let cuts = cuts.to_string();
    let mut args = vec![
        "trial",
        "scenes/model_1.toml",
        "--perception",
        "truth",
        "--cuts",
        &cuts,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    carina(&args)
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_trial_is_recorded_beside_its_summary_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let o = trial(&a, 2, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&a);
    let w = &s["workflow"];
    assert_eq!(w["cuts"], 2, "{w}");
    let rrd = a.join("recording.rrd");
    let size = std::fs::metadata(&rrd).expect("recording.rrd").len();
    assert!(size < 50_000_000, "recording is {size} bytes");

    let images = w["images"].as_u64().unwrap();
    let cuts = w["cuts"].as_u64().unwrap();
    let interventions = w["supervisor_interventions"].as_u64().unwrap();
    let mut expect: Vec<String> = [
        // one row per capture taken
        ("world/camera/image/color", "=", images),
        ("world/camera/image/depth", "=", images),
        ("world/camera/image/truth", "=", images),
        // its pose and its pinhole
        ("world/camera", "=", 2 * images),
        ("world/camera/image/segmentation", ">=", cuts),
        ("world/camera/image/boxes", ">=", cuts),
        ("world/clouds/trachea", ">=", cuts),
        ("world/trachea/surface", ">=", cuts),
        ("world/trachea/paths/planned", ">=", cuts),
        ("world/trachea", "=", 1),
        // per cut made
        ("world/paths/executed", "=", cuts),
        ("metrics/surface_fit_rmse_mm", "=", cuts),
        ("metrics/energized_s", "=", cuts),
        ("metrics/images", "=", cuts),
        ("metrics/tumor_removed_pct", "=", cuts),
        // scored against the sim's labels, per segmentation
        ("metrics/tumor_mask_iou", ">=", cuts),
        ("metrics/trachea_mask_iou", ">=", cuts),
        ("metrics/gripper_retraction_mm", "=", cuts),
        // no self-supervision in the first cycle
        ("metrics/self_supervision_rmse_mm", "=", cuts - 1),
        // the tissue before the run and after each cut
        ("world/tissue/tumor", "=", cuts + 1),
        ("world/tissue/trachea", "=", cuts + 1),
        ("world/tissue/removed", "=", cuts + 1),
        // the tip over each cut (well over one sample per cut) and its power
        ("world/tool/tip", ">=", 10 * cuts),
        ("metrics/cautery_power_w", ">=", 10 * cuts),
        // imaging … tension (11 stages) every cycle, and the tool check before the first cut
        ("log/stages", ">=", 11 * cuts + 1),
        ("log/events", ">=", cuts),
        // the tool check before the first cut: its capture, its offset
        ("world/tool_check/camera/image/color", "=", 1),
        ("world/tool_check/seen_tip", "=", 2),
        ("metrics/tool_offset_mm", "=", 1),
        // the robots from their URDFs: shapes once (static transform + primitive) ...
        ("world/robots/ur10e/wrist_3_link/shape_0", "=", 2),
        ("world/robots/ur5/upper_arm_link/shape_2", "=", 2),
        ("world/robots/cautery_tool/tcp/shape_0", "=", 2),
        ("world/robots/camera_mount/camera_body/shape_0", "=", 2),
        ("world/robots/gripper/gripper_jaw_left/shape_0", "=", 2),
        // ... and the links as they move: the UR10e over every cut, the gripper's carriage at
        // each retraction; the UR5 images from where it stands and never moves, so its links
        // are logged once (a still link is not logged again)
        ("world/robots/ur10e/wrist_3_link", ">=", 30 * cuts),
        ("world/robots/cautery_tool/tcp", ">=", 30 * cuts),
        ("world/robots/ur5/wrist_3_link", "=", 1),
        ("world/robots/camera_mount/camera_body", "=", 1),
        ("world/robots/gripper/gripper_carriage", ">=", cuts),
    ]
    .iter()
    .map(|(e, op, n)| format!("{e}{op}{n}"))
    .collect();
    if interventions == 0 {
        // nothing re-imaged or re-planned: one of each per cut
        expect.push(format!("world/trachea/paths/planned={cuts}"));
        expect.push(format!("world/camera/image/segmentation={cuts}"));
        expect.push(format!("log/stages={}", 11 * cuts + 1));
    }
    let sim_time_s = s["sim_time_s"].as_f64().unwrap();
    // No link faster than the recorder's 30 Hz of sim time (and the first sample).
    let at_most = (30.0 * sim_time_s).floor() as u64 + 1;
    for link in [
        "world/robots/ur10e/wrist_3_link",
        "world/robots/cautery_tool/tcp",
    ] {
        expect.push(format!("{link}<={at_most}"));
    }
    let (ok, out) = verify(&rrd, sim_time_s, &expect);
    assert!(ok, "verify_rrd.py failed:\n{out}");
    assert!(out.contains("rrd verify: ok"), "{out}");
    // The recording follows the simulated clock: it reaches into the last cut.
    let latest: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("sim_time: up to "))
        .and_then(|l| l.trim_end_matches(" s").parse().ok())
        .unwrap_or_else(|| panic!("no sim_time line: {out}"));
    assert!(
        latest > 0.5 * sim_time_s && latest <= sim_time_s + 1e-6,
        "{latest} s of {sim_time_s} s"
    );
    // The verifier is not a rubber stamp.
    let (bad, out) = verify(
        &rrd,
        sim_time_s,
        &[format!("world/paths/executed={}", cuts + 1)],
    );
    assert!(!bad, "a wrong count passed:\n{out}");
    let (bad, out) = verify(&rrd, 0.5 * sim_time_s, &[]);
    assert!(!bad, "a recording past --max-sim-time passed:\n{out}");

    // Without the file but streamed live to a viewer (`rerun --save` stands in for it): no
    // file, the same run, and the viewer got the same rows.
    let b = dir.path().join("b");
    let live = dir.path().join("live.rrd");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .unwrap()
        .port();
    // Its own process group: the venv's `rerun` is a launcher with the real binary as a child.
    let mut viewer = Command::new(rerun_bin())
        .process_group(0)
        .args([
            "--port",
            &port.to_string(),
            "--save",
            live.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("rerun starts");
    let addr = format!("127.0.0.1:{port}");
    wait_for_port(&addr);
    let o = trial(&b, 2, &["--no-record", "--rerun-connect", &addr]);
    stop(&mut viewer);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!b.join("recording.rrd").exists());
    let sb = summary(&b);
    assert_eq!(s["outcome"], sb["outcome"], "recording changes nothing");
    assert_eq!(s["sim_time_s"], sb["sim_time_s"]);
    let (ok, out) = verify_with(&live, sim_time_s, &["--streamed"], &expect);
    assert!(ok, "the live stream differs from the file:\n{out}");
}

/// The venv's `rerun` (beside its python).
fn rerun_bin() -> std::path::PathBuf {
    let py = carina_core::fixtures::venv_python_with("rerun").unwrap_or_else(|e| panic!("{e}"));
    py.with_file_name("rerun")
}

/// Waits (up to 60 s) until something listens at `addr`.
fn wait_for_port(addr: &str) {
    let t0 = std::time::Instant::now();
    while std::net::TcpStream::connect(addr).is_err() {
        assert!(t0.elapsed().as_secs() < 60, "nothing listens at {addr}");
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
}

/// Stops the viewer's process group with SIGINT (it then finishes its file), and waits.
fn stop(viewer: &mut std::process::Child) {
    let _ = Command::new("kill")
        .args(["-INT", "--", &format!("-{}", viewer.id())])
        .status();
    let t0 = std::time::Instant::now();
    while viewer.try_wait().ok().flatten().is_none() {
        if t0.elapsed().as_secs() > 30 {
            let _ = viewer.kill();
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

#[test]
fn a_recording_that_cannot_be_written_loses_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // A folder where the file should go: the recording cannot start.
    std::fs::create_dir_all(out.join("recording.rrd")).unwrap();
    let o = trial(&out, 1, &[]);
    let t = text(&o);
    assert!(!o.status.success(), "a lost recording is an error: {t}");
    assert!(t.contains("starting the recording"), "{t}");
    assert!(t.contains("recording.rrd"), "{t}");
    let s = summary(&out);
    assert_eq!(s["workflow"]["cuts"], 1, "{s}");
    assert!(out.join("cycles.csv").is_file());
}
