//! Joint-limit filtering, 2π representation choice and branch selection.

use carina_core::JointLimits;
use std::f64::consts::TAU;

/// The representation `theta + 2πk` inside `[lower, upper]` nearest to `current`, or `None` if
/// no representation fits. Infinite limits (continuous joints) are allowed.
pub fn nearest_in_limits(theta: f64, current: f64, lower: f64, upper: f64) -> Option<f64> {
    if !(theta.is_finite() && current.is_finite()) {
        return None;
    }
    let k_best = ((current - theta) / TAU).round();
    let mut best: Option<f64> = None;
    if lower.is_finite() && upper.is_finite() {
        let k_lo = ((lower - theta) / TAU).ceil() as i64;
        let k_hi = ((upper - theta) / TAU).floor() as i64;
        for k in k_lo..=k_hi {
            let cand = theta + TAU * k as f64;
            if cand < lower || cand > upper {
                continue;
            }
            if best.is_none_or(|b| (cand - current).abs() < (b - current).abs()) {
                best = Some(cand);
            }
        }
        return best;
    }
    // Half-bounded or unbounded: the nearest representation, moved inside the finite bound.
    let cand = theta + TAU * k_best;
    let cand = if cand < lower {
        theta + TAU * ((lower - theta) / TAU).ceil()
    } else if cand > upper {
        theta + TAU * ((upper - theta) / TAU).floor()
    } else {
        cand
    };
    Some(cand).filter(|c| *c >= lower && *c <= upper)
}

/// Maps every joint of `solution` to its representation within `limits` nearest to
/// `current`; `None` if some joint has no representation within its limits.
pub fn fit_to_limits(
    solution: &[f64; 6],
    current: &[f64; 6],
    limits: &JointLimits,
) -> Option<[f64; 6]> {
    let mut out = [0.0; 6];
    for i in 0..6 {
        out[i] = nearest_in_limits(
            solution[i],
            current[i],
            *limits.lower_rad.get(i)?,
            *limits.upper_rad.get(i)?,
        )?;
    }
    Some(out)
}

/// `Σ w_i (a_i − b_i)²`.
pub fn weighted_distance_sq(a: &[f64; 6], b: &[f64; 6], weights: &[f64; 6]) -> f64 {
    (0..6).map(|i| weights[i] * (a[i] - b[i]).powi(2)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn picks_nearest_representation_within_limits() {
        let two_pi = 2.0 * PI;
        assert!(
            (nearest_in_limits(-0.1, 6.0, -two_pi, two_pi).unwrap() - (-0.1 + TAU)).abs() < 1e-12
        );
        // 0.1 + 2π would be nearer to 6.3 but is outside ±2π.
        assert!((nearest_in_limits(0.1, 6.3, -two_pi, two_pi).unwrap() - 0.1).abs() < 1e-12);
        assert!(
            (nearest_in_limits(0.1, -6.0, -two_pi, two_pi).unwrap() - (0.1 - TAU)).abs() < 1e-12
        );
        // Elbow ±π: 3.0 stays, even if the current value is far.
        assert!((nearest_in_limits(3.0, -3.0, -PI, PI).unwrap() - 3.0).abs() < 1e-12);
        // Nothing fits a narrow window.
        assert!(nearest_in_limits(1.0, 0.0, -0.5, 0.5).is_none());
        // Continuous joint: nearest to current.
        let c = nearest_in_limits(0.1, 100.0, f64::NEG_INFINITY, f64::INFINITY).unwrap();
        assert!((c - 100.0).abs() <= PI);
        assert!(nearest_in_limits(f64::NAN, 0.0, -1.0, 1.0).is_none());
    }
}
