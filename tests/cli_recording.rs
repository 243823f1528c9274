//! End-to-end: `carina trial` writes `recording.rrd` beside `summary.json`, which rerun-sdk of
//! the same version (the project's `.venv`) reads back with the entities of the run —
//! `crates/carina-viz/scripts/verify_rrd.py`, which also runs `rerun rrd verify` and checks the
//! timelines; `--no-record` writes none and changes nothing else; a recording that cannot be
//! written loses none of the other results.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{carina, text};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The venv's python with `rerun` importable, or a failure saying how to get it (never a skip).
fn venv_python() -> PathBuf {
    carina_core::fixtures::venv_python_with("rerun").unwrap_or_else(|e| panic!("{e}"))
}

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

/// Runs `verify_rrd.py` on `rrd` with these expectations; its output, and whether it passed.
fn verify(rrd: &Path, max_sim_time_s: f64, expect: &[String]) -> (bool, String) {
    let script = root().join("crates/carina-viz/scripts/verify_rrd.py");
    let out = Command::new(venv_python())
        .arg(script)
        .arg(rrd)
        .arg("--max-sim-time")
        .arg(max_sim_time_s.to_string())
        .arg("--expect")
        .args(expect)
        .output()
        .unwrap();
    (out.status.success(), text(&out))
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

    // Without the recording: no file, the same run.
    let b = dir.path().join("b");
    let o = trial(&b, 2, &["--no-record"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!b.join("recording.rrd").exists());
    let sb = summary(&b);
    assert_eq!(s["outcome"], sb["outcome"], "recording changes nothing");
    assert_eq!(s["sim_time_s"], sb["sim_time_s"]);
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
