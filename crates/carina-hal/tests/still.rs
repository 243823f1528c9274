//! `sequence::wait_until_still`: a capture that measures the tool waits until the arm has
//! stopped creeping, and says so when it does not.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::{JointLimits, JointState, Trajectory};
use carina_hal::dummy::ManualClock;
use carina_hal::sequence::{POLL, STILL_SPEED_RAD_PER_S, STILL_TIMEOUT, wait_until_still};
use carina_hal::{Arm, Clock, HalError, Interrupt, MotionId, MotionStatus, Result};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// An arm creeping onto its target: joint speed `v0·exp(-t/τ)` in clock time (never still
/// when `tau_s` is infinite).
struct Creeping {
    clock: Arc<ManualClock>,
    v0_rad_per_s: f64,
    tau_s: f64,
    stopped: AtomicBool,
}

impl Creeping {
    fn speed(&self, t_s: f64) -> f64 {
        self.v0_rad_per_s * (-t_s / self.tau_s).exp()
    }
}

impl Arm for Creeping {
    fn name(&self) -> &str {
        "creeping"
    }
    fn joint_limits(&self) -> JointLimits {
        unimplemented!("not used")
    }
    fn joint_state(&self) -> Result<JointState> {
        let t = self.clock.now().as_secs_f64();
        let mut s = JointState::at_rest(vec![0.0; 2], t);
        s.velocities_rad_per_s = vec![0.1 * self.speed(t), -self.speed(t)];
        Ok(s)
    }
    fn send_trajectory(&self, _: &Trajectory) -> Result<MotionId> {
        unimplemented!("not used")
    }
    fn motion_status(&self, _: MotionId) -> Result<MotionStatus> {
        unimplemented!("not used")
    }
    fn stop(&self) -> Result<()> {
        self.stopped.store(true, Ordering::SeqCst);
        Ok(())
    }
}

fn creeping(v0_rad_per_s: f64, tau_s: f64) -> (Arc<ManualClock>, Creeping) {
    let clock = Arc::new(ManualClock::new());
    let arm = Creeping {
        clock: Arc::clone(&clock),
        v0_rad_per_s,
        tau_s,
        stopped: AtomicBool::new(false),
    };
    (clock, arm)
}

#[test]
fn it_returns_the_first_state_read_once_the_fastest_joint_is_still() {
    // 1.7e-2 rad/s decaying over 20 ms (what the rehearsal's UR10e does as its tool-check
    // motion "succeeds"): still after τ·ln(v0 / v_still) = 103 ms.
    let (clock, arm) = creeping(1.7e-2, 0.02);
    let s = wait_until_still(&arm, clock.as_ref(), &Interrupt::default()).unwrap();
    let t = s.timestamp_s;
    let expected = 0.02 * (1.7e-2 / STILL_SPEED_RAD_PER_S).ln();
    assert!(
        t >= expected && t < expected + POLL.as_secs_f64(),
        "{t} s, expected {expected}"
    );
    assert!(arm.speed(t) <= STILL_SPEED_RAD_PER_S);
    assert!(arm.speed(t - POLL.as_secs_f64()) > STILL_SPEED_RAD_PER_S);
    assert!(!arm.stopped.load(Ordering::SeqCst));
    // An arm already still: no wait at all.
    let (clock, arm) = creeping(0.5 * STILL_SPEED_RAD_PER_S, 0.02);
    assert_eq!(
        wait_until_still(&arm, clock.as_ref(), &Interrupt::default())
            .unwrap()
            .timestamp_s,
        0.0
    );
}

#[test]
fn an_arm_that_keeps_moving_is_a_timeout_naming_it_and_its_speed() {
    let (clock, arm) = creeping(1e-3, f64::INFINITY);
    let e = wait_until_still(&arm, clock.as_ref(), &Interrupt::default()).unwrap_err();
    assert!(matches!(e, HalError::Timeout(_)), "{e}");
    let t = e.to_string();
    assert!(t.contains("creeping") && t.contains("1.00e-3 rad/s"), "{t}");
    assert!(clock.now() > STILL_TIMEOUT);
    assert!(clock.now() < STILL_TIMEOUT + 2 * POLL);
}

#[test]
fn a_stop_request_stops_the_arm_instead_of_waiting() {
    let (clock, arm) = creeping(1e-3, f64::INFINITY);
    let stop = Interrupt::default();
    stop.raise();
    let e = wait_until_still(&arm, clock.as_ref(), &stop).unwrap_err();
    assert!(matches!(e, HalError::Interrupted(_)), "{e}");
    assert!(arm.stopped.load(Ordering::SeqCst));
}
