//! Where the cuts go along the airway and how far they reach across it.

use crate::fit::surface_domain;
use crate::{PlannerError, Result, TumorExtent};
use carina_surface::FittedSurface;
use serde::{Deserialize, Serialize};

/// Distance of the first cut from the tumor's gripper-side (+x) end: the jaws hold the tumor
/// there (grip point 1 mm outside, jaws 6 mm thick) and the kerf is ~1 mm in radius (m).
pub const JAW_CLEARANCE_M: f64 = 0.004;
/// Margin of the cut beyond the tumor's sides (m).
pub const SIDE_MARGIN_M: f64 = 0.002;
/// Steepest cross-airway slope `|∂z/∂y|` of the fitted surface a cut climbs (tan 50°). The
/// offset is vertical, so on a wall of slope angle θ the tip clears it by only `offset · cos θ`
/// (0.64 mm of a 1 mm offset at 50°); and a half-pipe's walls turn vertical at its rim, where a
/// polynomial fit bends away from them (poly55 on a 10 mm half-pipe: 0.05 mm off at 50°,
/// 0.3 mm at 64°).
pub const MAX_CROSS_SLOPE: f64 = 1.191_753_6;
/// Spacing of the samples [`CutSchedule::clip_to_slope`] checks along y (m).
const SLOPE_STEP_M: f64 = 2.5e-4;

/// The cut schedule: one x per cut (in cutting order) and the y range every cut spans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CutSchedule {
    /// Position of each cut along the airway (m, trachea frame), first cut first.
    pub x_m: Vec<f64>,
    /// Left end of every cut (m).
    pub y_min_m: f64,
    /// Right end of every cut (m).
    pub y_max_m: f64,
}

/// The paper's schedule: `cuts` paths shifted by `L/cuts` (L the tumor's length along x) from
/// one to the next, the first [`JAW_CLEARANCE_M`] inside the tumor's +x end (the gripper holds
/// it), none past the tumor's −x end; across y over the tumor's width plus [`SIDE_MARGIN_M`]
/// each side, clipped to the surface's domain and to where the surface's cross slope stays
/// under [`MAX_CROSS_SLOPE`] along every cut.
///
/// Errors: `cuts == 0`, a tumor no longer than the jaw clearance, a cut outside the surface's
/// x domain, or no y range left after clipping.
pub fn cut_schedule(
    extent: &TumorExtent,
    cuts: u32,
    surface: &FittedSurface,
) -> Result<CutSchedule> {
    const CTX: &str = "cut_schedule";
    if cuts == 0 {
        return Err(PlannerError::invalid(CTX, "cuts", "must be at least 1"));
    }
    let e = extent;
    if ![e.x_min_m, e.x_max_m, e.y_min_m, e.y_max_m]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(PlannerError::invalid(
            CTX,
            "extent",
            format!("not finite: {e:?}"),
        ));
    }
    let length = extent.length_m();
    if !(length > JAW_CLEARANCE_M) {
        return Err(PlannerError::invalid(
            CTX,
            "extent",
            format!(
                "tumor length {:.2} mm must exceed the jaw clearance {:.1} mm",
                length * 1e3,
                JAW_CLEARANCE_M * 1e3
            ),
        ));
    }
    let step = length / f64::from(cuts);
    let first = extent.x_max_m - JAW_CLEARANCE_M;
    let x_m: Vec<f64> = (0..cuts)
        .map(|i| (first - f64::from(i) * step).max(extent.x_min_m))
        .collect();
    let (lo, hi) = surface_domain(surface);
    for (index, &x) in x_m.iter().enumerate() {
        if !(x >= lo[0] && x <= hi[0]) {
            return Err(PlannerError::OutsideDomain {
                index,
                x_m: x,
                lo_m: lo[0],
                hi_m: hi[0],
            });
        }
    }
    let schedule = CutSchedule {
        x_m,
        y_min_m: (extent.y_min_m - SIDE_MARGIN_M).max(lo[1]),
        y_max_m: (extent.y_max_m + SIDE_MARGIN_M).min(hi[1]),
    };
    schedule.clip_to_slope(surface)
}

impl CutSchedule {
    /// Shrinks the y range, walking out from its middle, to where `|∂P/∂y| ≤ MAX_CROSS_SLOPE`
    /// on every cut's line. Errors when nothing is left.
    pub fn clip_to_slope(mut self, surface: &FittedSurface) -> Result<Self> {
        let mid = 0.5 * (self.y_min_m + self.y_max_m);
        let steep = |y: f64| {
            self.x_m
                .iter()
                .any(|&x| !(surface.gradient(x, y)[1].abs() <= MAX_CROSS_SLOPE))
        };
        let none_left = |s: &Self| {
            PlannerError::invalid(
                "cut_schedule",
                "y range",
                format!(
                    "no cut width left: y in [{:.4}, {:.4}] m after clipping to the surface domain and slope",
                    s.y_min_m, s.y_max_m
                ),
            )
        };
        if !(self.y_max_m > self.y_min_m) || steep(mid) {
            return Err(none_left(&self));
        }
        let n = ((0.5 * (self.y_max_m - self.y_min_m)) / SLOPE_STEP_M).ceil() as usize;
        let (lo, hi) = (self.y_min_m, self.y_max_m);
        for k in 1..=n {
            let y = (mid - k as f64 * SLOPE_STEP_M).max(lo);
            if steep(y) {
                self.y_min_m = y + SLOPE_STEP_M;
                break;
            }
        }
        for k in 1..=n {
            let y = (mid + k as f64 * SLOPE_STEP_M).min(hi);
            if steep(y) {
                self.y_max_m = y - SLOPE_STEP_M;
                break;
            }
        }
        if !(self.y_max_m > self.y_min_m) {
            return Err(none_left(&self));
        }
        Ok(self)
    }
}
