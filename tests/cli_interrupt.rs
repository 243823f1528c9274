//! End-to-end: SIGINT during a sim trial's cut stops it safely — the cautery off, the arm
//! still — and the completed cycles are on disk, the run marked interrupted.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::io::{BufRead, BufReader};

#[test]
fn sigint_mid_cut_stops_safely_and_keeps_the_completed_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut child = common::spawn_truth_trial(&["--cuts", "3"], &out);
    let stderr = child.stderr.take().unwrap();
    let mut log = String::new();
    let mut sent = false;
    for line in BufReader::new(stderr).lines() {
        let line = line.unwrap();
        log.push_str(&line);
        log.push('\n');
        // The second cycle's cut has begun: the cautery is on.
        if !sent && line.contains("cycle 2/3: resect") {
            let status = std::process::Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status()
                .unwrap();
            assert!(status.success());
            sent = true;
        }
    }
    let status = child.wait().unwrap();
    assert!(sent, "the trial never reached cycle 2's cut: {log}");
    assert!(
        !status.success(),
        "an interrupted trial is not a success: {log}"
    );
    assert!(log.contains("stop requested"), "{log}");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ended = &summary["workflow"]["ended"];
    assert_eq!(ended["kind"], "interrupted", "{summary}");
    assert_eq!(ended["cycle"], 1, "{ended}");
    assert_eq!(summary["workflow"]["completed"], false);
    assert_eq!(
        summary["workflow"]["cuts"], 1,
        "the completed cycle is kept"
    );
    let fin = &summary["final_state"];
    assert_eq!(fin["cautery_power_w"].as_f64(), Some(0.0), "{fin}");
    assert!(
        fin["ur10e_joint_speed_rad_per_s"].as_f64().unwrap() < 1e-4,
        "the arm is still: {fin}"
    );
    let csv = std::fs::read_to_string(out.join("cycles.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(
        rows.len(),
        2,
        "one completed row and the interrupted one: {csv}"
    );
    assert!(rows[0].starts_with("0,true,"), "{csv}");
    assert!(rows[1].starts_with("1,false,"), "{csv}");
}
