//! The conformance suite every backend runs against itself (feature `testing`).
//!
//! Each check takes a device (and the backend's clock) and returns a description of the first
//! broken expectation. A backend's test calls e.g.
//! `conformance::check_arm(&arm, &*clock, &ConformanceConfig::default()).unwrap()`.

use crate::HalError;
use crate::traits::{Arm, Cautery, Clock, Gripper, MotionStatus, RgbdCamera};
use carina_core::{Trajectory, TrajectoryPoint};
use std::time::Duration;

/// Tolerances and timing of the suite.
#[derive(Debug, Clone)]
pub struct ConformanceConfig {
    /// How close the arm must end to a commanded target (rad).
    pub position_tolerance_rad: f64,
    /// Size of the test move of the last joint (rad).
    pub test_move_rad: f64,
    /// Duration of the test move (s).
    pub test_move_duration_s: f64,
    /// How long to wait for a motion to finish beyond its duration.
    pub settle_timeout: Duration,
    /// Polling period while waiting.
    pub poll: Duration,
    /// Power to test the cautery with (W).
    pub test_power_w: f64,
    /// Retraction to test the gripper with (m).
    pub test_retraction_m: f64,
}

impl Default for ConformanceConfig {
    fn default() -> Self {
        Self {
            position_tolerance_rad: 1e-3,
            test_move_rad: 0.05,
            test_move_duration_s: 1.0,
            settle_timeout: Duration::from_secs(5),
            poll: Duration::from_millis(20),
            test_power_w: 24.0,
            test_retraction_m: 0.005,
        }
    }
}

/// A failed expectation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("conformance `{check}`: {message}")]
pub struct ConformanceFailure {
    /// Which check.
    pub check: &'static str,
    /// What went wrong.
    pub message: String,
}

type Outcome = std::result::Result<(), ConformanceFailure>;

fn fail(check: &'static str, message: impl Into<String>) -> ConformanceFailure {
    ConformanceFailure {
        check,
        message: message.into(),
    }
}

fn ok_or<T>(
    check: &'static str,
    r: crate::Result<T>,
) -> std::result::Result<T, ConformanceFailure> {
    r.map_err(|e| fail(check, format!("unexpected error: {e}")))
}

/// A two-sample move of the last joint by `delta` from `q0`, inside the limits.
fn test_move(arm: &dyn Arm, q0: &[f64], cfg: &ConformanceConfig) -> Trajectory {
    let limits = arm.joint_limits();
    let j = q0.len() - 1;
    let up = q0[j] + cfg.test_move_rad <= limits.upper_rad[j];
    let delta = if up {
        cfg.test_move_rad
    } else {
        -cfg.test_move_rad
    };
    let n = 20;
    let points = (0..=n)
        .map(|k| {
            let a = k as f64 / n as f64;
            let mut q = q0.to_vec();
            q[j] += delta * a;
            let mut v = vec![0.0; q0.len()];
            v[j] = delta / cfg.test_move_duration_s;
            TrajectoryPoint {
                time_from_start_s: a * cfg.test_move_duration_s,
                positions_rad: q,
                velocities_rad_per_s: v,
            }
        })
        .collect();
    Trajectory { points }
}

fn wait_terminal(
    arm: &dyn Arm,
    clock: &dyn Clock,
    id: crate::MotionId,
    budget: Duration,
    poll: Duration,
) -> std::result::Result<MotionStatus, ConformanceFailure> {
    let start = clock.now();
    loop {
        let st = ok_or("arm.motion", arm.motion_status(id))?;
        if st.is_terminal() {
            return Ok(st);
        }
        if clock.now() - start > budget {
            return Err(fail(
                "arm.motion",
                format!("motion {id:?} not finished after {budget:?}: {st:?}"),
            ));
        }
        clock.sleep(poll);
    }
}

/// Waits until the arm is at rest: its reported joint speeds, and its motion over one poll,
/// are low enough that it could not move `position_tolerance_rad` in `test_move_duration_s`.
/// Returns its positions then.
fn wait_at_rest(
    arm: &dyn Arm,
    clock: &dyn Clock,
    cfg: &ConformanceConfig,
) -> std::result::Result<Vec<f64>, ConformanceFailure> {
    let rest_rad_per_s = cfg.position_tolerance_rad / cfg.test_move_duration_s;
    let start = clock.now();
    let mut last: Option<Vec<f64>> = None;
    loop {
        let s = ok_or("arm.joint_state", arm.joint_state())?;
        let reported = s.fastest_rad_per_s();
        let seen = last
            .as_ref()
            .map(|q| max_diff(q, &s.positions_rad) / cfg.poll.as_secs_f64());
        if let Some(seen) = seen
            && reported.max(seen) <= rest_rad_per_s
        {
            return Ok(s.positions_rad);
        }
        if clock.now() - start > cfg.settle_timeout {
            return Err(fail(
                "arm.stop",
                format!(
                    "arm still moving ({:.2e} rad/s) {:?} after stop",
                    reported.max(seen.unwrap_or(0.0)),
                    cfg.settle_timeout
                ),
            ));
        }
        last = Some(s.positions_rad);
        clock.sleep(cfg.poll);
    }
}

fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values.map(f64::abs).fold(0.0, f64::max)
}

/// Largest |a_i − b_i| (rad).
fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    max_abs(a.iter().zip(b).map(|(x, y)| x - y))
}

/// Checks an arm: state shape and limits, a small move that finishes at its target, stop,
/// refusal of malformed trajectories and of trajectories not starting at the current state,
/// and unknown motion ids.
pub fn check_arm(arm: &dyn Arm, clock: &dyn Clock, cfg: &ConformanceConfig) -> Outcome {
    let limits = arm.joint_limits();
    limits
        .validate()
        .map_err(|e| fail("arm.limits", e.to_string()))?;
    let s0 = ok_or("arm.joint_state", arm.joint_state())?;
    if s0.positions_rad.len() != limits.dof() || s0.velocities_rad_per_s.len() != limits.dof() {
        return Err(fail(
            "arm.joint_state",
            format!(
                "{} joints reported for a {}-joint arm",
                s0.positions_rad.len(),
                limits.dof()
            ),
        ));
    }
    if let Some((_, name)) = limits.position_violation(&s0.positions_rad) {
        return Err(fail(
            "arm.joint_state",
            format!("joint `{name}` starts outside its limits"),
        ));
    }

    // A move that completes at its target.
    let traj = test_move(arm, &s0.positions_rad, cfg);
    let target = traj
        .points
        .last()
        .map(|p| p.positions_rad.clone())
        .unwrap_or_default();
    let id = ok_or("arm.send_trajectory", arm.send_trajectory(&traj))?;
    let budget = Duration::from_secs_f64(cfg.test_move_duration_s) + cfg.settle_timeout;
    let st = wait_terminal(arm, clock, id, budget, cfg.poll)?;
    if st != MotionStatus::Succeeded {
        return Err(fail(
            "arm.motion",
            format!("expected Succeeded, got {st:?}"),
        ));
    }
    let s1 = ok_or("arm.joint_state", arm.joint_state())?;
    let err = max_diff(&s1.positions_rad, &target);
    if err > cfg.position_tolerance_rad {
        return Err(fail(
            "arm.motion",
            format!(
                "ended {err:.2e} rad from the target (tolerance {:.1e})",
                cfg.position_tolerance_rad
            ),
        ));
    }
    if s1.timestamp_s < s0.timestamp_s {
        return Err(fail("arm.joint_state", "timestamps go backwards"));
    }

    // Stop mid-motion: status Stopped and the arm stays put.
    let back = test_move(
        arm,
        &s1.positions_rad,
        &ConformanceConfig {
            test_move_rad: -cfg.test_move_rad,
            ..cfg.clone()
        },
    );
    let id2 = ok_or("arm.send_trajectory", arm.send_trajectory(&back))?;
    clock.sleep(Duration::from_secs_f64(cfg.test_move_duration_s * 0.3));
    ok_or("arm.stop", arm.stop())?;
    let st2 = wait_terminal(arm, clock, id2, cfg.settle_timeout, cfg.poll)?;
    if st2 != MotionStatus::Stopped {
        return Err(fail(
            "arm.stop",
            format!("expected Stopped after stop(), got {st2:?}"),
        ));
    }
    // A real arm decelerates after stop (UR: stopj); what it must not do is move again.
    let q_stop = wait_at_rest(arm, clock, cfg)?;
    // Stopped at 30 % of the move, it must come to rest well short of the move's end.
    let j = q_stop.len() - 1;
    let planned_rad = back.points.last().map_or(0.0, |p| p.positions_rad[j]) - s1.positions_rad[j];
    let covered = (q_stop[j] - s1.positions_rad[j]) / planned_rad;
    if covered > 0.75 {
        return Err(fail(
            "arm.stop",
            format!(
                "arm went on to {:.0} % of the move after stop at 30 %",
                covered * 100.0
            ),
        ));
    }
    clock.sleep(Duration::from_secs_f64(cfg.test_move_duration_s));
    let q_later = ok_or("arm.joint_state", arm.joint_state())?.positions_rad;
    let drift = max_diff(&q_stop, &q_later);
    if drift > cfg.position_tolerance_rad {
        return Err(fail(
            "arm.stop",
            format!("arm kept moving {drift:.2e} rad after stop"),
        ));
    }
    ok_or("arm.stop", arm.stop()).map_err(|_| fail("arm.stop", "stop() is not idempotent"))?;

    // Malformed trajectories are refused.
    let mut wrong_dof = test_move(arm, &q_later, cfg);
    for p in &mut wrong_dof.points {
        p.positions_rad.pop();
        p.velocities_rad_per_s.pop();
    }
    if arm.send_trajectory(&wrong_dof).is_ok() {
        return Err(fail(
            "arm.refuse",
            "accepted a trajectory with the wrong number of joints",
        ));
    }
    if arm.send_trajectory(&Trajectory::default()).is_ok() {
        return Err(fail("arm.refuse", "accepted an empty trajectory"));
    }
    let mut far = test_move(arm, &q_later, cfg);
    let j = 0;
    let shift = if q_later[j] + 0.5 < limits.upper_rad[j] {
        0.5
    } else {
        -0.5
    };
    for p in &mut far.points {
        p.positions_rad[j] += shift;
    }
    if arm.send_trajectory(&far).is_ok() {
        return Err(fail(
            "arm.refuse",
            "accepted a trajectory starting 0.5 rad away from the arm",
        ));
    }
    let mut nan = test_move(arm, &q_later, cfg);
    nan.points[1].positions_rad[0] = f64::NAN;
    if arm.send_trajectory(&nan).is_ok() {
        return Err(fail("arm.refuse", "accepted a trajectory with NaN"));
    }
    match arm.motion_status(crate::MotionId(u64::MAX)) {
        Err(HalError::UnknownMotion(_)) => Ok(()),
        other => Err(fail(
            "arm.unknown_motion",
            format!("expected UnknownMotion, got {other:?}"),
        )),
    }
}

/// Checks a camera: a capture with valid intrinsics, matching buffers, a finite pose and at
/// least one valid depth pixel.
pub fn check_camera(camera: &dyn RgbdCamera) -> Outcome {
    let f = ok_or("camera.capture", camera.capture())?;
    f.intrinsics
        .validate()
        .map_err(|e| fail("camera.intrinsics", e.to_string()))?;
    let n = f.intrinsics.pixel_count();
    if f.color.len() != n || f.depth_m.len() != n {
        return Err(fail(
            "camera.buffers",
            format!(
                "{} colour / {} depth entries for {n} pixels",
                f.color.len(),
                f.depth_m.len()
            ),
        ));
    }
    let m = f.world_from_camera.to_homogeneous();
    if m.iter().any(|v| !v.is_finite()) {
        return Err(fail("camera.pose", "world_from_camera is not finite"));
    }
    if f.valid_depth_count() == 0 {
        return Err(fail("camera.depth", "no valid depth pixel"));
    }
    if f.depth_m.iter().any(|d| d.is_finite() && *d <= 0.0) {
        return Err(fail("camera.depth", "non-positive depth must be NaN"));
    }
    Ok(())
}

/// Checks a cautery: starts off, takes a power, refuses negative/NaN/absurd values without
/// changing the output, and switches off.
pub fn check_cautery(cautery: &dyn Cautery, cfg: &ConformanceConfig) -> Outcome {
    if ok_or("cautery.power_w", cautery.power_w())? != 0.0 {
        return Err(fail("cautery.initial", "cautery must start off"));
    }
    ok_or("cautery.set_power_w", cautery.set_power_w(cfg.test_power_w))?;
    if ok_or("cautery.power_w", cautery.power_w())? != cfg.test_power_w {
        return Err(fail("cautery.set_power_w", "power read back differs"));
    }
    for bad in [-1.0, f64::NAN, f64::INFINITY, 1e6] {
        if cautery.set_power_w(bad).is_ok() {
            return Err(fail("cautery.refuse", format!("accepted {bad} W")));
        }
    }
    if ok_or("cautery.power_w", cautery.power_w())? != cfg.test_power_w {
        return Err(fail(
            "cautery.refuse",
            "a refused command changed the output",
        ));
    }
    ok_or("cautery.off", cautery.set_power_w(0.0))?;
    if ok_or("cautery.power_w", cautery.power_w())? != 0.0 {
        return Err(fail("cautery.off", "cautery did not switch off"));
    }
    Ok(())
}

/// Checks a gripper: a retraction adds up, releasing returns, and NaN or beyond-travel
/// commands are refused.
pub fn check_gripper(gripper: &dyn Gripper, cfg: &ConformanceConfig) -> Outcome {
    let r0 = ok_or("gripper.retraction_m", gripper.retraction_m())?;
    ok_or(
        "gripper.retract_m",
        gripper.retract_m(cfg.test_retraction_m),
    )?;
    let r1 = ok_or("gripper.retraction_m", gripper.retraction_m())?;
    if (r1 - r0 - cfg.test_retraction_m).abs() > 1e-9 {
        return Err(fail(
            "gripper.retract_m",
            format!(
                "retracted {} m for {} m commanded",
                r1 - r0,
                cfg.test_retraction_m
            ),
        ));
    }
    for bad in [f64::NAN, 10.0] {
        if gripper.retract_m(bad).is_ok() {
            return Err(fail("gripper.refuse", format!("accepted {bad} m")));
        }
    }
    ok_or("gripper.release", gripper.retract_m(-cfg.test_retraction_m))?;
    let r2 = ok_or("gripper.retraction_m", gripper.retraction_m())?;
    if (r2 - r0).abs() > 1e-9 {
        return Err(fail("gripper.release", "did not return after release"));
    }
    Ok(())
}

/// Checks a clock: monotonic, and `sleep(d)` advances `now` by at least `d`.
pub fn check_clock(clock: &dyn Clock) -> Outcome {
    let t0 = clock.now();
    let d = Duration::from_millis(50);
    clock.sleep(d);
    let t1 = clock.now();
    if t1 < t0 + d {
        return Err(fail(
            "clock.sleep",
            format!("slept {:?} for {d:?}", t1 - t0),
        ));
    }
    if clock.now() < t1 {
        return Err(fail("clock.monotonic", "time went backwards"));
    }
    Ok(())
}
