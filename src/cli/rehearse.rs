//! `carina rehearse SCENE`: two fake UR controllers on loopback, driven by the simulated
//! cell, for `carina trial --backend ur` to run against before a real run.

use anyhow::{Context, bail};
use carina_trial::rehearse::{Injection, InjectionKind, Rehearsal, RehearsalOptions};
use clap::Args;
use std::net::IpAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `carina rehearse`.
#[derive(Args, Debug, Clone)]
pub struct RehearseArgs {
    /// The scene whose cell, arms and tissue the controllers drive.
    pub scene: PathBuf,
    /// A cell file to check against the one the rehearsal serves (its robots' addresses and
    /// ports, and its camera folder and trigger, must match).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder: the served `cell.toml`, the capture folder and `rehearsal.json`.
    #[arg(long, default_value = "sim_results/rehearsal")]
    pub out: PathBuf,
    /// The folder the trial will write its report to (its `--out`): the rehearsal's
    /// ground truth is written there too, as `rehearsal.json` beside the trial's
    /// `summary.json`, and the printed trial command names it.
    #[arg(long)]
    pub trial_out: Option<PathBuf>,
    /// End by itself after this much wall time (s).
    #[arg(long, default_value_t = 900.0)]
    pub seconds: f64,
    /// The UR10e controller's loopback address (standard ports).
    #[arg(long, default_value = "127.0.0.31")]
    pub ur10e_ip: IpAddr,
    /// The UR5 controller's loopback address (standard ports).
    #[arg(long, default_value = "127.0.0.32")]
    pub ur5_ip: IpAddr,
    /// Bind ephemeral ports instead of the standard ones (the served cell file names them).
    #[arg(long)]
    pub ephemeral_ports: bool,
    /// The served cell file's control-program watchdog and host state timeout (ms): how
    /// long a lost link or a late state packet goes unnoticed.
    #[arg(long, default_value_t = 100)]
    pub timeout_ms: u64,
    /// Inject a fault: `KIND[@CUT[+DELAY_S]]`, KIND one of protective-stop, drop-connection,
    /// camera-silent, late-packet:MS; CUT is the cut whose start it follows (0 or none: the
    /// start), DELAY_S the sim time after it. Repeatable.
    #[arg(long = "inject")]
    pub inject: Vec<String>,
}

/// Parses one `--inject` value.
pub fn parse_injection(text: &str) -> anyhow::Result<Injection> {
    let (kind, when) = text.split_once('@').unwrap_or((text, "0"));
    let (cut, delay) = when.split_once('+').unwrap_or((when, "0"));
    let kind = match kind.split_once(':') {
        None if kind == "protective-stop" => InjectionKind::ProtectiveStop,
        None if kind == "drop-connection" => InjectionKind::DropConnection,
        None if kind == "camera-silent" => InjectionKind::CameraSilent,
        Some(("late-packet", ms)) => InjectionKind::LatePacket {
            stall_ms: ms
                .parse()
                .with_context(|| format!("--inject {text}: `{ms}` is not a number of ms"))?,
        },
        _ => bail!(
            "--inject {text}: unknown fault `{kind}` (protective-stop, drop-connection, camera-silent, late-packet:MS)"
        ),
    };
    let cut: u32 = cut
        .parse()
        .with_context(|| format!("--inject {text}: `{cut}` is not a cut number"))?;
    let delay_s: f64 = delay
        .parse()
        .with_context(|| format!("--inject {text}: `{delay}` is not a delay in s"))?;
    if !(delay_s.is_finite() && delay_s >= 0.0) {
        bail!("--inject {text}: the delay must be ≥ 0 s");
    }
    Ok(Injection { kind, cut, delay_s })
}

/// The fields of a given cell file that must match the served one.
fn check_config(given: &std::path::Path, served: &std::path::Path) -> anyhow::Result<()> {
    let load = |p: &std::path::Path| {
        carina_ur::config::CellConfig::load(p).with_context(|| format!("loading {}", p.display()))
    };
    let (g, s) = (load(given)?, load(served)?);
    let mut diffs = Vec::new();
    for (name, a, b) in [
        ("robots.ur10e", &g.robots.ur10e, &s.robots.ur10e),
        ("robots.ur5", &g.robots.ur5, &s.robots.ur5),
    ] {
        for (field, x, y) in [
            ("host", a.host.to_string(), b.host.to_string()),
            (
                "rtde_port",
                a.rtde_port.to_string(),
                b.rtde_port.to_string(),
            ),
            (
                "dashboard_port",
                a.dashboard_port.to_string(),
                b.dashboard_port.to_string(),
            ),
            (
                "script_port",
                a.script_port.to_string(),
                b.script_port.to_string(),
            ),
            (
                "primary_port",
                a.primary_port.to_string(),
                b.primary_port.to_string(),
            ),
        ] {
            if x != y {
                diffs.push(format!("{name}.{field} is {x}, the rehearsal serves {y}"));
            }
        }
    }
    if g.camera.dir != s.camera.dir || g.camera.command != s.camera.command {
        diffs.push(format!(
            "camera.dir / camera.command differ: the rehearsal writes captures into {} when {:?} runs",
            s.camera.dir.display(),
            s.camera.command
        ));
    }
    if !diffs.is_empty() {
        bail!(
            "{} does not match the rehearsal (use {}):\n  {}",
            given.display(),
            served.display(),
            diffs.join("\n  ")
        );
    }
    Ok(())
}

/// Runs `carina rehearse`.
pub fn run(a: &RehearseArgs) -> anyhow::Result<()> {
    let scene = carina_core::scene::Scene::load(&a.scene)
        .with_context(|| format!("loading {}", a.scene.display()))?;
    let injections = a
        .inject
        .iter()
        .map(|t| parse_injection(t))
        .collect::<anyhow::Result<Vec<_>>>()?;
    std::fs::create_dir_all(&a.out).with_context(|| a.out.display().to_string())?;
    let opts = RehearsalOptions {
        ur10e_ip: a.ur10e_ip,
        ur5_ip: a.ur5_ip,
        standard_ports: !a.ephemeral_ports,
        camera_dir: a.out.join("captures"),
        bound_s: a.seconds,
        render_threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        injections,
        timeout_ms: a.timeout_ms,
    };
    let stop = super::interrupt();
    let rehearsal = Rehearsal::start(&scene, opts)?;
    let cell = a.out.join("cell.toml");
    std::fs::write(&cell, rehearsal.cell_toml()).with_context(|| cell.display().to_string())?;
    if let Some(given) = &a.config {
        check_config(given, &cell)?;
    }
    println!(
        "rehearsal of {} running; cell file {}",
        scene.name,
        cell.display()
    );
    let out_arg = a
        .trial_out
        .as_ref()
        .map_or(String::new(), |d| format!(" --out {}", d.display()));
    println!(
        "run: carina trial --backend ur --config {}{out_arg}   (Ctrl-C here ends the rehearsal; it ends by itself after {:.0} s)",
        a.config.as_ref().unwrap_or(&cell).display(),
        a.seconds
    );
    while !rehearsal.is_finished() && !stop.is_raised() {
        std::thread::sleep(Duration::from_millis(100));
    }
    rehearsal.stop();
    let report = rehearsal.wait()?;
    let text = serde_json::to_string_pretty(&report)?;
    let path = a.out.join("rehearsal.json");
    std::fs::write(&path, &text).with_context(|| path.display().to_string())?;
    let mut written = path.display().to_string();
    if let Some(dir) = &a.trial_out {
        std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
        let beside = dir.join("rehearsal.json");
        std::fs::write(&beside, &text).with_context(|| beside.display().to_string())?;
        written.push_str(&format!(" and {}", beside.display()));
    }
    let o = &report.outcome;
    println!(
        "rehearsal ended after {:.1} s simulated ({:.1} s wall): {} cuts, {} captures; ground truth: tumor removed {:.1} % (paper-style {:.1} %), healthy removed {:.1} mm³, perforated {}, wall left at least {:.2} mm of {:.2} mm; {}",
        report.sim_time_s,
        report.wall_time_s,
        report.cautery_activations,
        report.captures,
        o.tumor_only_removed_pct,
        o.tumor_volume_removed_pct,
        o.healthy_volume_removed_mm3,
        o.perforated,
        o.min_wall_thickness_mm,
        o.nominal_wall_thickness_mm,
        written
    );
    for r in &report.injections {
        println!(
            "  injected {:?} at {:.3} s: cautery {} → off after {}",
            r.injection.kind,
            r.at_sim_s,
            if r.cautery_was_on { "on" } else { "off" },
            r.cautery_off_after_s
                .map_or("never".to_string(), |s| format!("{:.1} ms", s * 1e3))
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn injections_parse_and_bad_ones_say_why() {
        let j = parse_injection("protective-stop@2+1.5").unwrap();
        assert_eq!(
            (j.kind, j.cut, j.delay_s),
            (InjectionKind::ProtectiveStop, 2, 1.5)
        );
        let j = parse_injection("late-packet:300").unwrap();
        assert_eq!(j.kind, InjectionKind::LatePacket { stall_ms: 300 });
        assert_eq!((j.cut, j.delay_s), (0, 0.0));
        for (bad, says) in [
            ("unplug", "unknown fault"),
            ("late-packet:soon", "ms"),
            ("camera-silent@x", "cut number"),
            ("drop-connection@1+-2", "≥ 0"),
        ] {
            let e = parse_injection(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
