//! Outcome metrics, defined as the paper measures them (see the crate docs).

use crate::bond::anchored_mask;
use crate::material::Material;
use crate::model::{CutRecord, TissueModel};
use crate::retract::lattice_offset;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// Voxel counts by pre-procedure label ([`Material`] as index).
#[derive(Debug, Default)]
struct RemovalCounts {
    vaporized: [u64; 5],
    detached: [u64; 5],
    remaining: [u64; 5],
}

/// The goal cut surface: the true lumen surface raised by the planned offset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CutGoal {
    /// Planned offset above the trachea surface (m; the paper uses 1 mm).
    pub offset_m: f64,
}

/// How a resection went (units in the names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutcomeSummary {
    /// Voxel edge (mm).
    pub voxel_size_mm: f64,
    /// Pre-procedure tumor volume (mm³).
    pub tumor_volume_pre_mm3: f64,
    /// Tumor vaporized by the cautery (mm³).
    pub tumor_vaporized_mm3: f64,
    /// Tumor in detached tissue (the detached flap and free-floating pieces, mm³).
    pub tumor_detached_mm3: f64,
    /// Tumor still attached (mm³, includes charred tumor).
    pub tumor_remaining_mm3: f64,
    /// Healthy tissue (base + trachea) vaporized or detached (mm³).
    pub healthy_volume_removed_mm3: f64,
    /// Trachea wall vaporized or detached (mm³).
    pub trachea_volume_removed_mm3: f64,
    /// The paper's figure: all tissue removed (vaporized + detached, tumor and healthy) as a
    /// percentage of the pre-procedure tumor volume; over 100 % means healthy tissue went too.
    pub tumor_volume_removed_pct: f64,
    /// Tumor removed (vaporized + detached) as a percentage of the pre-procedure tumor (≤ 100).
    pub tumor_only_removed_pct: f64,
    /// True when, somewhere outside the hole, no wall tissue is left along a radial line.
    pub perforated: bool,
    /// Area of lumen surface over perforated wall (mm²).
    pub perforated_area_mm2: f64,
    /// Smallest remaining wall thickness along a radial line outside the hole (mm): the
    /// nominal thickness less the wall the procedure removed along the line (char counts as
    /// wall), so the voxel staircase of untouched wall reads as the nominal thickness.
    pub min_wall_thickness_mm: f64,
    /// Nominal wall thickness (mm).
    pub nominal_wall_thickness_mm: f64,
    /// Equivalent-diameter lumen reopening at the worst cross-section now (%).
    pub lumen_reopening_pct: f64,
    /// The same before the procedure (%).
    pub lumen_reopening_pre_pct: f64,
    /// Airway position of the worst cross-section (mm).
    pub worst_cross_section_x_mm: f64,
    /// RMSE of the charred surface's z against the goal surface (mm); `None` without char.
    pub cut_surface_rmse_mm: Option<f64>,
    /// Mean signed z error of the charred surface (mm, positive = above the goal).
    pub cut_surface_mean_error_mm: Option<f64>,
    /// Number of charred surface points the RMSE used.
    pub cut_surface_points: usize,
    /// Planned offset of the goal surface (mm).
    pub goal_offset_mm: f64,
    /// Pre-procedure tumor above the goal surface (the true wall moved inward by the
    /// offset, [`crate::Geometry::goal_surface_z`]): what a cut that keeps the clearance can
    /// remove (mm³).
    pub resectable_tumor_mm3: f64,
    /// Of the resectable tumor, the share removed (vaporized or detached, %).
    pub resectable_tumor_removed_pct: f64,
    /// The tumor the planned cuts remove when executed exactly on the true tissue, as a share
    /// of the tumor (%): the planned tip paths swept at the planned power, speed and tool
    /// orientation through a copy of the pre-procedure model, counted as
    /// [`TissueModel::tumor_removed_pct`] counts the run (in the kerfs, or freed from every
    /// anchor by the bond and tear rules). Set by the runner that knows the plan; `None` here.
    pub planned_tumor_removal_pct: Option<f64>,
    /// True when the retracted flap no longer touches the tissue.
    pub flap_detached: bool,
    /// Per-cut breakdown.
    pub cuts: Vec<CutRecord>,
}

impl TissueModel {
    /// The outcome against the true lumen surface raised by `goal.offset_m` (pending ablation
    /// included).
    pub fn summary(&self, goal: &CutGoal) -> OutcomeSummary {
        let g = self.geometry;
        let off = goal.offset_m;
        self.summary_with_surface(goal.offset_m, &|x, y| g.goal_surface_z(x, y, off))
    }

    /// The tumor removed so far, as a percentage of the pre-procedure tumor: vaporized, or in
    /// tissue no anchor holds any more (detached pieces and a detached flap; pending ablation
    /// included). The summary's `tumor_only_removed_pct` is this figure.
    pub fn tumor_removed_pct(&self) -> f64 {
        if self.pending.is_some() {
            let mut applied = self.clone();
            applied.flush_ablation();
            return applied.tumor_removed_pct();
        }
        let anchored = anchored_mask(&self.grid, &self.kerf_bottom, |_, _, _| true);
        let c = self.removal_counts(&anchored, self.flap_detached_given(&anchored));
        let t = Material::Tumor as usize;
        let pre = self.initial_counts[t];
        if pre == 0 {
            0.0
        } else {
            100.0 * (c.vaporized[t] + c.detached[t]) as f64 / pre as f64
        }
    }

    /// Voxels by pre-procedure label: vaporized, detached (no anchor holds them, or in the
    /// detached flap) and remaining.
    fn removal_counts(&self, anchored: &[bool], flap_detached: bool) -> RemovalCounts {
        let mut c = RemovalCounts::default();
        for (n, v) in self.grid.voxels().iter().enumerate() {
            if v.moved() {
                continue;
            }
            let o = v.origin() as usize;
            match (v.material().is_tissue(), anchored[n]) {
                (false, _) => c.vaporized[o] += 1,
                (true, true) => c.remaining[o] += 1,
                (true, false) => c.detached[o] += 1,
            }
        }
        if let Some(f) = &self.flap {
            for v in f.grid.voxels() {
                let o = v.origin() as usize;
                if *v == crate::material::Voxel::AIR {
                    continue;
                }
                match (v.material().is_tissue(), flap_detached) {
                    (false, _) => c.vaporized[o] += 1,
                    (true, true) => c.detached[o] += 1,
                    (true, false) => c.remaining[o] += 1,
                }
            }
        }
        c
    }

    /// The outcome against an arbitrary goal surface `z = goal(x, y)` (trachea frame, m), e.g.
    /// a fitted surface + offset as in the paper; `offset_m` is only reported.
    pub fn summary_with_surface(
        &self,
        offset_m: f64,
        goal: &dyn Fn(f64, f64) -> Option<f64>,
    ) -> OutcomeSummary {
        if self.pending.is_some() {
            let mut applied = self.clone();
            applied.flush_ablation();
            return applied.summary_with_surface(offset_m, goal);
        }
        let vv = self.grid.voxel_volume_mm3();
        // Volumes by pre-procedure label: vaporized, detached, remaining.
        let anchored = anchored_mask(&self.grid, &self.kerf_bottom, |_, _, _| true);
        let flap_detached = self.flap_detached_given(&anchored);
        let counts = self.removal_counts(&anchored, flap_detached);
        let (vap, det, rem) = (counts.vaporized, counts.detached, counts.remaining);
        let [nx, ny, _] = self.grid.dims();
        let foff = self
            .flap
            .as_ref()
            .map(|f| lattice_offset(&self.grid, &f.grid));
        let (mut resectable, mut resected) = (0u64, 0u64);
        for (n, v) in self.grid.voxels().iter().enumerate() {
            if v.origin() != Material::Tumor {
                continue;
            }
            let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
            let c = self.grid.center_of(i, j, k);
            let g = self.geometry.goal_surface_z(c.x, c.y, offset_m);
            if g.is_some_and(|g| c.z > g) {
                resectable += 1;
                let gone = if v.moved() {
                    // In the flap: gone when the flap came away or the tissue was cut.
                    let in_flap = self
                        .flap
                        .as_ref()
                        .zip(foff)
                        .and_then(|(f, o)| f.grid.voxel(i - o[0], j - o[1], k - o[2]));
                    flap_detached || !in_flap.is_some_and(|f| f.material().is_tissue())
                } else {
                    !v.material().is_tissue() || !anchored[n]
                };
                resected += u64::from(gone);
            }
        }
        let (t, b, w) = (
            Material::Tumor as usize,
            Material::Base as usize,
            Material::Trachea as usize,
        );
        let pre = self.initial_counts[t] as f64 * vv;
        let tumor_removed = (vap[t] + det[t]) as f64 * vv;
        let healthy_removed = (vap[b] + det[b] + vap[w] + det[w]) as f64 * vv;
        let pct = |x: f64| if pre > 0.0 { 100.0 * x / pre } else { 0.0 };
        let wall = self.wall_check();
        let lumen = self.lumen_reopening();
        let rmse = self.cut_surface_error(goal);
        OutcomeSummary {
            voxel_size_mm: self.grid.voxel_size_m() * 1e3,
            tumor_volume_pre_mm3: pre,
            tumor_vaporized_mm3: vap[t] as f64 * vv,
            tumor_detached_mm3: det[t] as f64 * vv,
            tumor_remaining_mm3: rem[t] as f64 * vv,
            healthy_volume_removed_mm3: healthy_removed,
            trachea_volume_removed_mm3: (vap[w] + det[w]) as f64 * vv,
            tumor_volume_removed_pct: pct(tumor_removed + healthy_removed),
            tumor_only_removed_pct: pct(tumor_removed),
            perforated: wall.perforated_lines > 0,
            perforated_area_mm2: wall.perforated_area_mm2,
            min_wall_thickness_mm: wall.min_thickness_m * 1e3,
            nominal_wall_thickness_mm: self.config.trachea.wall_thickness_m * 1e3,
            lumen_reopening_pct: lumen.now_pct,
            lumen_reopening_pre_pct: lumen.pre_pct,
            worst_cross_section_x_mm: lumen.worst_x_m * 1e3,
            cut_surface_rmse_mm: rmse.map(|r| r.0 * 1e3),
            cut_surface_mean_error_mm: rmse.map(|r| r.1 * 1e3),
            cut_surface_points: rmse.map_or(0, |r| r.2),
            goal_offset_mm: offset_m * 1e3,
            resectable_tumor_mm3: resectable as f64 * vv,
            resectable_tumor_removed_pct: if resectable > 0 {
                100.0 * resected as f64 / resectable as f64
            } else {
                0.0
            },
            planned_tumor_removal_pct: None,
            flap_detached,
            cuts: self.cuts.clone(),
        }
    }

    /// Remaining wall along radial lines over the pipe, outside the hole.
    fn wall_check(&self) -> WallCheck {
        let g = &self.geometry;
        let s = self.grid.voxel_size_m();
        let t = g.wall_thickness_m();
        let samples = ((t / (s / 2.0)).ceil() as usize).max(2);
        let dphi = s / g.inner_radius_m;
        let nphi = ((std::f64::consts::PI - 2.0 * dphi) / dphi).floor() as usize;
        let nxl = ((2.0 * g.half_length_m - 2.0 * s) / s).floor() as usize;
        let hole2 = (g.hole_radius_m + s).powi(2);
        let mut out = WallCheck {
            perforated_lines: 0,
            perforated_area_mm2: 0.0,
            min_thickness_m: t,
        };
        for ix in 0..=nxl {
            let x = -g.half_length_m + s + ix as f64 * s;
            // Radial lines from the axis at `x`, through the wall there.
            let (yc, zc) = g.axis_at(x);
            let r = g.lumen_radius_at(x);
            for ip in 0..=nphi {
                let phi = -std::f64::consts::FRAC_PI_2 + dphi + ip as f64 * dphi;
                let (sy, cz) = (phi.sin(), -phi.cos());
                let y0 = g.hole_center_y_m;
                let near_hole = [r, r + t]
                    .iter()
                    .any(|rho| x * x + (yc + rho * sy - y0).powi(2) < hole2);
                if near_hole {
                    continue;
                }
                let (mut wall, mut kept) = (0usize, 0usize);
                for q in 0..samples {
                    let rho = r + (q as f64 + 0.5) * t / samples as f64;
                    let p = Point3::new(x, yc + rho * sy, zc + rho * cz);
                    let v = self
                        .grid
                        .index_of_point(&p)
                        .and_then(|[i, j, k]| self.grid.voxel(i, j, k))
                        .filter(|v| v.origin() == Material::Trachea);
                    wall += usize::from(v.is_some());
                    kept += usize::from(v.is_some_and(|v| v.material().is_tissue()));
                }
                // The wall the procedure took along this line, off the nominal thickness: the
                // voxelized wall's own staircase is not thinning.
                let perforated = kept == 0 && wall > 0;
                let thick = if perforated {
                    0.0
                } else {
                    t - (wall - kept) as f64 * t / samples as f64
                };
                out.min_thickness_m = out.min_thickness_m.min(thick);
                if perforated {
                    out.perforated_lines += 1;
                    out.perforated_area_mm2 += (s * 1e3) * (dphi * r * 1e3);
                }
            }
        }
        out
    }

    /// Equivalent-diameter reopening `100·√(A_free / A_lumen)` of the half-disc lumen
    /// cross-section, worst over the pipe length, now and before the procedure.
    fn lumen_reopening(&self) -> Lumen {
        let g = &self.geometry;
        let grid = &self.grid;
        let [nx, ny, nz] = grid.dims();
        let flap = self.flap.as_ref().filter(|_| !self.flap_detached());
        let foff = flap.map(|f| lattice_offset(grid, &f.grid));
        let mut out = Lumen {
            now_pct: 100.0,
            pre_pct: 100.0,
            worst_x_m: 0.0,
        };
        for i in 0..nx {
            let x = grid.center_of(i, 0, 0).x;
            if x.abs() > g.half_length_m - grid.voxel_size_m() {
                continue;
            }
            let (mut total, mut free_now, mut free_pre) = (0u64, 0u64, 0u64);
            // The half-disc of this cross-section: under the axis, inside the lumen radius.
            let (yc, zc) = g.axis_at(x);
            let r2 = g.lumen_radius_at(x).powi(2);
            for k in 0..nz {
                for j in 0..ny {
                    let p = grid.center_of(i, j, k);
                    let (dy, dz) = (p.y - yc, p.z - zc);
                    if dz >= 0.0 || dy * dy + dz * dz >= r2 {
                        continue;
                    }
                    total += 1;
                    let Some(v) = grid.voxel(i, j, k) else {
                        continue;
                    };
                    if v.origin() == Material::Air {
                        free_pre += 1;
                    }
                    let in_flap = match (flap, foff) {
                        (Some(f), Some(o)) => {
                            i >= o[0]
                                && j >= o[1]
                                && k >= o[2]
                                && f.grid.is_occupied(i - o[0], j - o[1], k - o[2])
                        }
                        _ => false,
                    };
                    if !v.material().is_tissue() && !in_flap {
                        free_now += 1;
                    }
                }
            }
            if total == 0 {
                continue;
            }
            let now = 100.0 * (free_now as f64 / total as f64).sqrt();
            let pre = 100.0 * (free_pre as f64 / total as f64).sqrt();
            if now < out.now_pct {
                out.now_pct = now;
                out.worst_x_m = x;
            }
            out.pre_pct = out.pre_pct.min(pre);
        }
        out
    }

    /// (RMSE, mean error, points) of the top charred voxel of each column over the pipe vs
    /// the goal surface.
    fn cut_surface_error(
        &self,
        goal: &dyn Fn(f64, f64) -> Option<f64>,
    ) -> Option<(f64, f64, usize)> {
        let grid = &self.grid;
        let [nx, ny, nz] = grid.dims();
        let s = grid.voxel_size_m();
        let (mut sum2, mut sum, mut n) = (0.0, 0.0, 0usize);
        for j in 0..ny {
            for i in 0..nx {
                let c = grid.center_of(i, j, 0);
                if self.geometry.trachea_surface_z(c.x, c.y).is_none() {
                    continue;
                }
                let Some(k) = (0..nz).rev().find(|&k| grid.is_occupied(i, j, k)) else {
                    continue;
                };
                if grid.material_at_index(i, j, k) != Material::Char {
                    continue;
                }
                let Some(zg) = goal(c.x, c.y) else {
                    continue;
                };
                let z = grid.origin_m().z + (k + 1) as f64 * s;
                let e = z - zg;
                sum2 += e * e;
                sum += e;
                n += 1;
            }
        }
        (n > 0).then(|| ((sum2 / n as f64).sqrt(), sum / n as f64, n))
    }
}

struct WallCheck {
    perforated_lines: u64,
    perforated_area_mm2: f64,
    min_thickness_m: f64,
}

struct Lumen {
    now_pct: f64,
    pre_pct: f64,
    worst_x_m: f64,
}
