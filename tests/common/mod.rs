//! Helpers shared by the end-to-end tests of the binary.
#![allow(dead_code, clippy::expect_used)]

use std::process::{Command, Output};

/// Runs `carina` with `args` from the repository root.
pub fn carina(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_carina"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("carina runs")
}

/// Standard output and standard error, together.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
