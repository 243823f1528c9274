//! Fault tests against the fake controller: each leaves the backend stopped with the cautery
//! off and a clear error, without panicking or hanging past its timeout.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_hal::{Arm, Cautery, HalError, MotionStatus};
use carina_ur::UrError;
use carina_ur::digital_out::UrCautery;
use carina_ur::fake::{FakeConfig, model};
use carina_ur::robot::UrRobot;
use carina_ur::rtde::Value;
use carina_ur::rtde::client::RtdeClient;
use carina_ur::script::{self, Command, ProgramParams, ProgramStatus};
use common::*;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Connects, switches the cautery on and starts a 4 s move; returns once it is under way.
fn cutting(f: &carina_ur::fake::FakeController) -> (Arc<UrRobot>, UrCautery, carina_hal::MotionId) {
    let r = robot(f);
    let c = UrCautery::new(Arc::clone(&r), CAUTERY, 24.0);
    c.set_power_w(24.0).unwrap();
    assert_eq!(f.digital_outputs() & 1, 1, "cautery on at the controller");
    let q0 = r.joint_state().unwrap().positions_rad;
    let id = r.send_trajectory(&base_ramp(&q0, 0.2, 4.0)).unwrap();
    assert!(wait_until(Duration::from_secs(2), || (f.q()[0] - q0[0])
        .abs()
        > 0.01));
    (r, c, id)
}

/// Waits until the fake arm is at rest and the cautery output is off.
fn assert_stopped(f: &carina_ur::fake::FakeController, within: Duration) {
    let mut last = f.q();
    let ok = wait_until(within, || {
        std::thread::sleep(Duration::from_millis(50));
        let q = f.q();
        let moved = q
            .iter()
            .zip(&last)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        last = q;
        moved < 1e-6 && f.digital_outputs() & 1 == 0
    });
    assert!(
        ok,
        "arm moving or cautery on: q {:?}, outputs {:#x}",
        f.q(),
        f.digital_outputs()
    );
}

fn faulted_with(r: &UrRobot, id: carina_hal::MotionId, needle: &str) -> String {
    let st = r.motion_status(id).unwrap();
    let MotionStatus::Faulted { reason } = st else {
        panic!("expected Faulted, got {st:?}");
    };
    assert!(reason.contains(needle), "`{reason}` lacks `{needle}`");
    reason
}

#[test]
fn connection_dropped_mid_trajectory() {
    let f = fake();
    let (r, c, id) = cutting(&f);
    let t0 = Instant::now();
    f.drop_connections();
    assert!(
        wait_until(Duration::from_secs(1), || r.fault().is_some()),
        "no fault after the drop"
    );
    assert!(t0.elapsed() < Duration::from_millis(500));
    faulted_with(&r, id, "lost");
    // The host cannot reach the controller any more: the program's watchdog stops the arm and
    // switches the cautery off on its own.
    assert_stopped(&f, Duration::from_secs(2));
    assert_eq!(f.with_model(|s| s.watchdog_trips), 1);
    assert!(matches!(r.joint_state(), Err(HalError::Fault(_))));
    assert!(
        c.set_power_w(24.0).is_err(),
        "cautery switched on after a fault"
    );
}

#[test]
fn protective_stop_raised() {
    let f = fake();
    let (r, c, id) = cutting(&f);
    f.safety_stop(model::SAFETY_PROTECTIVE_STOP);
    assert!(wait_until(Duration::from_secs(1), || r.fault().is_some()));
    faulted_with(&r, id, "PROTECTIVE_STOP");
    assert_stopped(&f, Duration::from_secs(1));
    let q = r.joint_state().unwrap().positions_rad;
    let e = r.send_trajectory(&base_ramp(&q, 0.01, 1.0)).unwrap_err();
    assert!(
        matches!(e, HalError::Fault(ref m) if m.contains("PROTECTIVE_STOP")),
        "{e}"
    );
    assert_eq!(c.power_w().unwrap(), 0.0);
    assert!(c.set_power_w(24.0).is_err());
}

#[test]
fn safeguard_stop_raised() {
    let f = fake();
    let (r, _c, id) = cutting(&f);
    f.safety_stop(model::SAFETY_SAFEGUARD_STOP);
    assert!(wait_until(Duration::from_secs(1), || r.fault().is_some()));
    faulted_with(&r, id, "SAFEGUARD_STOP");
    assert_stopped(&f, Duration::from_secs(1));
}

#[test]
fn packets_delayed_past_the_watchdog() {
    let f = fake();
    let (r, c, id) = cutting(&f);
    f.stall_outputs(Duration::from_millis(600));
    assert!(wait_until(Duration::from_secs(1), || r.fault().is_some()));
    let reason = faulted_with(&r, id, "no state packet");
    assert!(reason.contains("limit 250 ms"), "{reason}");
    // The host's stopj and outputs-low still reach the controller.
    assert_stopped(&f, Duration::from_secs(1));
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(c.power_w().unwrap(), 0.0);
    assert!(r.fault().is_some(), "the fault is latched");
}

#[test]
fn malformed_and_short_packets() {
    for garbage in [
        vec![0u8, 1, b'U'],          // size below the header
        vec![0u8, 6, b'U', 1, 0, 0], // data package for our recipe, cut short
    ] {
        let f = fake();
        let (r, _c, id) = cutting(&f);
        f.inject_rtde_bytes(garbage.clone());
        assert!(
            wait_until(Duration::from_secs(1), || r.fault().is_some()),
            "{garbage:?}"
        );
        let reason = faulted_with(&r, id, "state stream lost");
        assert!(reason.contains("protocol"), "{reason}");
        // Our recipe id is 1; the short package is detected as too short.
        assert_stopped(&f, Duration::from_secs(2));
    }
}

#[test]
fn not_found_recipe_field() {
    let f = fake_with(FakeConfig {
        missing_fields: vec!["actual_TCP_pose".into()],
        ..FakeConfig::default()
    });
    let t0 = Instant::now();
    let e = match UrRobot::connect(link(&f)) {
        Err(e) => e,
        Ok(_) => panic!("connected although a field is missing"),
    };
    assert!(t0.elapsed() < Duration::from_secs(3));
    let m = e.to_string();
    assert!(matches!(e, UrError::Refused(_)), "{m}");
    assert!(m.contains("actual_TCP_pose (NOT_FOUND)"), "{m}");
    assert_eq!(f.digital_outputs(), 0);
    assert_eq!(
        f.with_model(|s| s.runtime_state),
        1,
        "no program was started"
    );
}

#[test]
fn host_going_quiet_stops_the_program() {
    // A raw client plays the host: it starts the program, switches the cautery on, streams a
    // move, then stops heartbeating (as if the host process died).
    let f = fake();
    let mut c = RtdeClient::connect(f.rtde_addr(), Duration::from_secs(1)).unwrap();
    c.negotiate_protocol_version().unwrap();
    let fields = carina_ur::robot::state::input_fields();
    let names: Vec<&str> = fields.iter().map(String::as_str).collect();
    let recipe = c.setup_inputs(&names).unwrap();
    let send = |c: &mut RtdeClient, seq: i32, cmd: Command, hb: i32, q: [f64; 6], on: bool| {
        // movej over 2 s.
        let mut v = vec![
            Value::Int32(seq),
            Value::Int32(cmd as i32),
            Value::Int32(hb),
            Value::Int32(2_000_000),
        ];
        v.extend(q.iter().map(|x| Value::Double(*x)));
        v.extend([
            Value::Uint8(1),
            Value::Uint8(u8::from(on)),
            Value::Uint8(0),
            Value::Uint8(0),
        ]);
        c.send_inputs(&recipe, &v).unwrap();
    };
    send(&mut c, 0, Command::Idle, 0, HOME, false);
    let program = script::control_program(&ProgramParams {
        watchdog: Duration::from_millis(100),
        cautery: CAUTERY,
    });
    script::upload(f.script_addr(), &program, Duration::from_secs(1)).unwrap();
    assert!(wait_until(Duration::from_secs(1), || f
        .with_model(|s| s.runtime_state)
        == 2));
    let mut target = HOME;
    target[0] += 0.5;
    // One movej command (sequence 1), then heartbeats only.
    for hb in 1..=20 {
        send(&mut c, 1, Command::Movej, hb, target, true);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(f.digital_outputs() & 1, 1);
    assert!(f.q()[0] > HOME[0] + 1e-3, "the movej started");
    let quiet = Instant::now();
    // Silence. The watchdog must end the program within ~100 ms.
    assert!(wait_until(Duration::from_secs(1), || f
        .with_model(|s| s.runtime_state)
        != 2));
    let took = quiet.elapsed();
    assert!(took < Duration::from_millis(400), "{took:?}");
    // Not early: the trip is judged on the controller's own clock (its 2 ms steps; in wall
    // time the fake's step loop may run late steps back to back, so ~90 ms of wall time can
    // hold the 100 ms). It trips on the first step past the watchdog.
    let log = f.with_model(|s| s.log.join("\n"));
    let quiet_ms: f64 = log
        .split("no heartbeat for ")
        .nth(1)
        .and_then(|r| r.split(" ms").next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no watchdog trip in the log: {log}"));
    // (The log rounds to whole milliseconds.)
    assert!((100.0..=103.0).contains(&quiet_ms), "{log}");
    assert_eq!(
        f.with_model(|s| s.out_int[script::OUT_STATUS as usize]),
        ProgramStatus::WatchdogStopped as i32
    );
    assert_stopped(&f, Duration::from_secs(1));
    assert!(f.q()[0] < target[0] - 0.05, "stopped short of the target");
}

#[test]
fn foreign_programs_are_refused() {
    let f = fake();
    script::upload(
        f.script_addr(),
        "def prog():\n  movej([0,0,0,0,0,0])\nend\n",
        Duration::from_secs(1),
    )
    .unwrap();
    assert!(wait_until(Duration::from_secs(1), || !f
        .with_model(|s| s.log.is_empty())));
    assert_eq!(f.with_model(|s| s.runtime_state), 1);
    let log = f.with_model(|s| s.log.join("\n"));
    assert!(log.contains("not a carina-ur control program"), "{log}");
    let mut db =
        carina_ur::dashboard::DashboardClient::connect(f.dashboard_addr(), Duration::from_secs(1))
            .unwrap();
    let e = db.play().unwrap_err().to_string();
    assert!(e.contains("Failed to execute: play"), "{e}");
}

#[test]
fn dropping_the_robot_ends_the_program_with_outputs_off() {
    let f = fake();
    let (r, c, _id) = cutting(&f);
    drop(c);
    let t0 = Instant::now();
    drop(r);
    assert!(
        t0.elapsed() < Duration::from_secs(1),
        "drop took {:?}",
        t0.elapsed()
    );
    assert!(wait_until(Duration::from_secs(1), || f
        .with_model(|s| s.runtime_state)
        == 1));
    assert_eq!(
        f.with_model(|s| s.out_int[script::OUT_STATUS as usize]),
        ProgramStatus::Exited as i32
    );
    assert_stopped(&f, Duration::from_secs(1));
}
