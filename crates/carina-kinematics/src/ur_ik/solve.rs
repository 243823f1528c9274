//! The closed-form inverse kinematics of the UR DH structure (all up to 8 solutions).
//!
//! Derivation (standard DH, `T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`, alpha = [π/2, 0, 0, π/2,
//! −π/2, 0], `a1 = a4 = a5 = a6 = 0`, `d2 = d3 = 0`), for `T = dh0_from_dh6` with rotation columns
//! `x, y, z` and origin `p`:
//!
//! 1. Wrist point (frame 5 origin) `p5 = p − d6 z`. Joints 2–4 are parallel to
//!    `z1 = (sin q1, −cos q1, 0)` and the offsets along it sum to `d4`, so
//!    `p5 · z1 = d4`, i.e. `ρ sin(q1 − φ) = d4` with `ρ, φ` the polar coordinates of `p5`:
//!    `q1 = φ + asin(d4/ρ)` or `φ + π − asin(d4/ρ)` (shoulder branches).
//! 2. `z1` seen from frame 6 is `(sin q5 cos q6, −sin q5 sin q6, cos q5)`, so
//!    `q5 = ± atan2(hypot(x · z1, y · z1), z · z1)` (wrist branches; equivalent to the classic
//!    `± acos((p · z1 − d4)/d6)` but accurate near `sin q5 = 0`) and
//! 3. `q6 = atan2(−(y · z1)/sin q5, (x · z1)/sin q5)`.
//! 4. With q5, q6 known, `x4 = cos q5 cos q6 x − cos q5 sin q6 y − sin q5 z` and
//!    `z4 = −sin q6 x − cos q6 y`; `q2 + q3 + q4 = atan2(x4 · e_z, x4 · x1)` and the frame-4 origin
//!    `p5 − d5 z4`, seen in frame 1, is the tip of a planar 2R arm with links `a2, a3`:
//!    `cos q3 = (u² + v² − a2² − a3²)/(2 a2 a3)`, `q3 = ± acos(…)` (elbow branches),
//!    `q2 = atan2(v, u) − atan2(a3 sin q3, a2 + a3 cos q3)`, `q4 = q234 − q2 − q3`.
//!
//! Singularities and edge cases (no NaN is ever returned):
//! * Shoulder: `ρ < d4` is unreachable (the wrist point is inside the cylinder of radius `d4`
//!   about the base axis); `ρ` within [`REACH_TOL`] (relative) of `d4` is clamped onto it, where
//!   both shoulder branches coincide and the duplicate is removed.
//! * Wrist: `|sin q5| <` [`WRIST_SINGULAR_EPS`] — joints 4 and 6 are aligned and only
//!   `q4 ± q6` is determined; `q6` is taken from the hint (the current joints) and q4 absorbs
//!   the rest, so the pose is still reproduced exactly.
//! * Elbow: `|cos q3|` beyond 1 by less than [`REACH_TOL`] (arm at full extension or fully
//!   folded) is clamped; both elbow branches coincide and the duplicate is removed. Beyond that
//!   the branch is unreachable and skipped.

use super::UrDh;
use carina_core::Pose;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Below this `|sin q5|` the wrist is treated as singular and q6 comes from the hint.
pub const WRIST_SINGULAR_EPS: f64 = 1e-10;
/// Relative tolerance by which a pose may lie beyond the shoulder/elbow reach boundary and still
/// be clamped onto it.
pub const REACH_TOL: f64 = 1e-10;
/// Two solutions closer than this (rad, every joint, modulo 2π) are duplicates.
pub const DUPLICATE_TOL: f64 = 1e-9;

/// Wraps an angle to `[−π, π]`.
pub fn wrap_to_pi(a: f64) -> f64 {
    a - 2.0 * PI * (a / (2.0 * PI)).round()
}

fn clamp_unit(v: f64) -> Option<f64> {
    if v.abs() > 1.0 + REACH_TOL || !v.is_finite() {
        None
    } else {
        Some(v.clamp(-1.0, 1.0))
    }
}

/// All IK solutions (each joint wrapped to `[−π, π]`, duplicates removed) for
/// `dh0_from_dh6`. `hint` supplies q6 at a wrist singularity (and q1 when the wrist point is
/// on the base axis of an arm with `d4 = 0`). An unreachable pose gives an empty vector.
pub fn solve_dh(dh: &UrDh, dh0_from_dh6: &Pose, hint: &[f64; 6]) -> Vec<[f64; 6]> {
    let m = dh0_from_dh6.rotation.to_rotation_matrix().into_inner();
    let (x, y, z) = (
        m.column(0).into_owned(),
        m.column(1).into_owned(),
        m.column(2).into_owned(),
    );
    let p = dh0_from_dh6.translation.vector;
    let p5 = p - dh.d6 * z;
    let rho = p5.x.hypot(p5.y);

    let shoulders = if rho < 1e-12 {
        if dh.d4.abs() > 1e-12 {
            return Vec::new();
        }
        [hint[0], hint[0] + PI]
    } else {
        let Some(ratio) = clamp_unit(dh.d4 / rho) else {
            return Vec::new();
        };
        let phi = p5.y.atan2(p5.x);
        let a = ratio.asin();
        [phi + a, phi + PI - a]
    };

    let mut out: Vec<[f64; 6]> = Vec::with_capacity(8);
    for q1 in shoulders {
        let (s1, c1) = q1.sin_cos();
        // z1 seen from frame 6 is (s5 c6, −s5 s6, c5): q5 from atan2 stays accurate near the
        // wrist singularity, where acos((p · z1 − d4)/d6) would lose half the digits.
        let (xz1, yz1) = (x.x * s1 - x.y * c1, y.x * s1 - y.y * c1);
        let c5_raw = z.x * s1 - z.y * c1;
        let a5 = xz1.hypot(yz1).atan2(c5_raw);
        for q5 in [a5, -a5] {
            let (s5, c5) = q5.sin_cos();
            let q6 = if s5.abs() < WRIST_SINGULAR_EPS {
                hint[5]
            } else {
                (-yz1 * s5.signum()).atan2(xz1 * s5.signum())
            };
            let (s6, c6) = q6.sin_cos();
            let x4 = c5 * c6 * x - c5 * s6 * y - s5 * z;
            let z4 = -s6 * x - c6 * y;
            let q234 = x4.z.atan2(x4.x * c1 + x4.y * s1);
            let v = p5 - dh.d5 * z4 - Vector3::new(0.0, 0.0, dh.d1);
            let (u, w) = (v.x * c1 + v.y * s1, v.z);
            let cos3 = (u * u + w * w - dh.a2 * dh.a2 - dh.a3 * dh.a3) / (2.0 * dh.a2 * dh.a3);
            let Some(c3) = clamp_unit(cos3) else {
                continue;
            };
            let a3 = c3.acos();
            for q3 in [a3, -a3] {
                let s3 = q3.sin();
                let q2 = w.atan2(u) - (dh.a3 * s3).atan2(dh.a2 + dh.a3 * c3);
                let q4 = q234 - q2 - q3;
                let sol = [q1, q2, q3, q4, q5, q6].map(wrap_to_pi);
                if !out.iter().any(|o| same_solution(o, &sol)) {
                    out.push(sol);
                }
            }
        }
    }
    out
}

/// Whether two joint vectors are equal modulo 2π within [`DUPLICATE_TOL`].
pub fn same_solution(a: &[f64; 6], b: &[f64; 6]) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| wrap_to_pi(x - y).abs() < DUPLICATE_TOL)
}

/// Why [`solve_dh`] finds nothing for `dh0_from_dh6` (a human-readable reason), or `None` if
/// it finds solutions.
pub fn unreachable_reason(dh: &UrDh, dh0_from_dh6: &Pose) -> Option<String> {
    if !solve_dh(dh, dh0_from_dh6, &[0.0; 6]).is_empty() {
        return None;
    }
    let m = dh0_from_dh6.rotation.to_rotation_matrix().into_inner();
    let p5 = dh0_from_dh6.translation.vector - dh.d6 * m.column(2).into_owned();
    let rho = p5.x.hypot(p5.y);
    Some(if rho < dh.d4.abs() {
        format!(
            "wrist point is {:.6} m from the base axis, inside the shoulder cylinder of radius d4 = {:.6} m",
            rho, dh.d4
        )
    } else {
        let reach = (dh.a2.abs() + dh.a3.abs()) * 1e3;
        format!(
            "wrist point is beyond the elbow's reach (|a2| + |a3| = {reach:.3} mm) for every shoulder/wrist branch"
        )
    })
}
