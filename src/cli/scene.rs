//! `carina scene …`: scene-file utilities.
//!
//! `carina scene check` runs the trial's preflight ([`carina_trial::check`]) on each file.

use anyhow::{Result, bail};
use carina_trial::check::check_scene;
use clap::Subcommand;
use std::path::{Path, PathBuf};

/// Scene subcommands.
#[derive(Debug, Subcommand)]
pub enum SceneCommand {
    /// Validate scene files and print a one-line summary of each.
    ///
    /// Loads everything a trial loads from the scene: TOML syntax, unknown fields, types and
    /// value ranges; every URDF the cell reads (parsed, within the size/nesting/DTD bounds),
    /// the arm chains and tool transforms, the home joints against the URDF limits, the
    /// gripper's stage joint; and the perception model file. Each problem names the file and
    /// the field. Exits non-zero if any file is invalid.
    Check {
        /// Scene files (TOML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// ONNX perception model to check (default: the shipped one, as `carina trial` uses).
        #[arg(long)]
        model: Option<PathBuf>,
    },
}

/// Runs a scene subcommand.
pub fn run(cmd: &SceneCommand) -> Result<()> {
    match cmd {
        SceneCommand::Check { files, model } => check(files, model.as_deref()),
    }
}

fn check(files: &[PathBuf], model: Option<&Path>) -> Result<()> {
    let mut bad = 0usize;
    for f in files {
        match check_scene(f, model) {
            Ok(summary) => println!("ok    {summary}"),
            Err(problems) => {
                bad += 1;
                let mut lines = problems.iter();
                if let Some(first) = lines.next() {
                    println!("FAIL  {first}");
                }
                for p in lines {
                    println!("      {p}");
                }
            }
        }
    }
    if bad > 0 {
        bail!("{bad} of {} scene file(s) invalid", files.len());
    }
    Ok(())
}
