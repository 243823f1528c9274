//! What a scripted run writes: `summary.json`, `cycles.csv`, and captures.

use anyhow::{Context, Result};
use nalgebra::Point3;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// One row of `cycles.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct CycleRow {
    /// Cycle index (0-based).
    pub cycle: usize,
    /// Position of the cut along the airway (mm, trachea frame).
    pub x_mm: f64,
    /// Time the cautery was on (s).
    pub energized_s: f64,
    /// Worst distance of the actual tip from the planned path while energized (mm).
    pub max_path_error_mm: f64,
    /// Valid depth pixels in the capture taken before the cut.
    pub valid_depth_px: usize,
    /// Tumor volume removed so far (% of the pre-procedure tumor volume).
    pub tumor_volume_removed_pct: f64,
}

/// The run's `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary<O: Serialize> {
    /// Scene name.
    pub scene: String,
    /// Scene file.
    pub scene_file: String,
    /// Master seed.
    pub seed: u64,
    /// How the cut paths were planned.
    pub planning: &'static str,
    /// True when every planned cut ran; false for a run that stopped early (then `error` says
    /// why, and the metrics describe the tissue as the run left it).
    pub completed: bool,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    /// Cuts planned.
    pub cuts_planned: usize,
    /// Cuts executed.
    pub cuts: usize,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Outcome metrics (tissue ground truth).
    pub outcome: O,
    /// Worst path-tracking error over all cuts (mm).
    pub max_path_error_mm: f64,
    /// Faults and safety events the backend reported.
    pub events: Vec<String>,
}

/// Distance from `p` to the polyline `path` (m).
pub fn distance_to_polyline(p: &Point3<f64>, path: &[Point3<f64>]) -> f64 {
    path.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let ab = b - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-30)).clamp(0.0, 1.0);
            (p - (a + ab * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Writes `rows` as CSV with a header.
pub fn write_cycles_csv(path: &Path, rows: &[CycleRow]) -> Result<()> {
    let mut f =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    writeln!(
        f,
        "cycle,x_mm,energized_s,max_path_error_mm,valid_depth_px,tumor_volume_removed_pct"
    )?;
    for r in rows {
        writeln!(
            f,
            "{},{:.3},{:.3},{:.4},{},{:.2}",
            r.cycle,
            r.x_mm,
            r.energized_s,
            r.max_path_error_mm,
            r.valid_depth_px,
            r.tumor_volume_removed_pct
        )?;
    }
    Ok(())
}

/// Writes `value` as pretty JSON.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyline_distance() {
        let path = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ];
        assert!((distance_to_polyline(&Point3::new(0.5, 0.2, 0.0), &path) - 0.2).abs() < 1e-12);
        assert!((distance_to_polyline(&Point3::new(1.3, 0.5, 0.0), &path) - 0.3).abs() < 1e-12);
        assert!((distance_to_polyline(&Point3::new(-1.0, 0.0, 0.0), &path) - 1.0).abs() < 1e-12);
    }
}
