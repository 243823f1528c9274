//! The fake controller against an independent client: PyPI `ur-rtde` (receive interface,
//! IO interface, dashboard, script client, a joint move through Carina's program).
//!
//! Needs `.venv/bin/python` with `ur-rtde` at the repository root:
//! `python3 -m venv .venv && .venv/bin/pip install ur-rtde`, then
//! `cargo test --workspace --test ur_rtde_oracle -- --ignored` (`make oracle`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

#[test]
#[ignore = "needs .venv with ur-rtde: python3 -m venv .venv && .venv/bin/pip install ur-rtde; then cargo test -p carina-ur --test ur_rtde_oracle -- --ignored"]
fn ur_rtde_drives_the_fake_controller() {
    let root = carina_core::fixtures::workspace_root();
    let python = root.join(".venv/bin/python");
    let ok = Command::new(&python)
        .args([
            "-c",
            "import rtde_receive, rtde_io, dashboard_client, script_client",
        ])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(
        ok,
        "{} cannot import ur-rtde: run `python3 -m venv .venv && .venv/bin/pip install ur-rtde` in {}",
        python.display(),
        root.display()
    );
    let dir = tempfile::tempdir().unwrap();
    let program = dir.path().join("carina_control.script");
    // The fake runs as a separate process (the example) on its own loopback address with the
    // standard ports, bounded to 60 s. It is built in the test profile, which `cargo test`
    // has already built it in (a dev build would compile every dependency again).
    let ip = "127.0.0.23";
    let mut fake = Command::new(env!("CARGO"))
        .args([
            "run",
            "-q",
            "--profile",
            "test",
            "-p",
            "carina-ur",
            "--example",
            "fake_controller",
            "--",
            "--ip",
            ip,
            "--seconds",
            "60",
            "--program-out",
        ])
        .arg(&program)
        .current_dir(&root)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(fake.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let mut parts = line.split_whitespace();
    assert_eq!(parts.next(), Some("ready"), "fake did not start: `{line}`");
    let _ = parts.next();
    let q = parts.next().unwrap().trim_start_matches("q=").to_string();
    let tcp = parts.next().unwrap().trim_start_matches("tcp=").to_string();
    let out = Command::new(&python)
        .arg(root.join("crates/carina-ur/tests/ur_rtde_oracle.py"))
        .args([ip, program.to_str().unwrap(), &q, &tcp])
        .output()
        .unwrap();
    let _ = fake.kill();
    let _ = fake.wait();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}\n{stderr}");
    assert!(
        out.status.success() && stdout.contains("ORACLE OK"),
        "oracle failed:\n{stdout}\n{stderr}"
    );
}
