//! `carina scene …`: scene-file utilities.

use anyhow::{Result, bail};
use carina_core::scene::Scene;
use clap::Subcommand;
use std::path::PathBuf;

/// Scene subcommands.
#[derive(Debug, Subcommand)]
pub enum SceneCommand {
    /// Validate scene files and print a one-line summary of each.
    ///
    /// Checks TOML syntax, unknown fields, types and value ranges, and that the URDF files the
    /// scene names exist. Exits non-zero if any file is invalid.
    Check {
        /// Scene files (TOML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

/// Runs a scene subcommand.
pub fn run(cmd: &SceneCommand) -> Result<()> {
    match cmd {
        SceneCommand::Check { files } => check(files),
    }
}

fn check(files: &[PathBuf]) -> Result<()> {
    let mut bad = 0usize;
    for f in files {
        match check_one(f) {
            Ok(summary) => println!("ok    {summary}"),
            Err(e) => {
                bad += 1;
                println!("FAIL  {e:#}");
            }
        }
    }
    if bad > 0 {
        bail!("{bad} of {} scene file(s) invalid", files.len());
    }
    Ok(())
}

fn check_one(path: &PathBuf) -> Result<String> {
    let scene = Scene::load(path)?;
    for (field, p) in [
        ("robots.ur10e.urdf", &scene.robots.ur10e.urdf),
        ("robots.ur5.urdf", &scene.robots.ur5.urdf),
        ("camera.mount_urdf", &scene.camera.mount_urdf),
    ] {
        let resolved = scene.resolve(p);
        if !resolved.is_file() {
            bail!(
                "{}: field `{field}`: file {} does not exist",
                path.display(),
                resolved.display()
            );
        }
    }
    Ok(format!("{}  ({})", scene.summary(), path.display()))
}
