//! The host's servo stream against a controller whose cycle does not divide the host's
//! command period (a rehearsal's 240 Hz physics against the 125 Hz stream): the arm moves at
//! an even speed, never stopped on one target while the next is late, and a trajectory
//! played on the controller's clock keeps its timing when that clock runs slower than the
//! wall's.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_hal::{Arm, MotionStatus};
use carina_ur::fake::{FakeConfig, FakeController};
use common::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Late steps the test clock makes up back to back (more are dropped): the rehearsal's
/// physics loop's `MAX_CATCH_UP` (`carina-trial`, `rehearse/run.rs`), which this clock stands
/// for.
const MAX_CATCH_UP: u32 = 2;

/// Steps `f` every `dt_s` of controller time, `slowdown` times slower than real time,
/// recording the base joint's commanded position after each step, until `stop`. Like the
/// rehearsal's physics loop, it makes up at most [`MAX_CATCH_UP`] late steps and drops the
/// rest, so a held thread pauses the controller's clock rather than racing it. Also returns
/// the longest the thread was held past a step's due time (s).
fn clock(
    f: Arc<FakeController>,
    dt_s: f64,
    slowdown: f64,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<(Vec<(f64, f64)>, f64)> {
    std::thread::spawn(move || {
        let period = Duration::from_secs_f64(dt_s * slowdown);
        let mut due = Instant::now();
        let mut out = Vec::new();
        let mut held_s = 0.0_f64;
        while !stop.load(Ordering::SeqCst) {
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            } else {
                held_s = held_s.max((now - due).as_secs_f64());
                if now - due > MAX_CATCH_UP * period {
                    due = now;
                }
            }
            due += period;
            f.step(dt_s);
            out.push(f.with_model(|m| (m.t_s, m.q[0])));
        }
        (out, held_s)
    })
}

/// One ramp's record: the per-step speeds (rad/s of controller time) while it cruised, the
/// controller time the motion took (s), and the longest the controller's clock thread was
/// held past a step (s).
struct Ramp {
    speeds: Vec<f64>,
    took_s: f64,
    held_s: f64,
}

/// Runs a 2 s ramp of 0.1 rad on a controller stepped at 240 Hz, `slowdown` times slower
/// than real time.
fn run(slowdown: f64) -> Ramp {
    let f = Arc::new(fake_with(FakeConfig {
        external_clock: true,
        ..FakeConfig::default()
    }));
    let stop = Arc::new(AtomicBool::new(false));
    let dt_s = 1.0 / 240.0;
    let steps = clock(Arc::clone(&f), dt_s, slowdown, Arc::clone(&stop));
    let r = robot(&f);
    let q0 = r.joint_state().unwrap().positions_rad;
    let (duration_s, delta) = (2.0, 0.1);
    let t0 = f.with_model(|m| m.t_s);
    let id = r
        .send_trajectory(&base_ramp(&q0, delta, duration_s))
        .unwrap();
    let done = wait_until(Duration::from_secs_f64(10.0 * slowdown), || {
        r.motion_status(id).unwrap() == MotionStatus::Succeeded
    });
    let t1 = f.with_model(|m| m.t_s);
    drop(r);
    stop.store(true, Ordering::SeqCst);
    let (track, held_s) = steps.join().unwrap();
    assert!(done, "the ramp did not finish");
    // The cruise: from a quarter to three quarters of the way.
    let (a, b) = (q0[0] + 0.25 * delta, q0[0] + 0.75 * delta);
    let speeds = track
        .windows(2)
        .filter(|w| w[0].1 > a && w[1].1 < b)
        .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0))
        .collect();
    Ramp {
        speeds,
        took_s: t1 - t0,
        held_s,
    }
}

/// The host's servo lead (three 8 ms command periods): a thread held longer than this can
/// leave the arm on its last target whatever the stream does.
const SERVO_LEAD_S: f64 = 0.024;

/// Tries of the even-speed test when the machine held the controller's clock thread past the
/// servo lead.
const ATTEMPTS: u32 = 3;

#[test]
fn the_arm_moves_evenly_when_commands_and_controller_cycles_beat() {
    let nominal = 0.1 / 2.0;
    for attempt in 1..=ATTEMPTS {
        let Ramp { speeds, held_s, .. } = run(1.0);
        assert!(speeds.len() > 200, "{} cruise steps", speeds.len());
        let min = speeds.iter().copied().fold(f64::INFINITY, f64::min);
        let max = speeds.iter().copied().fold(0.0, f64::max);
        let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
        eprintln!(
            "per-step base speed over {} steps: mean {mean:.4}, min {min:.4}, max {max:.4} \
             rad/s (nominal {nominal}); the clock thread held up to {:.1} ms",
            speeds.len(),
            held_s * 1e3
        );
        assert!((mean - nominal).abs() < 0.02 * nominal, "mean {mean}");
        // A target reached before the next arrives reads as a step at rest (speed 0) and
        // then one at twice the speed. With 125 Hz commands on a 240 Hz controller that
        // happens about every other step, so a beat shows as a large share of steps out of
        // band, on a punctual machine too. A loaded machine may still hold the host's thread
        // past the servo lead now and then (the CI has seen one such step in 239), so a few
        // are allowed.
        let uneven = speeds
            .iter()
            .filter(|v| !(0.5 * nominal..1.5 * nominal).contains(*v))
            .count();
        if uneven * 50 <= speeds.len() {
            return;
        }
        // A shared VM also freezes whole (hypervisor steal; the CI has seen 32 steps in 239
        // out of band, this project's machines 294 ms freezes). If the controller's own clock
        // thread was held past the servo lead, the run says nothing about the stream: run it
        // again. On a punctual run, or after the last try, the steps out of band fail.
        assert!(
            held_s > SERVO_LEAD_S && attempt < ATTEMPTS,
            "{uneven} of {} steps out of band (min {min}, max {max} rad/s; the clock thread \
             held up to {:.1} ms, attempt {attempt})",
            speeds.len(),
            held_s * 1e3
        );
        eprintln!("attempt {attempt}: {uneven} steps out of band on a held clock; again");
    }
}

#[test]
fn a_trajectory_keeps_controller_time_when_the_controller_runs_slow() {
    // Three times slower than real time: a host that played the ramp on its own clock
    // would finish it in a third of the controller's time, at three times the speed.
    let Ramp { speeds, took_s, .. } = run(3.0);
    let nominal = 0.1 / 2.0;
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    eprintln!(
        "3x slow controller: the 2 s ramp took {took_s:.3} s of controller time, mean speed {mean:.4} rad/s"
    );
    assert!((mean - nominal).abs() < 0.05 * nominal, "mean {mean}");
    assert!((1.99..2.6).contains(&took_s), "took {took_s} s");
}
