//! `carina hw`: commands for the real cell (UR backend).
//!
//! `carina hw check --config cell.toml` connects to both robots and prints versions, modes,
//! joint states and TCP poses without writing any input or moving anything.

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `carina hw`.
#[derive(Args, Debug, Clone)]
pub struct HwArgs {
    /// The hardware command.
    #[command(subcommand)]
    pub command: HwCommand,
}

/// Hardware commands.
#[derive(Subcommand, Debug, Clone)]
pub enum HwCommand {
    /// Connect to both robots; print versions, modes and joint states (moves nothing).
    Check {
        /// The cell description (see crates/carina-ur/examples/cell.example.toml).
        #[arg(long)]
        config: PathBuf,
        /// Connect/read timeout per robot (s).
        #[arg(long, default_value_t = 3.0)]
        timeout_s: f64,
    },
}

/// Runs `carina hw …`.
pub fn run(args: &HwArgs) -> anyhow::Result<()> {
    match &args.command {
        HwCommand::Check { config, timeout_s } => {
            if !(timeout_s.is_finite() && *timeout_s > 0.0) {
                bail!("--timeout-s must be > 0, got {timeout_s}");
            }
            let cfg = carina_ur::config::CellConfig::load(config)
                .with_context(|| format!("loading {}", config.display()))?;
            let mut failed = Vec::new();
            for (name, report) in carina_ur::cell::check(&cfg, Duration::from_secs_f64(*timeout_s))
            {
                match report {
                    Ok(r) => println!("{}", carina_ur::cell::format_report(&name, &r)),
                    Err(e) => {
                        println!("{name}: ERROR {e}");
                        failed.push(name);
                    }
                }
            }
            if !failed.is_empty() {
                bail!("hw check failed for {}", failed.join(", "));
            }
            Ok(())
        }
    }
}
