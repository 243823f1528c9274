//! End-to-end: `carina study` runs seeded random models in parallel and its shards merge into
//! exactly the unsplit study; one row re-runs alone; bad shards are clear errors;
//! `carina bench trial` runs and prints its table, `carina bench camera` refuses bad input.
//! Trials are one cut on ground-truth perception (no ONNX Runtime) to keep this short.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{command, text};
use std::path::Path;

fn carina_ok(args: &[&str]) -> String {
    let o = command()
        .args(args)
        .env("CARINA_ORT_DYLIB", "/nonexistent/libonnxruntime.so")
        .output()
        .expect("carina runs");
    let t = text(&o);
    assert!(o.status.success(), "carina {args:?}: {t}");
    t
}

fn study(out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "study",
        "--seed",
        "5",
        "--cuts",
        "1",
        "--perception",
        "truth",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    carina_ok(&args)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// study.csv with the wall-time column blanked.
fn csv_without_wall(dir: &Path) -> Vec<Vec<String>> {
    let text = read(&dir.join("study.csv"));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = head.iter().position(|h| *h == "wall_time_s").unwrap();
    lines
        .map(|l| {
            let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
            cells[wall].clear();
            cells
        })
        .collect()
}

#[test]
fn a_study_and_its_merged_shards_are_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, s1, s2, merged) = (
        dir.path().join("whole"),
        dir.path().join("s1"),
        dir.path().join("s2"),
        dir.path().join("merged"),
    );
    let t = study(&whole, &["--models", "3"]);
    assert!(t.contains("3 models"), "{t}");
    study(&s1, &["--models", "3", "--shard", "1/2"]);
    study(&s2, &["--models", "3", "--shard", "2/2"]);

    // Round-robin shards: 1/2 holds indices 0 and 2, 2/2 holds 1.
    let idx =
        |d: &Path| -> Vec<String> { csv_without_wall(d).iter().map(|r| r[0].clone()).collect() };
    assert_eq!(idx(&s1), ["0", "2"]);
    assert_eq!(idx(&s2), ["1"]);

    // An incomplete set of shards is refused, naming what is missing.
    let o = command()
        .args(["study", "merge", s1.to_str().unwrap(), "--out"])
        .arg(dir.path().join("partial"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        text(&o).contains("lack 1 of the study's 3 models (indices 1)"),
        "{}",
        text(&o)
    );

    let t = carina_ok(&[
        "study",
        "merge",
        s2.to_str().unwrap(),
        s1.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(t.contains("3 models"), "{t}");

    let rows = csv_without_wall(&whole);
    assert_eq!(rows.len(), 3);
    // The shards ran the same models again in other processes: the same seed gives the same
    // rows (deterministic trials), and the merge writes what the unsplit study wrote.
    assert_eq!(csv_without_wall(&merged), rows);
    for f in [
        "study.json",
        "study_summary.json",
        "study_summary.md",
        "removal_histogram.svg",
        "remaining_wall.svg",
    ] {
        assert_eq!(read(&merged.join(f)), read(&whole.join(f)), "{f} differs");
    }
    let head = read(&whole.join("study.csv"));
    let head: Vec<&str> = head.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    for r in &rows {
        let name = &r[col("name")];
        let scene = whole.join(&r[col("scene_file")]);
        assert_eq!(
            read(&scene),
            read(&merged.join(&r[col("scene_file")])),
            "{name}"
        );
        assert!(
            merged
                .join("runs")
                .join(name)
                .join("summary.json")
                .is_file()
        );
        assert!(whole.join("runs").join(name).join("cycles.csv").is_file());
        // Each run completed its one cut on the drawn model.
        assert_eq!(r[col("cuts")], "1", "{r:?}");
        let wall: f64 = r[col("wall_thickness_mm")].parse().unwrap();
        assert!((1.2..2.5).contains(&wall), "{r:?}");
    }
    // The models differ from one another.
    assert_ne!(rows[0][col("seed")], rows[1][col("seed")]);
    assert_ne!(
        rows[0][col("inner_radius_mm")],
        rows[1][col("inner_radius_mm")]
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&whole.join("study_summary.json"))).unwrap();
    assert_eq!(summary["models"], 3);
    assert!(
        summary["metrics"].as_array().unwrap().len() > 5,
        "{summary}"
    );

    // One row re-runs alone from the seed and its index, and its scene file checks.
    let one = dir.path().join("one");
    study(&one, &["--index", "1"]);
    assert_eq!(csv_without_wall(&one), rows[1..2]);
    let scene = whole.join(&rows[1][col("scene_file")]);
    carina_ok(&["scene", "check", scene.to_str().unwrap()]);
}

#[test]
fn a_bad_shard_is_a_clear_error() {
    for bad in ["3/2", "0/2", "2", "a/4"] {
        let o = command()
            .args([
                "study",
                "--models",
                "3",
                "--perception",
                "truth",
                "--shard",
                bad,
            ])
            .output()
            .unwrap();
        let t = text(&o);
        assert!(!o.status.success(), "{bad}: {t}");
        assert!(
            t.contains("--shard") && t.contains("write K/M") && t.contains("e.g. 1/4"),
            "{bad}: {t}"
        );
    }
}

#[test]
fn bench_trial_runs_and_prints_its_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench");
    let t = carina_ok(&[
        "bench",
        "trial",
        "scenes/model_1.toml",
        "--repeats",
        "1",
        "--cuts",
        "1",
        "--perception",
        "truth",
        "--out",
        out.to_str().unwrap(),
    ]);
    for want in [
        "plain",
        "recording",
        "captures",
        "wall / plain (same repeat)",
        "recording.rrd MB",
        "wall s: resect",
        "simulated / wall",
        "imaging frames/s",
        "physics steps/s (whole trial)",
    ] {
        assert!(t.contains(want), "{want}: {t}");
    }
    let report: serde_json::Value =
        serde_json::from_str(&read(&out.join("bench_trial.json"))).unwrap();
    let runs = report["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3, "plain, recording, captures");
    for v in report["variants"].as_array().unwrap() {
        assert_eq!(v["all_completed"], true, "{v}");
        assert!(v["sim_per_wall"].as_f64().unwrap() > 0.0, "{v}");
        assert!(v["physics_steps"].as_u64().unwrap() > 1000, "{v}");
    }
    // Every variant runs the same deterministic procedure.
    assert_eq!(runs[0]["sim_s"], runs[1]["sim_s"]);
    assert_eq!(runs[0]["sim_s"], runs[2]["sim_s"]);
    // The recording's size is measured (the file itself is not kept), the others have none.
    let v = report["variants"].as_array().unwrap();
    assert_eq!(v[1]["record"], true, "{}", v[1]);
    assert!(v[1]["recording_mb"].as_f64().unwrap() > 0.1, "{}", v[1]);
    assert_eq!(v[0]["recording_mb"], 0.0);
    assert_eq!(v[0]["wall_ratio_to_plain"], 1.0);
    assert!(
        v[1]["wall_ratio_to_plain"].as_f64().unwrap() > 0.0,
        "{}",
        v[1]
    );
}

#[test]
fn bench_camera_refuses_zero_rounds_and_a_missing_scene_naming_them() {
    for (args, want) in [
        (vec!["bench", "camera", "--rounds", "0"], "--rounds"),
        (
            vec!["bench", "camera", "no/such/scene.toml"],
            "no/such/scene.toml",
        ),
    ] {
        let o = command().args(&args).output().expect("carina runs");
        let t = text(&o);
        assert!(!o.status.success(), "{args:?}: {t}");
        assert!(t.contains(want), "{args:?}: {t}");
    }
}
