//! Helpers shared by the end-to-end tests of the binary.
#![allow(dead_code, clippy::expect_used)]

use std::process::{Command, Output};

/// `carina` as a command to run from the repository root (for extra arguments, environment
/// or standard input).
pub fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_carina"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// `carina trial --backend ur --config CELL --out OUT` from the repository root, standard
/// input, output and error piped.
pub fn ur_trial(cell: &std::path::Path, out: &std::path::Path) -> Command {
    let mut c = command();
    c.args(["trial", "--backend", "ur", "--config"])
        .arg(cell)
        .arg("--out")
        .arg(out)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    c
}

/// `carina trial scenes/model_1.toml --perception truth EXTRA… --out OUT` started from the
/// repository root, standard input closed, output and error piped.
pub fn spawn_truth_trial(extra: &[&str], out: &std::path::Path) -> std::process::Child {
    command()
        .args(["trial", "scenes/model_1.toml", "--perception", "truth"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("carina starts")
}

/// Runs `carina` with `args` from the repository root.
pub fn carina(args: &[&str]) -> Output {
    command().args(args).output().expect("carina runs")
}

/// Standard output and standard error, together.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `crates/carina-viz/scripts/verify_rrd.py` (with the venv's rerun-sdk, which must be
/// there: a failure says how to get it, never a skip) on `rrd` with these expectations
/// (`ENTITY=ROWS`, `ENTITY>=ROWS`, `ENTITY<=ROWS`); its output, and whether it passed.
pub fn verify_rrd(rrd: &std::path::Path, max_sim_time_s: f64, expect: &[String]) -> (bool, String) {
    verify_rrd_with(rrd, max_sim_time_s, &[], expect)
}

/// [`verify_rrd`] with extra flags of the script (e.g. `--streamed`).
pub fn verify_rrd_with(
    rrd: &std::path::Path,
    max_sim_time_s: f64,
    flags: &[&str],
    expect: &[String],
) -> (bool, String) {
    let py = carina_core::fixtures::venv_python_with("rerun").unwrap_or_else(|e| panic!("{e}"));
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates/carina-viz/scripts/verify_rrd.py");
    let out = Command::new(py)
        .arg(script)
        .arg(rrd)
        .arg("--max-sim-time")
        .arg(max_sim_time_s.to_string())
        .args(flags)
        .arg("--expect")
        .args(expect)
        .output()
        .expect("python runs");
    (out.status.success(), text(&out))
}
