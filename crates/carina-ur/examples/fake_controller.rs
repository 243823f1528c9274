//! Runs a fake UR10e controller on a loopback address with the standard ports, for clients
//! whose ports are fixed (the `ur_rtde` oracle test, `carina hw check` against
//! `cell.example.toml`).
//!
//! `cargo run -p carina-ur --example fake_controller -- [--ip 127.0.0.23] [--seconds 60]
//!  [--program-out FILE] [--watchdog-ms 200]`
//!
//! Prints one line `ready <ip> q=<home> tcp=<pose>` when listening, and exits after
//! `--seconds` (bounded, so a forgotten process ends by itself).

use anyhow::{Context, bail};
use carina_ur::digital_out::{DigitalOutput, OutputKind};
use carina_ur::fake::{FakeConfig, FakeController};
use carina_ur::script::{ProgramParams, control_program};
use std::io::Write;
use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn main() -> anyhow::Result<()> {
    let mut ip: IpAddr = "127.0.0.23".parse()?;
    let mut seconds = 60.0f64;
    let mut program_out: Option<PathBuf> = None;
    let mut watchdog_ms = 200u64;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().with_context(|| format!("{a} needs a value"));
        match a.as_str() {
            "--ip" => ip = val()?.parse()?,
            "--seconds" => seconds = val()?.parse()?,
            "--program-out" => program_out = Some(PathBuf::from(val()?)),
            "--watchdog-ms" => watchdog_ms = val()?.parse()?,
            other => bail!("unknown argument `{other}`"),
        }
    }
    if !ip.is_loopback() {
        bail!("the fake controller binds loopback addresses only");
    }
    let root = carina_core::fixtures::workspace_root();
    let kin = carina_kinematics::ArmModel::ur10e_from_urdf(
        root.join("urdf/ur10e.urdf"),
        Some(&root.join("urdf/cautery_tool.urdf")),
    )?;
    let h = std::f64::consts::FRAC_PI_2;
    let home = [0.0, -h, h, -h, -h, 0.0];
    if let Some(p) = &program_out {
        let params = ProgramParams {
            watchdog: Duration::from_millis(watchdog_ms),
            cautery: DigitalOutput {
                kind: OutputKind::Standard,
                index: 0,
            },
        };
        std::fs::write(p, control_program(&params)).with_context(|| p.display().to_string())?;
    }
    let fake = FakeController::start(FakeConfig {
        ip,
        rtde_port: 30004,
        dashboard_port: 29999,
        script_port: 30002,
        primary_port: 30001,
        ..FakeConfig::for_arm(Arc::new(kin), home)?
    })?;
    // The controller's own pose of its joints (its calibration, the tool's offset).
    let tcp = fake.with_model(|m| m.tcp_pose());
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.9}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    println!("ready {ip} q={} tcp={}", fmt(&home), fmt(&tcp.0));
    std::io::stdout().flush()?;
    let end = Instant::now() + Duration::from_secs_f64(seconds);
    while Instant::now() < end {
        std::thread::sleep(Duration::from_millis(50));
    }
    let log = fake.with_model(|s| s.log.clone());
    for l in log {
        eprintln!("fake: {l}");
    }
    Ok(())
}
