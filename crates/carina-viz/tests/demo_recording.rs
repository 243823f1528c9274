//! Writes the demo recording and reads it back with the rerun SDK of the same version
//! (`scripts/verify_rrd.py` in the project's `.venv`), which also runs `rerun rrd verify`.

#[path = "../examples/record_demo.rs"]
mod record_demo;

use carina_viz::Recorder;
use std::path::PathBuf;
use std::process::Command;

fn repo_root() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

/// The venv's python with `rerun` importable, or a failure saying how to get it.
fn venv_python() -> PathBuf {
    carina_core::fixtures::venv_python_with("rerun").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn demo_recording_reads_back_with_the_expected_entities() {
    let py = venv_python();
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("demo.rrd");
    let demo = record_demo::Demo {
        cycles: 3,
        width_px: 612,
        height_px: 512,
    };
    let rec = Recorder::to_file(&rrd).unwrap();
    let expect = record_demo::record(&rec, &demo).unwrap();
    rec.finish().unwrap();

    // What the recorder counted is what the demo meant to log …
    let rows = rec.rows();
    for (entity, n) in &expect {
        assert_eq!(rows.get(entity).copied().unwrap_or(0), *n, "{entity}");
    }
    assert!(expect.iter().any(|(e, n)| e.ends_with("link_2") && *n > 50));

    // … and what the file holds, read back by rerun itself.
    let script = repo_root().join("crates/carina-viz/scripts/verify_rrd.py");
    let mut cmd = Command::new(&py);
    cmd.arg(&script).arg(&rrd).arg("--expect");
    for (entity, n) in &expect {
        cmd.arg(format!("{entity}={n}"));
    }
    let out = cmd.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "verify_rrd.py failed:\n{text}");
    assert!(text.contains("rrd verify: ok"), "{text}");

    // A wrong expectation must fail (the verifier is not a rubber stamp).
    let bad = Command::new(&py)
        .arg(&script)
        .arg(&rrd)
        .args(["--expect", "world/camera/image/color=4"])
        .output()
        .unwrap();
    assert!(!bad.status.success(), "a wrong count passed");

    let size = std::fs::metadata(&rrd).unwrap().len();
    assert!(size < 5_000_000, "demo recording is {size} bytes");
}
