//! End-to-end: `carina scripted` runs the shared hal sequence on the simulated cell (the same
//! `carina_hal::sequence` code the UR backend runs against its fake controller), writes its
//! results, and a seed fully determines them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

fn run(out: &Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_carina"))
        .args([
            "scripted",
            "scenes/model_1.toml",
            "--cuts",
            "1",
            "--captures",
            "--out",
        ])
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("carina runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("[3/4] executing"),
        "progress is shown: {text}"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&summary).expect("summary is JSON")
}

#[test]
fn one_scripted_cut_ablates_tumor_safely_and_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let a = run(&dir.path().join("a"));
    let o = &a["outcome"];
    let removed = o["tumor_volume_removed_pct"].as_f64().unwrap();
    assert!(
        removed > 3.0 && removed < 60.0,
        "one cut removes part of the tumor: {removed} %"
    );
    assert_eq!(o["perforated"], false, "{o}");
    assert!(a["max_path_error_mm"].as_f64().unwrap() < 0.1, "{a}");
    assert_eq!(a["cuts"], 1);
    assert_eq!(a["completed"], true);
    assert!(a["error"].is_null(), "{a}");
    assert_eq!(
        o["cuts"].as_array().unwrap().len(),
        1,
        "one activation, one cut record: {o}"
    );
    let csv = std::fs::read_to_string(dir.path().join("a/cycles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
    // The capture before the cut reads back as an organized cloud with valid points.
    let cloud = carina_core::io::read_point_cloud(dir.path().join("a/cycle_0.pcd")).unwrap();
    assert!(
        cloud.organized.is_some() && cloud.valid_count() > 10_000,
        "{}",
        cloud.valid_count()
    );

    let b = run(&dir.path().join("b"));
    assert_eq!(
        a["outcome"], b["outcome"],
        "same scene and seed, same outcome"
    );
    assert_eq!(a["sim_time_s"], b["sim_time_s"]);
    let csv_b = std::fs::read_to_string(dir.path().join("b/cycles.csv")).unwrap();
    assert_eq!(csv, csv_b);
}
