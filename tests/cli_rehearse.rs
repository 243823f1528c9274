//! `carina rehearse` and `carina trial --backend ur` against it: the UR backend's whole stack
//! (RTDE, control program, dashboard, primary interface, capture folder, terminal supervisor)
//! cuts the simulated tissue, the captures show it, and the rehearsal's ground truth agrees
//! with a sim trial of the same scene; injected faults end the trial with the sim's cautery
//! off.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;

/// The rehearsal runs the physics in real time against real-time controllers: one at a time,
/// so a loaded 2-core machine keeps up.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// model_1 at ten times the paper's cut speed (a six-cut procedure in minutes of wall time,
/// not a quarter of an hour), in `dir/scenes` next to a link to the repository's `urdf/`.
fn fast_scene(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    std::os::unix::fs::symlink(root().join("urdf"), dir.join("urdf")).unwrap();
    let text = std::fs::read_to_string(root().join("scenes/model_1.toml"))
        .unwrap()
        .replace("speed_m_per_s = 0.002", "speed_m_per_s = 0.02");
    assert!(text.contains("speed_m_per_s = 0.02"));
    let p = dir.join("scenes/model_1_fast.toml");
    std::fs::write(&p, text).unwrap();
    p
}

struct Running {
    child: Child,
    out: PathBuf,
}

/// The fault cases' watchdog and state timeout (ms). The machines this runs on freeze now and
/// then: on this project's 2-core VMs `perf sched` showed every thread of the rehearsal and
/// the trial runnable and unscheduled for 294 ms (hypervisor steal, 2.8 s of it in a 10 s
/// run), and 40 or 100 ms timeouts tripped during a capture. A timeout has to clear that, so
/// the faults here take about this long to be seen; how soon they are seen with a short one
/// (#19's 50 ms, on a host that does not freeze) is in the README and the note.
const TIMEOUT_MS: u64 = 250;

/// The six-cut comparison's: it measures the cut, not how soon a fault is seen, and runs for
/// minutes, so its timeout is well clear of any freeze seen.
const COMPARISON_TIMEOUT_MS: u64 = 1000;

/// Starts `carina rehearse` on ephemeral ports of the two `ips` and waits until it serves;
/// `timeout_ms` is its watchdog and state timeout.
fn rehearse(
    scene: &Path,
    out: &Path,
    ips: (&str, &str),
    timeout_ms: u64,
    extra: &[&str],
) -> Running {
    let mut child = Command::new(env!("CARGO_BIN_EXE_carina"))
        .arg("rehearse")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .args(["--seconds", "600", "--ephemeral-ports", "--timeout-ms"])
        .arg(timeout_ms.to_string())
        .args(["--ur10e-ip", ips.0, "--ur5-ip", ips.1])
        .args(extra)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.as_mut().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(
        line.contains("cell file"),
        "rehearsal did not start: {line}"
    );
    Running {
        child,
        out: out.to_path_buf(),
    }
}

impl Running {
    /// Ends the rehearsal (one SIGINT, a second after the trial ended: what the cell does
    /// after a fault is watched for half a second) and reads its report.
    fn end(mut self) -> serde_json::Value {
        std::thread::sleep(std::time::Duration::from_secs(1));
        let k = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let mut rest = String::new();
        std::io::Read::read_to_string(self.child.stdout.as_mut().unwrap(), &mut rest).unwrap();
        let status = self.child.wait().unwrap();
        assert!(status.success(), "rehearsal failed: {rest}");
        eprintln!("{rest}");
        serde_json::from_str(&std::fs::read_to_string(self.out.join("rehearsal.json")).unwrap())
            .unwrap()
    }
}

/// `carina trial --backend ur` on the served cell file, a person answering `answers`.
fn trial_ur(cell: &Path, out: &Path, cuts: u32, answers: &str) -> (bool, String) {
    let mut child = common::ur_trial(cell, out)
        .args(["--cuts", &cuts.to_string()])
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(answers.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    (o.status.success(), common::text(&o))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn a_six_cut_ur_trial_against_the_rehearsal_cuts_as_the_sim_trial_does() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let scene = fast_scene(dir.path());
    let trial = dir.path().join("trial");
    let r = rehearse(
        &scene,
        &dir.path().join("reh"),
        ("127.0.0.51", "127.0.0.52"),
        COMPARISON_TIMEOUT_MS,
        &["--trial-out", trial.to_str().unwrap()],
    );
    let (ok, log) = trial_ur(
        &dir.path().join("reh/cell.toml"),
        &trial,
        6,
        &"a\ny\n".repeat(6),
    );
    let report = r.end();
    assert!(ok, "{log}");
    let s = json(&trial.join("summary.json"));
    assert_eq!(s["workflow"]["completed"], true, "{s}");
    let cuts = s["workflow"]["cuts"].as_u64().unwrap();
    // The ground truth lies beside the trial's report too, and is the rehearsal's.
    assert_eq!(json(&trial.join("rehearsal.json")), report);
    // The cuts happened in the twin: an activation per cut, a capture per cycle, the
    // gripper's tension after each cut (the scene's 3 mm, moved by the served cell's gripper
    // command), the tumor cut, the wall whole.
    assert_eq!(report["cautery_activations"], cuts, "{report}");
    assert!(report["captures"].as_u64().unwrap() >= cuts, "{report}");
    let pulls = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["what"].as_str().unwrap().starts_with("gripper stage"))
        .count() as u64;
    assert_eq!(pulls, cuts, "{report}");
    let o = &report["outcome"];
    assert_eq!(o["perforated"], false, "{report}");
    let rehearsed = o["tumor_volume_removed_pct"].as_f64().unwrap();

    // The same scene as a sim trial, the supervisor accepting everything as the person did.
    let sim = dir.path().join("sim");
    let out = common::command()
        .arg("trial")
        .arg(&scene)
        .args(["--supervisor", "auto", "--out"])
        .arg(&sim)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", common::text(&out));
    let sim = json(&sim.join("summary.json"));
    let simulated = sim["outcome"]["tumor_volume_removed_pct"].as_f64().unwrap();
    eprintln!("tumor removed: rehearsal (UR backend) {rehearsed:.2} %, sim trial {simulated:.2} %");
    // The same physics through two code paths: the UR trial makes the cuts the sim trial
    // makes and removes what it removes (#19 asks for 2 percentage points). The servo
    // stream is played on the controllers' clock, which is the physics', so only the few
    // milliseconds a command takes to arrive differ.
    assert_eq!(sim["workflow"]["cuts"], cuts, "the sim trial: {sim}");
    assert!(
        (rehearsed - simulated).abs() <= 2.0,
        "rehearsal {rehearsed:.2} % vs sim trial {simulated:.2} %"
    );
}

/// How many times a fault case is run when the trial trips before the fault is injected.
const ATTEMPTS: u32 = 4;

/// A one-cut trial against a rehearsal that injects `fault`; the trial must not complete, and
/// the rehearsal's record of the fault is returned.
///
/// A machine that holds a process back for longer than the timeout trips the link before the
/// fault is due. That trip is itself checked to end safe, then the case is run again: it says
/// nothing about the injected fault.
fn faulted(fault: &str, ips: (&str, &str), cuts: u32) -> (String, serde_json::Value) {
    for attempt in 1..=ATTEMPTS {
        let dir = tempfile::tempdir().unwrap();
        let scene = fast_scene(dir.path());
        let r = rehearse(
            &scene,
            &dir.path().join("reh"),
            ips,
            TIMEOUT_MS,
            &["--inject", fault],
        );
        let (ok, log) = trial_ur(
            &dir.path().join("reh/cell.toml"),
            &dir.path().join("trial"),
            cuts,
            &"a\ny\n".repeat(cuts as usize),
        );
        let report = r.end();
        assert!(!ok, "the trial completed despite {fault}: {log}");
        // Safe at the end, whatever ended it: the sim's cautery off, the arm still.
        assert_eq!(report["final_power_w"], 0.0, "{report}");
        let speed = report["final_ur10e_speed_rad_per_s"].as_f64().unwrap();
        assert!(
            speed < 1e-3,
            "the UR10e still moves at {speed} rad/s at the end"
        );
        let rec = report["injections"][0].clone();
        if !rec.is_object() {
            let tripped = !report["watchdog_trips"].as_array().unwrap().is_empty()
                || log.contains("no state packet");
            assert!(
                tripped && attempt < ATTEMPTS,
                "{fault} was never injected (attempt {attempt}): {report}\n{log}"
            );
            eprintln!(
                "{fault}: attempt {attempt} tripped on a stalled process before the fault \
                 (ended safe); running it again"
            );
            continue;
        }
        assert!(
            rec["cautery_off_after_s"].is_number(),
            "cautery never went off after {fault}: {report}"
        );
        eprintln!("{fault}: {rec}");
        return (log, report);
    }
    unreachable!("the last attempt returns or fails")
}

/// How soon (sim s) the cautery must be off after a fault that only a timeout reveals: the
/// timeout, plus 25 ms for a controller cycle, a command period and a loaded machine.
fn fault_bound_s() -> f64 {
    TIMEOUT_MS as f64 * 1e-3 + 0.025
}

#[test]
fn injected_faults_end_the_ur_trial_with_the_cautery_off_and_the_arm_still() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let ips = ("127.0.0.53", "127.0.0.54");
    for fault in ["protective-stop@1+1", "late-packet:600@1+1"] {
        let (log, report) = faulted(fault, ips, 1);
        let rec = &report["injections"][0];
        assert_eq!(rec["cautery_was_on"], true, "{report}");
        let off_s = rec["cautery_off_after_s"].as_f64().unwrap();
        // A protective stop is in the next state packet; a late packet is noticed at the
        // host's state timeout. The margin over the timeout is for a loaded machine; the
        // note reports the times measured.
        let bound_s = if fault.starts_with("protective") {
            0.05
        } else {
            fault_bound_s()
        };
        assert!(
            off_s < bound_s,
            "{fault}: cautery off after {off_s} s\n{log}"
        );
        // The arm stopped: still half a second (sim) after the fault.
        let speed = rec["ur10e_speed_after_0_5_s_rad_per_s"].as_f64().unwrap();
        assert!(
            speed < 1e-3,
            "{fault}: the UR10e moves at {speed} rad/s 0.5 s later"
        );
    }
    // A dropped link: the host cannot reach the controller any more; the control program's
    // watchdog switches the output off.
    let (log, report) = faulted("drop-connection@1+1", ips, 1);
    let trips = report["watchdog_trips"].as_array().unwrap();
    assert!(!trips.is_empty(), "no watchdog trip: {report}\n{log}");
    let off_s = report["injections"][0]["cautery_off_after_s"]
        .as_f64()
        .unwrap();
    assert!(
        off_s < fault_bound_s(),
        "cautery off {off_s} s after the link dropped"
    );
    let speed = report["injections"][0]["ur10e_speed_after_0_5_s_rad_per_s"]
        .as_f64()
        .unwrap();
    assert!(
        speed < 1e-3,
        "the UR10e moves at {speed} rad/s 0.5 s after the link dropped"
    );
    // A camera that never writes: the next imaging times out with nothing energised.
    let (log, _) = faulted("camera-silent@1+0", ips, 2);
    assert!(log.contains("capture") || log.contains("camera"), "{log}");
}
