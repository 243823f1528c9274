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
