//! Time parameterization: joint-space waypoint trajectories and Cartesian straight lines.

mod cartesian;
mod joint;

pub use cartesian::{CartesianLineSpec, cartesian_line};
pub use joint::{SegmentProfile, joint_trajectory};

use crate::{KinematicsError, Result};

/// Upper bound on the number of samples one trajectory may have.
pub const MAX_SAMPLES: usize = 10_000_000;

/// Sample times `0, dt, 2 dt, …` strictly below `duration_s`, then `duration_s` itself.
pub(crate) fn sample_times(context: &str, duration_s: f64, dt_s: f64) -> Result<Vec<f64>> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(KinematicsError::invalid(
            context,
            "dt_s",
            format!("{dt_s} must be finite and > 0"),
        ));
    }
    if !(duration_s.is_finite() && duration_s >= 0.0) {
        return Err(KinematicsError::invalid(
            context,
            "duration_s",
            format!("{duration_s} must be finite and ≥ 0"),
        ));
    }
    let n = (duration_s / dt_s).ceil();
    if n > MAX_SAMPLES as f64 {
        return Err(KinematicsError::invalid(
            context,
            "dt_s",
            format!("{duration_s:.3} s at dt = {dt_s} s needs more than {MAX_SAMPLES} samples"),
        ));
    }
    let mut times: Vec<f64> = (0..n as usize)
        .map(|k| k as f64 * dt_s)
        .filter(|t| *t < duration_s - 1e-12 * dt_s.max(1.0))
        .collect();
    if times.is_empty() || duration_s > 0.0 {
        times.push(duration_s);
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_times_end_exactly_at_duration() {
        let t = sample_times("t", 1.0, 0.3).unwrap();
        assert_eq!(t.len(), 5);
        assert_eq!(*t.last().unwrap(), 1.0);
        let t = sample_times("t", 0.9, 0.3).unwrap();
        assert_eq!(t.len(), 4, "{t:?}");
        assert_eq!(sample_times("t", 0.0, 0.1).unwrap(), vec![0.0]);
        assert!(sample_times("t", 1.0, 0.0).is_err());
        assert!(sample_times("t", 1e9, 1e-6).is_err());
    }
}
