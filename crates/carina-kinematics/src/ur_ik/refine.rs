//! Solutions on a chain that is close to, but not exactly, the UR DH structure (a calibrated
//! arm), from the closed form of the nominal one.
//!
//! [`solve_on_chain`] first moves each nominal branch by a fixed-point iteration on the
//! closed form: with `E(q) = nominal(q)⁻¹ · chain(q)` (the calibration's small, smooth effect
//! at the flange), `chain(q) = T` is `nominal(q) = T · E(q)⁻¹`, so `q ← closed form of
//! T · E(q)⁻¹` on the same branch. Each step is the exact analytic solution, which stays well
//! behaved where the Jacobian is not (near the wrist singularity, a millimetre of calibration
//! turns joints 4 and 6 by tenths of a radian). [`refine_on_chain`] (Newton's method on the
//! chain's own FK and Jacobian) then removes the last error.

use crate::chain::SerialChain;
use crate::ur_ik::UrIk;
use crate::ur_ik::select::weighted_distance_sq;
use carina_core::Pose;
use nalgebra::{Matrix6, Vector6};

/// Fixed-point steps on the closed form before Newton's polish.
pub const FIXED_POINT_STEPS: usize = 8;

/// The closed-form branch `start` of `nominal`, moved onto `chain` (see the module docs);
/// `None` when it does not converge there.
pub fn solve_on_chain(
    nominal: &UrIk,
    chain: &SerialChain,
    base_from_flange: &Pose,
    start: &[f64; 6],
) -> Option<[f64; 6]> {
    let mut q = *start;
    for _ in 0..FIXED_POINT_STEPS {
        let actual = chain.fk(&q);
        if pose_error(base_from_flange, &actual).amax() <= REFINE_ACCEPT {
            break;
        }
        let e = nominal.fk(&q).inverse() * actual;
        let target = base_from_flange * e.inverse();
        // Stay on the branch: the elbow (sign of sin q3) and the wrist (sign of sin q5) decide
        // it, the nearest joints among those on it the shoulder.
        let branch = |s: &[f64; 6]| (s[2].sin() >= 0.0, s[4].sin() >= 0.0);
        let candidates = nominal.solve(&target, &q);
        let nearest = |same_branch: bool| {
            candidates
                .iter()
                .filter(|s| !same_branch || branch(s) == branch(&q))
                .map(|s| (weighted_distance_sq(&unwrap_near(s, &q), &q, &[1.0; 6]), *s))
                .min_by(|a, b| a.0.total_cmp(&b.0))
        };
        let next = nearest(true).or_else(|| nearest(false))?;
        q = unwrap_near(&next.1, &q);
    }
    refine_on_chain(chain, base_from_flange, &q)
}

/// `s` with each joint moved by whole turns to the value nearest `near`.
fn unwrap_near(s: &[f64; 6], near: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| near[i] + crate::ur_ik::wrap_to_pi(s[i] - near[i]))
}

/// Convergence tolerance on the flange pose (m for position, rad for orientation).
pub const REFINE_TOL: f64 = 1e-12;

/// Most Newton steps; a calibration moves the solution by millirad, so a well-conditioned
/// solution converges quadratically in 2–4.
pub const REFINE_MAX_STEPS: usize = 20;

/// The flange-pose error at which a solution still counts as found (m / rad), for the last
/// digits the iteration cannot remove.
pub const REFINE_ACCEPT: f64 = 1e-9;

/// Joints `q` near `q0` with `chain.fk(q) = base_from_flange`, or `None` when Newton's method
/// does not converge there (a singular Jacobian: the nominal solution sits at a singularity).
pub fn refine_on_chain(
    chain: &SerialChain,
    base_from_flange: &Pose,
    q0: &[f64; 6],
) -> Option<[f64; 6]> {
    let mut q = *q0;
    let mut err = f64::INFINITY;
    for _ in 0..REFINE_MAX_STEPS {
        let e = pose_error(base_from_flange, &chain.fk(&q));
        err = e.amax();
        if err <= REFINE_TOL {
            break;
        }
        let j: Matrix6<f64> = chain.jacobian(&q).ok()?.fixed_columns::<6>(0).into_owned();
        let dq = j.lu().solve(&e)?;
        if !dq.iter().all(|v| v.is_finite()) {
            return None;
        }
        for (qi, d) in q.iter_mut().zip(dq.iter()) {
            *qi += d;
        }
    }
    if err > REFINE_TOL {
        err = pose_error(base_from_flange, &chain.fk(&q)).amax();
    }
    (err <= REFINE_ACCEPT).then_some(q)
}

/// `[target − actual position; rotation vector of target · actual⁻¹]` in the base frame:
/// the twist the geometric Jacobian maps joint steps to.
fn pose_error(target: &Pose, actual: &Pose) -> Vector6<f64> {
    let dp = target.translation.vector - actual.translation.vector;
    let dr = (target.rotation * actual.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}
