//! End-to-end: `carina trial` runs the workflow (ONNX perception → poly55 fit → planner →
//! simulated expert → Reach-in / Resect / Retract → tension) on the simulated cell; a seed fully
//! determines the outcome; bad invocations are clear errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{carina, text};
use std::path::Path;
use std::process::Command;

fn trial(out: &Path) -> serde_json::Value {
    let out_s = out.to_str().unwrap();
    let o = carina(&[
        "trial",
        "scenes/model_1.toml",
        "--cuts",
        "2",
        "--out",
        out_s,
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("cycle 2/2 done"), "progress is shown: {t}");
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&summary).expect("summary is JSON")
}

#[test]
fn two_cycles_of_the_workflow_resect_safely_and_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let a = trial(&dir.path().join("a"));
    let w = &a["workflow"];
    assert_eq!(w["completed"], true, "{w}");
    assert_eq!(w["cuts"], 2, "{w}");
    assert_eq!(a["backend"], "sim");
    // Perception against the labels of the same captures.
    let iou = &a["detection_iou"];
    let tr = iou["trachea_mask_iou_mean"].as_f64().unwrap();
    let tu = iou["tumor_mask_iou_mean"].as_f64().unwrap();
    // The box-prompted segmenter measured 0.92 / 0.89 here (the class-map stand-in 0.74 /
    // 0.45 on the whole trial); the floors leave room for other machines' float sums.
    assert!(tr > 0.85 && tu > 0.8, "segmentation IoU {iou}");
    // The fit and the self-supervision check ran on perceived clouds.
    let fit = w["surface_fit_rmse_mm"].as_array().unwrap();
    assert_eq!(fit.len(), 2);
    assert!(fit.iter().all(|v| v.as_f64().unwrap() < 1.5), "{w}");
    let ss = w["self_supervision_rmse_mm"].as_array().unwrap();
    assert!(ss[0].is_null() && ss[1].as_f64().is_some(), "{w}");
    // The outcome, on the voxel ground truth.
    let o = &a["outcome"];
    let removed = o["tumor_only_removed_pct"].as_f64().unwrap();
    let planned = o["planned_tumor_removal_pct"].as_f64().unwrap();
    assert!(
        removed > 30.0 && (removed - planned).abs() < 5.0,
        "two cycles remove what they planned: {removed} % vs {planned} %"
    );
    assert_eq!(o["perforated"], false, "{o}");
    assert!(a["max_path_error_mm"].as_f64().unwrap() < 0.1, "{a}");
    let csv = std::fs::read_to_string(dir.path().join("a/cycles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");

    let b = trial(&dir.path().join("b"));
    assert_eq!(a["outcome"], b["outcome"], "same seed, same outcome");
    assert_eq!(a["sim_time_s"], b["sim_time_s"]);
    assert_eq!(
        a["workflow"]["self_supervision_rmse_mm"],
        b["workflow"]["self_supervision_rmse_mm"]
    );
    let csv_b = std::fs::read_to_string(dir.path().join("b/cycles.csv")).unwrap();
    assert_eq!(csv, csv_b);
}

#[test]
fn bad_invocations_are_clear_errors() {
    let o = carina(&["trial"]);
    assert!(!o.status.success());
    assert!(text(&o).contains("needs a scene file"), "{}", text(&o));
    let o = carina(&["trial", "--backend", "ur"]);
    assert!(text(&o).contains("--config cell.toml"), "{}", text(&o));
    let o = carina(&["trial", "scenes/no_such.toml"]);
    assert!(!o.status.success());
    assert!(text(&o).contains("no_such.toml"), "{}", text(&o));
    let o = carina(&[
        "trial",
        "scenes/model_1.toml",
        "--model",
        "models/no_such.onnx",
    ]);
    assert!(!o.status.success());
    assert!(text(&o).contains("no_such.onnx"), "{}", text(&o));
}

#[test]
fn a_person_can_supervise_the_sim_trial_and_a_rejection_reimages() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("i");
    let mut child = Command::new(env!("CARGO_BIN_EXE_carina"))
        .args([
            "trial",
            "scenes/model_1.toml",
            "--cuts",
            "1",
            "--supervisor",
            "interactive",
            "--out",
        ])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Reject the first segmentation, accept the second, approve the cut.
    child.stdin.take().unwrap().write_all(b"r\na\ny\n").unwrap();
    let o = child.wait_with_output().unwrap();
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert_eq!(
        t.matches("accept [a], draw boxes [d], reject [r]").count(),
        2,
        "{t}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let w = &s["workflow"];
    assert_eq!(w["completed"], true, "{w}");
    assert_eq!(
        (w["images"].as_u64(), w["supervisor_interventions"].as_u64()),
        (Some(2), Some(1)),
        "{w}"
    );
    assert_eq!(s["supervisor"], "interactive (terminal)");
}
