//! End-to-end: `carina scripted` is the workflow with the sim's ground-truth perception
//! (`carina trial --perception truth`): it needs no ONNX model, writes the trial's outputs, cuts
//! without perforating, and a seed fully determines it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{command, text};
use std::path::Path;

fn run(args: &[&str], out: &Path) -> (serde_json::Value, String) {
    let o = command()
        .args(args)
        .args(["--cuts", "1", "--captures", "--out"])
        .arg(out)
        // No ONNX Runtime anywhere: ground-truth perception must not need it.
        .env("CARINA_ORT_DYLIB", "/nonexistent/libonnxruntime.so")
        .output()
        .expect("carina runs");
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    (serde_json::from_str(&summary).expect("summary is JSON"), t)
}

#[test]
fn scripted_is_the_workflow_on_ground_truth_perception() {
    let dir = tempfile::tempdir().unwrap();
    let (a, t) = run(&["scripted", "scenes/model_1.toml"], &dir.path().join("a"));
    assert!(t.contains("running the workflow"), "progress is shown: {t}");
    assert!(
        a["perception_model"]
            .as_str()
            .unwrap()
            .contains("ground truth"),
        "{a}"
    );
    assert_eq!(a["workflow"]["completed"], true, "{a}");
    assert_eq!(a["workflow"]["cuts"], 1);
    let o = &a["outcome"];
    // One cycle owns every pass: the cut goes the tumor's whole length and removes what its
    // plan, replayed exactly on the true tissue, removes, within the 5 points.
    let removed = o["tumor_only_removed_pct"].as_f64().unwrap();
    let planned = o["planned_tumor_removal_pct"].as_f64().unwrap();
    assert!(planned > 50.0, "{o}");
    assert!(
        (removed - planned).abs() < 5.0,
        "one cycle removes what it planned: {removed} % vs {planned} %"
    );
    assert_eq!(o["perforated"], false, "{o}");
    assert!(a["max_path_error_mm"].as_f64().unwrap() < 0.1, "{a}");
    // Truth perception scores perfectly against the truth it came from, so the IoUs are 1.
    let iou = &a["detection_iou"];
    assert!(
        iou["tumor_mask_iou_mean"].as_f64().unwrap() > 0.999,
        "{iou}"
    );
    let csv = std::fs::read_to_string(dir.path().join("a/cycles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
    let cloud = carina_core::io::read_point_cloud(dir.path().join("a/cycle_0_0.pcd")).unwrap();
    assert!(
        cloud.organized.is_some() && cloud.valid_count() > 10_000,
        "{}",
        cloud.valid_count()
    );

    // The same run through `carina trial --perception truth` gives the same results.
    let (b, _) = run(
        &["trial", "scenes/model_1.toml", "--perception", "truth"],
        &dir.path().join("b"),
    );
    assert_eq!(
        a["outcome"], b["outcome"],
        "same scene and seed, same outcome"
    );
    assert_eq!(a["sim_time_s"], b["sim_time_s"]);
    let csv_b = std::fs::read_to_string(dir.path().join("b/cycles.csv")).unwrap();
    assert_eq!(csv, csv_b);
}
