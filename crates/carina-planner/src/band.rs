//! One cycle's cut: passes across the airway whose kerf floor keeps the clearance above the
//! fitted wall, spaced so that the kerfs together undercut the band the cycle owns.
//!
//! # Geometry
//! The electrode cuts a kerf of radius `r_k` ([`carina_core::KerfModel`] at the planned power
//! and speed) around its energized segment, which runs from the tip back along the electrode
//! for the active length, up and toward −x (the handle leans away from the gripper by the
//! pitch). The lowest point of the kerf is `r_k` below the tip, so a tip placed
//! `offset + r_k` from the fitted surface along its normal puts the kerf floor exactly
//! `offset` clear of the wall ([`tip_over`]). Two passes `s` apart leave a ridge of height
//! `h = r_k − √(r_k² − s²/4)` between their floors; [`pass_spacing_m`] inverts that for the
//! allowed scallop height, so the kerfs of neighbouring passes overlap into one undercut.
//!
//! # The width of a pass
//! A pass runs across the tumor's width plus [`SIDE_MARGIN_M`] each side, and stops where its
//! tip would leave the fitted surface's domain, rise above the tumor's top (there is nothing
//! to cut higher) or break the clearance rule ([`check_clearance`]).

use crate::fit::surface_domain;
use crate::{PlannedPath, PlannerError, Result, TumorExtent};
use carina_surface::FittedSurface;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Distance of the first pass from the tumor's gripper-side (+x) end: the jaws hold the tumor
/// there (grip point 1 mm outside, jaws 6 mm long) and the kerf is ~1 mm in radius (m).
pub const JAW_CLEARANCE_M: f64 = 0.004;
/// Margin of a pass beyond the tumor's sides (m).
pub const SIDE_MARGIN_M: f64 = 0.002;
/// Spacing of the samples along a pass (m).
pub const PASS_STEP_M: f64 = 0.0005;
/// Tolerance of the clearance rule (m): the tips are placed exactly; between two tips the
/// straight chord the tool follows sags toward a concave wall by `s²/8R` (6 µm for tips
/// 0.5 mm apart on a 5 mm radius), and the distance search rounds.
const CLEARANCE_TOL_M: f64 = 1e-5;
/// Cell of the fit-trust map (m).
const TRUST_CELL_M: f64 = 0.001;
/// Fewest fitted points in a cell for its bias to count.
const TRUST_MIN_POINTS: usize = 5;
/// Share of the offset a local fit bias may take before the pass stops there: a polynomial
/// bends away from a half-pipe's walls as they steepen toward the rims, and there the rule,
/// which can only see the fit, would let the kerf closer to the true wall than the offset.
pub const FIT_TRUST_SHARE: f64 = 0.25;

/// Where the fitted surface may be trusted: the median signed normal residual of the points it
/// was fitted to, in cells [`TRUST_CELL_M`] wide. Noise and a minority of stray points (tumor
/// pixels leaked into the trachea mask at the tumor's edge) leave the median alone; what it
/// shows is the fit's own bias there. Cells without points (under the tumor, where the fit
/// interpolates the hole) have no say.
#[derive(Debug, Clone, PartialEq)]
pub struct FitTrust {
    origin_m: [f64; 2],
    nx: usize,
    ny: usize,
    /// Per cell: its median normal residual (m), `NaN` with too few points.
    median_m: Vec<f64>,
}

impl FitTrust {
    /// The bias map of `surface` over `points` (the cloud it was fitted to; empty = trust
    /// everywhere).
    pub fn new(surface: &FittedSurface, points: &[Point3<f64>]) -> Self {
        let (lo, hi) = surface_domain(surface);
        let nx = (((hi[0] - lo[0]) / TRUST_CELL_M).ceil() as usize).max(1);
        let ny = (((hi[1] - lo[1]) / TRUST_CELL_M).ceil() as usize).max(1);
        let mut t = Self {
            origin_m: lo,
            nx,
            ny,
            median_m: Vec::new(),
        };
        let mut cells: Vec<Vec<f64>> = vec![Vec::new(); nx * ny];
        for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            if let Some(c) = t.cell(p.x, p.y) {
                let g = surface.gradient(p.x, p.y);
                let normal =
                    (p.z - surface.eval(p.x, p.y)) / (1.0 + g[0] * g[0] + g[1] * g[1]).sqrt();
                cells[c].push(normal);
            }
        }
        t.median_m = cells
            .into_iter()
            .map(|mut v| {
                if v.len() < TRUST_MIN_POINTS {
                    return f64::NAN;
                }
                v.sort_by(f64::total_cmp);
                let m = v.len() / 2;
                if v.len() % 2 == 1 {
                    v[m]
                } else {
                    0.5 * (v[m - 1] + v[m])
                }
            })
            .collect();
        t
    }

    fn cell(&self, x: f64, y: f64) -> Option<usize> {
        let i = ((x - self.origin_m[0]) / TRUST_CELL_M).floor();
        let j = ((y - self.origin_m[1]) / TRUST_CELL_M).floor();
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.nx && (j as usize) < self.ny)
            .then(|| j as usize * self.nx + i as usize)
    }

    /// The fit's median normal bias over `(x, y)` (m; positive: the points lie above the fit),
    /// `None` where too few points say.
    pub fn bias_m(&self, x: f64, y: f64) -> Option<f64> {
        let b = *self.median_m.get(self.cell(x, y)?)?;
        b.is_finite().then_some(b)
    }
}

/// The electrode as the planner needs it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CutTool {
    /// Kerf radius at the planned power and speed (m).
    pub kerf_radius_m: f64,
    /// Energized length from the tip back along the electrode (m).
    pub active_length_m: f64,
    /// Pitch of the electrode from vertical, handle toward −x (rad).
    pub pitch_rad: f64,
}

impl CutTool {
    /// Unit vector from the tip back along the electrode (toward the handle), trachea frame.
    pub fn back_axis(&self) -> Vector3<f64> {
        Vector3::new(-self.pitch_rad.sin(), 0.0, self.pitch_rad.cos())
    }
}

/// The spacing of neighbouring passes that leaves a ridge at most `scallop_height_m` above
/// the kerf floor: `s = 2·√(2·r_k·h − h²)` (`h` capped at `r_k`, where the kerfs just touch).
pub fn pass_spacing_m(kerf_radius_m: f64, scallop_height_m: f64) -> Result<f64> {
    if !(kerf_radius_m.is_finite() && kerf_radius_m > 0.0) {
        return Err(PlannerError::invalid(
            "pass_spacing_m",
            "kerf_radius_m",
            format!("must be finite and > 0, got {kerf_radius_m}"),
        ));
    }
    if !(scallop_height_m.is_finite() && scallop_height_m > 0.0) {
        return Err(PlannerError::invalid(
            "pass_spacing_m",
            "scallop_height_m",
            format!("must be finite and > 0, got {scallop_height_m}"),
        ));
    }
    let h = scallop_height_m.min(kerf_radius_m);
    Ok(2.0 * (2.0 * kerf_radius_m * h - h * h).sqrt())
}

/// The passes of one cycle, in cutting order (from the gripper side toward −x).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CutSchedule {
    /// Position of each pass along the airway (m, trachea frame).
    pub x_m: Vec<f64>,
    /// Where the next cycle's first pass goes, if any is left (m).
    pub next_x_m: Option<f64>,
    /// Left end of the passes before clipping (m).
    pub y_min_m: f64,
    /// Right end of the passes before clipping (m).
    pub y_max_m: f64,
    /// Highest tip the passes need: the tumor's top (m).
    pub z_top_m: f64,
}

/// The passes of this cycle. `front_x_m` is the last pass already cut (`None` before the
/// first cut, when the first pass goes to `first_x_m`, or [`JAW_CLEARANCE_M`] inside the
/// tumor's +x end when the cell does not know where the jaws are); the passes go on
/// `spacing_m` apart toward the tumor's −x end, the last one [`SIDE_MARGIN_M`] past it, and
/// this cycle takes its share `⌈left / cycles_left⌉` of the passes left, so the budget ends
/// with the tumor cut through. `Ok(None)` when no tumor is left beyond the front.
///
/// Errors: a non-finite extent, a spacing ≤ 0, `cycles_left == 0`, or (before any cut) a
/// tumor no longer than the jaw clearance.
pub fn cycle_schedule(
    extent: &TumorExtent,
    front_x_m: Option<f64>,
    first_x_m: Option<f64>,
    cycles_left: u32,
    spacing_m: f64,
) -> Result<Option<CutSchedule>> {
    const CTX: &str = "cycle_schedule";
    let e = extent;
    if ![e.x_min_m, e.x_max_m, e.y_min_m, e.y_max_m, e.z_max_m]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(PlannerError::invalid(
            CTX,
            "extent",
            format!("not finite: {e:?}"),
        ));
    }
    if !(spacing_m.is_finite() && spacing_m > 0.0) {
        return Err(PlannerError::invalid(CTX, "spacing_m", "must be > 0"));
    }
    if cycles_left == 0 {
        return Err(PlannerError::invalid(CTX, "cycles_left", "must be ≥ 1"));
    }
    // The far end, plus the margin the sides get: the perceived end is no sharper than them.
    let end = e.x_min_m - SIDE_MARGIN_M;
    let start = match front_x_m {
        None => {
            if !(e.length_m() > JAW_CLEARANCE_M) {
                return Err(PlannerError::invalid(
                    CTX,
                    "extent",
                    format!(
                        "tumor length {:.2} mm must exceed the jaw clearance {:.1} mm",
                        e.length_m() * 1e3,
                        JAW_CLEARANCE_M * 1e3
                    ),
                ));
            }
            first_x_m
                .unwrap_or(e.x_max_m - JAW_CLEARANCE_M)
                .min(e.x_max_m)
                .max(end)
        }
        Some(f) => {
            // Less than half a spacing of tumor beyond the front: the last kerf covers it.
            if f - end < 0.5 * spacing_m {
                return Ok(None);
            }
            (f - spacing_m).max(end)
        }
    };
    // Every pass left: start, start − s, …, and the last one on the far end's margin.
    let mut left = Vec::new();
    let mut x = start;
    while x > end + 0.5 * spacing_m {
        left.push(x);
        x -= spacing_m;
    }
    left.push(end);
    let take = left.len().div_ceil(cycles_left as usize);
    Ok(Some(CutSchedule {
        next_x_m: left.get(take).copied(),
        x_m: left[..take].to_vec(),
        y_min_m: e.y_min_m - SIDE_MARGIN_M,
        y_max_m: e.y_max_m + SIDE_MARGIN_M,
        z_top_m: e.z_max_m,
    }))
}

/// The tip over the surface point `(x, y, P(x, y))`, `clearance_m` out along the surface's
/// upward unit normal; `None` outside the surface's domain or where it is not finite.
pub fn tip_over(surface: &FittedSurface, x: f64, y: f64, clearance_m: f64) -> Option<Point3<f64>> {
    let (lo, hi) = surface_domain(surface);
    if !(x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1]) {
        return None;
    }
    let z = surface.eval(x, y);
    let g = surface.gradient(x, y);
    let n = Vector3::new(-g[0], -g[1], 1.0).normalize();
    let p = Point3::new(x, y, z) + n * clearance_m;
    p.iter().all(|c| c.is_finite()).then_some(p)
}

/// Shortest distance (m) from `p` to the surface `z = P(x, y)`, searched over the surface
/// within a window around `p` (coarse to fine); negative when `p` lies below the surface.
pub fn surface_distance_m(surface: &FittedSurface, p: &Point3<f64>) -> f64 {
    let dz = p.z - surface.eval(p.x, p.y);
    let (below, vertical) = (dz < 0.0, dz.abs());
    let mut half = vertical.min(0.006) + 5e-4;
    let (mut cx, mut cy) = (p.x, p.y);
    let mut best = f64::INFINITY;
    const N: i32 = 8;
    for _ in 0..4 {
        let (mut bx, mut by) = (cx, cy);
        for a in -N..=N {
            for b in -N..=N {
                let x = cx + half * f64::from(a) / f64::from(N);
                let y = cy + half * f64::from(b) / f64::from(N);
                let d2 = (Point3::new(x, y, surface.eval(x, y)) - p).norm_squared();
                if d2 < best {
                    (best, bx, by) = (d2, x, y);
                }
            }
        }
        (cx, cy) = (bx, by);
        half *= 2.5 / f64::from(N);
    }
    if below { -best.sqrt() } else { best.sqrt() }
}

/// Checks the clearance rule on every sample of `path` and along its energized segment: the
/// kerf (radius `r_k` around the segment) stays at least `offset_m` from the fitted surface.
/// Returns the smallest kerf clearance (m); a path that breaks the rule is an error naming
/// where.
pub fn check_clearance(
    surface: &FittedSurface,
    path: &PlannedPath,
    offset_m: f64,
    tool: &CutTool,
) -> Result<f64> {
    let back = tool.back_axis();
    let mut worst = (f64::INFINITY, Point3::origin());
    let pts = &path.points_in_trachea;
    for (k, p) in pts.iter().enumerate() {
        // Samples between this point and the next, so connectors are checked too.
        let next = pts.get(k + 1).copied().unwrap_or(*p);
        let steps = ((next - p).norm() / PASS_STEP_M).ceil().max(1.0) as usize;
        for s in 0..steps {
            let q = p + (next - p) * (s as f64 / steps as f64);
            for t in [0.0, 0.5, 1.0] {
                let e = q + back * (t * tool.active_length_m);
                let c = surface_distance_m(surface, &e) - tool.kerf_radius_m;
                if c < worst.0 {
                    worst = (c, q);
                }
            }
        }
    }
    if worst.0 < offset_m - CLEARANCE_TOL_M {
        return Err(PlannerError::Clearance {
            index: path.index,
            x_m: worst.1.x,
            y_m: worst.1.y,
            clearance_m: worst.0,
            required_m: offset_m,
        });
    }
    Ok(worst.0)
}

/// One pass at `x` across `[y0, y1]` (left to right), tips [`tip_over`] the surface at
/// `offset + r_k`, clipped (walking out from the middle) to where the tip exists, stays at or
/// below `z_top_m`, keeps the clearance at the tip and, on walls steeper than 45°, the fit is
/// trusted (a bias toward the lumen under [`FIT_TRUST_SHARE`] of the offset, [`FitTrust`]).
/// Errors when nothing is left: [`PlannerError::NothingToCut`] when the tip over the middle
/// would already be above the tumor's top.
#[allow(clippy::too_many_arguments)]
pub fn plan_pass(
    surface: &FittedSurface,
    trust: &FitTrust,
    x: f64,
    (y0, y1): (f64, f64),
    z_top_m: f64,
    offset_m: f64,
    tool: &CutTool,
    index: usize,
) -> Result<PlannedPath> {
    const CTX: &str = "plan_pass";
    if !(offset_m.is_finite() && offset_m >= 0.0) {
        return Err(PlannerError::invalid(
            CTX,
            "offset_m",
            "must be finite and ≥ 0",
        ));
    }
    if !(y0.is_finite() && y1.is_finite() && y1 > y0 && x.is_finite()) {
        return Err(PlannerError::invalid(
            CTX,
            "y range",
            format!("needs finite x and y_min < y_max, got x = {x}, y in [{y0}, {y1}]"),
        ));
    }
    let clearance = offset_m + tool.kerf_radius_m;
    // Bias is read as the fit's own error only on walls steeper than 45°, where a polynomial
    // bends away from a half-pipe; on the floor, points above the fit are tissue lying on the
    // wall (the sheet a cut leaves, a tumor edge leaked into the mask), not a wall the fit missed.
    let steep = |y: f64| {
        let g = surface.gradient(x, y);
        g[0].hypot(g[1]) > 1.0
    };
    let ok = |y: f64| {
        tip_over(surface, x, y, clearance).filter(|p| {
            p.z <= z_top_m
                && (!steep(y)
                    || trust
                        .bias_m(x, y)
                        .is_none_or(|b| b <= FIT_TRUST_SHARE * offset_m))
                && surface_distance_m(surface, p) - tool.kerf_radius_m >= offset_m - CLEARANCE_TOL_M
        })
    };
    let mid = 0.5 * (y0 + y1);
    let Some(centre) = ok(mid) else {
        // Tumor no higher than the kerf floor here: nothing for this pass to cut.
        if tip_over(surface, x, mid, clearance).is_some_and(|p| p.z > z_top_m) {
            return Err(PlannerError::NothingToCut { index, x_m: x });
        }
        return Err(PlannerError::NoSurface { x_m: x, y_m: mid });
    };
    let n = ((0.5 * (y1 - y0)) / PASS_STEP_M).ceil() as usize;
    let mut left = Vec::new();
    for k in 1..=n {
        match ok((mid - k as f64 * PASS_STEP_M).max(y0)) {
            Some(p) => left.push(p),
            None => break,
        }
    }
    let mut right = Vec::new();
    for k in 1..=n {
        match ok((mid + k as f64 * PASS_STEP_M).min(y1)) {
            Some(p) => right.push(p),
            None => break,
        }
    }
    let mut points: Vec<Point3<f64>> = left.into_iter().rev().collect();
    points.push(centre);
    points.extend(right);
    points.dedup_by(|a, b| (a.y - b.y).abs() < 1e-12);
    if points.len() < 2 || !points.windows(2).all(|w| w[1].y > w[0].y) {
        return Err(PlannerError::invalid(
            CTX,
            "pass",
            format!(
                "pass {index} at x = {:.1} mm: fewer than two tips, or tips not increasing across the airway",
                x * 1e3
            ),
        ));
    }
    Ok(PlannedPath {
        index,
        x_m: x,
        pass_x_m: vec![x],
        points_in_trachea: points,
    })
}

/// The cycle's cut: every pass of `schedule` inside the surface's x domain that has tumor
/// above its kerf floor ([`plan_pass`]; [`PlannerError::NothingToCut`] when none has), the
/// first left to right, the next right to left and so on, joined end to end (the tool steps
/// to the next pass at the side, still cutting), checked whole with [`check_clearance`].
pub fn plan_band(
    surface: &FittedSurface,
    trust: &FitTrust,
    schedule: &CutSchedule,
    offset_m: f64,
    tool: &CutTool,
    index: usize,
) -> Result<PlannedPath> {
    // Passes past the fitted surface's length are not planned: there is no wall model there
    // to keep clear of (the far-end margin may reach past the imaged trachea).
    let (lo, hi) = surface_domain(surface);
    let xs: Vec<f64> = schedule
        .x_m
        .iter()
        .copied()
        .filter(|x| *x >= lo[0] && *x <= hi[0])
        .collect();
    if xs.is_empty() {
        return Err(PlannerError::OutsideDomain {
            index,
            x_m: schedule.x_m.first().copied().unwrap_or(f64::NAN),
            lo_m: lo[0],
            hi_m: hi[0],
        });
    }
    let mut points: Vec<Point3<f64>> = Vec::new();
    let mut cut = Vec::new();
    let mut refused = None;
    for &x in &xs {
        let pass = match plan_pass(
            surface,
            trust,
            x,
            (schedule.y_min_m, schedule.y_max_m),
            schedule.z_top_m,
            offset_m,
            tool,
            index,
        ) {
            // Passes over tumor that is all within the clearance are left out, and so are those
            // with no trusted surface under their middle (no pass is cut where the rule cannot
            // be kept); a cut left with no pass at all is refused with the first reason.
            Err(PlannerError::NothingToCut { .. }) => continue,
            Err(e @ PlannerError::NoSurface { .. }) => {
                refused.get_or_insert(e);
                continue;
            }
            r => r?,
        };
        let mut p = pass.points_in_trachea;
        if cut.len() % 2 == 1 {
            p.reverse();
        }
        points.extend(p);
        cut.push(x);
    }
    if cut.is_empty() {
        return Err(refused.unwrap_or(PlannerError::NothingToCut { index, x_m: xs[0] }));
    }
    let xs = cut;
    let path = PlannedPath {
        index,
        x_m: xs[0],
        pass_x_m: xs,
        points_in_trachea: points,
    };
    check_clearance(surface, &path, offset_m, tool)?;
    Ok(path)
}
