//! Electrocautery ablation: the kerf model and the incremental sweep.
//!
//! See the crate docs for the model. Each call sweeps one simulation step of the energized
//! electrode and touches only the voxels in the bounding box of that step's swept volume.

use crate::material::Material;
use crate::model::TissueModel;
use crate::sweep::{Sweep, seg_dist2, sweep_grid};
use crate::{Result, TissueError};
use carina_core::scene::CauteryConfig;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

pub use carina_core::kerf::{KerfModel, MIN_SPEED_M_PER_S};

/// What one ablation step did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AblationReport {
    /// Tumor vaporized (mm³, by pre-procedure label; charred tumor counts as tumor).
    pub removed_tumor_mm3: f64,
    /// Base tissue vaporized (mm³).
    pub removed_base_mm3: f64,
    /// Trachea wall vaporized (mm³).
    pub removed_trachea_mm3: f64,
    /// Tissue newly charred (mm³).
    pub charred_mm3: f64,
    /// Kerf radius used (m).
    pub kerf_radius_m: f64,
    /// Char thickness used (m).
    pub char_thickness_m: f64,
    /// Energy delivered over the step (J).
    pub energy_j: f64,
    /// Lowest kerf point relative to the true lumen surface (m); `None` off the pipe or with
    /// the cautery off.
    pub kerf_clearance_m: Option<f64>,
}

impl AblationReport {
    /// Total vaporized volume (mm³).
    pub fn removed_total_mm3(&self) -> f64 {
        self.removed_tumor_mm3 + self.removed_base_mm3 + self.removed_trachea_mm3
    }

    /// True when the step vaporized or charred tissue: the cautery acted on tissue (the cut
    /// front the gripper's peel hinges on).
    pub fn acted_on_tissue(&self) -> bool {
        self.removed_total_mm3() > 0.0 || self.charred_mm3 > 0.0
    }

    fn add(&mut self, o: &AblationReport) {
        self.removed_tumor_mm3 += o.removed_tumor_mm3;
        self.removed_base_mm3 += o.removed_base_mm3;
        self.removed_trachea_mm3 += o.removed_trachea_mm3;
        self.charred_mm3 += o.charred_mm3;
    }
}

fn finite_point(p: &Point3<f64>) -> bool {
    p.iter().all(|c| c.is_finite())
}

/// Steps are coalesced into chunks of at most this many voxel edges of tip travel.
pub const CHUNK_VOXELS: f64 = 0.5;
/// Largest distance (m) of a step's start from the previous step's end, of the pending
/// chunk's end from the extended chord, and between a step's kerf radius (and char
/// thickness) and the chunk's, for steps to be coalesced: a chunk's swept surface lies within
/// about this distance of its steps' union, three orders below the voxel edge.
pub const COALESCE_TOL_M: f64 = 1e-6;

/// A straight run of steps with identical settings not yet applied to the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PendingSweep {
    pub(crate) from: Point3<f64>,
    pub(crate) to: Point3<f64>,
    pub(crate) axis: Vector3<f64>,
    pub(crate) power_w: f64,
    pub(crate) speed_m_per_s: f64,
    pub(crate) cautery: CauteryConfig,
}

impl PendingSweep {
    /// The kerf this chunk cuts with (its first step's settings).
    fn kerf(&self) -> KerfModel {
        KerfModel::new(self.power_w, self.speed_m_per_s, &self.cautery)
    }

    /// Whether step `o` (cutting with `o_kerf`) continues this chunk: the same power and
    /// cautery, the kerf within [`COALESCE_TOL_M`] (the tool speed is a moving mean that
    /// changes in its last digits every step), the same electrode direction, and a straight
    /// continuation of the chord.
    fn extends(&self, o: &PendingSweep, o_kerf: &KerfModel) -> bool {
        let kerf = self.kerf();
        if self.power_w != o.power_w
            || (kerf.kerf_radius_m - o_kerf.kerf_radius_m).abs() > COALESCE_TOL_M
            || (kerf.char_thickness_m - o_kerf.char_thickness_m).abs() > COALESCE_TOL_M
            || self.cautery != o.cautery
            || (self.axis - o.axis).norm() > 1e-4
            || (o.from - self.to).norm() > COALESCE_TOL_M
        {
            return false;
        }
        let chord = o.to - self.from;
        let d = self.to - self.from;
        let dist2 = seg_dist2(&d, &chord, chord.norm_squared());
        dist2 <= COALESCE_TOL_M * COALESCE_TOL_M && d.dot(&chord) >= 0.0
    }
}

impl TissueModel {
    /// Ablates one simulation step of the energized electrode, all in the trachea frame: the
    /// tip moved from `tip_from` to `tip_to` (actual positions), `electrode_axis` points from
    /// the tip toward the handle (any length > 0; the active segment is
    /// `cautery.active_length_m` long along it), at `power_w` and tool speed `speed_m_per_s`
    /// (kerf/char size follow from `power_w / speed_m_per_s`, see [`KerfModel`]). The cautery
    /// parameters other than power and speed come from `cautery`. Tissue in the retracted flap
    /// is ablated too (in its moved pose). The step is booked on the current cut.
    ///
    /// Consecutive steps that continue the same straight motion with the same power and a
    /// kerf within [`COALESCE_TOL_M`] are coalesced and applied in chunks of at most
    /// [`CHUNK_VOXELS`] voxel edges of tip travel (the chunk's swept volume, cut with its
    /// first step's kerf, lies within that tolerance of the union of the steps'): the grid may
    /// lag the tip by less than half a voxel until the chunk is full,
    /// the motion changes, or [`TissueModel::flush_ablation`], [`TissueModel::begin_cut`] or
    /// [`TissueModel::retract`] is called. The report holds this step's energy and whatever
    /// volume the call applied.
    pub fn ablate_segment(
        &mut self,
        tip_from: Point3<f64>,
        tip_to: Point3<f64>,
        electrode_axis: Vector3<f64>,
        power_w: f64,
        speed_m_per_s: f64,
        cautery: &CauteryConfig,
    ) -> Result<AblationReport> {
        const CTX: &str = "ablate_segment";
        cautery.validate(CTX)?;
        if !finite_point(&tip_from) || !finite_point(&tip_to) {
            return Err(TissueError::invalid(
                CTX,
                "tip_from/tip_to",
                "must be finite",
            ));
        }
        let axis_n = electrode_axis.norm();
        if !(axis_n.is_finite() && axis_n > 0.0) {
            return Err(TissueError::invalid(
                CTX,
                "electrode_axis",
                "must be a finite non-zero vector",
            ));
        }
        if !(power_w.is_finite() && power_w >= 0.0) {
            return Err(TissueError::invalid(
                CTX,
                "power_w",
                "must be finite and ≥ 0",
            ));
        }
        if !(speed_m_per_s.is_finite() && speed_m_per_s > 0.0) {
            return Err(TissueError::invalid(
                CTX,
                "speed_m_per_s",
                "must be finite and > 0",
            ));
        }
        let kerf = KerfModel::new(power_w, speed_m_per_s, cautery);
        let len = (tip_to - tip_from).norm();
        let mut report = AblationReport {
            kerf_radius_m: kerf.kerf_radius_m,
            char_thickness_m: kerf.char_thickness_m,
            energy_j: kerf.linear_energy_j_per_m * len,
            ..AblationReport::default()
        };
        if power_w == 0.0 {
            report.add(&self.flush_ablation());
            return Ok(report);
        }
        let cut = self.current_cut();
        cut.path_length_mm += len * 1e3;
        cut.energy_j += report.energy_j;
        let step = PendingSweep {
            from: tip_from,
            to: tip_to,
            axis: electrode_axis / axis_n,
            power_w,
            speed_m_per_s,
            cautery: *cautery,
        };
        match &mut self.pending {
            Some(p) if p.extends(&step, &kerf) => p.to = tip_to,
            _ => {
                report.add(&self.flush_ablation());
                self.pending = Some(step);
            }
        }
        let chunk = CHUNK_VOXELS * self.grid.voxel_size_m();
        if self
            .pending
            .is_some_and(|p| (p.to - p.from).norm() >= chunk)
        {
            let applied = self.flush_ablation();
            report.add(&applied);
            report.kerf_clearance_m = applied.kerf_clearance_m;
        }
        Ok(report)
    }

    /// True while coalesced steps are not yet applied to the grid.
    pub fn has_pending_ablation(&self) -> bool {
        self.pending.is_some()
    }

    /// Applies any coalesced steps to the grid now; returns what they removed.
    pub fn flush_ablation(&mut self) -> AblationReport {
        let Some(p) = self.pending.take() else {
            return AblationReport::default();
        };
        let kerf = p.kerf();
        let e2 = p.axis * p.cautery.active_length_m;
        let kr = kerf.kerf_radius_m;
        let cr = kr + kerf.char_thickness_m;
        let sweep = Sweep::new(p.from.coords, p.to - p.from, e2);
        let vv = self.grid.voxel_volume_mm3();
        let main = sweep_grid(&mut self.grid, &sweep, kr, cr, Some(&mut self.kerf_bottom));
        if let Some(b) = main.columns {
            self.tops.mark(b);
        }
        let mut report = to_report(main.removed, main.charred, vv);
        if let Some(flap) = &mut self.flap {
            let inv = flap.trachea_from_component.inverse();
            let from_c = inv * p.from;
            let to_c = inv * p.to;
            let s2 = Sweep::new(from_c.coords, to_c - from_c, inv * e2);
            let f = sweep_grid(&mut flap.grid, &s2, kr, cr, None);
            report.add(&to_report(f.removed, f.charred, vv));
        }
        report.kerf_radius_m = kr;
        report.char_thickness_m = kerf.char_thickness_m;
        report.kerf_clearance_m = sweep
            .corners()
            .iter()
            .filter_map(|c| {
                self.geometry
                    .trachea_surface_z(c.x, c.y)
                    .map(|zs| c.z - kr - zs)
            })
            .reduce(f64::min);
        let cut = self.current_cut();
        cut.removed_tumor_mm3 += report.removed_tumor_mm3;
        cut.removed_healthy_mm3 += report.removed_base_mm3 + report.removed_trachea_mm3;
        cut.removed_trachea_mm3 += report.removed_trachea_mm3;
        cut.charred_mm3 += report.charred_mm3;
        if let Some(c) = report.kerf_clearance_m {
            let c_mm = c * 1e3;
            cut.min_kerf_clearance_mm =
                Some(cut.min_kerf_clearance_mm.map_or(c_mm, |m| m.min(c_mm)));
        }
        report
    }
}

fn to_report(removed: [u64; 5], charred: u64, vv: f64) -> AblationReport {
    AblationReport {
        removed_tumor_mm3: removed[Material::Tumor as usize] as f64 * vv,
        removed_base_mm3: removed[Material::Base as usize] as f64 * vv,
        removed_trachea_mm3: removed[Material::Trachea as usize] as f64 * vv,
        charred_mm3: charred as f64 * vv,
        ..AblationReport::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kerf_grows_with_power_and_shrinks_with_speed() {
        let c = CauteryConfig::default();
        let a = KerfModel::new(24.0, 0.002, &c);
        let b = KerfModel::new(48.0, 0.002, &c);
        let d = KerfModel::new(24.0, 0.004, &c);
        assert!(b.kerf_radius_m > a.kerf_radius_m && b.char_thickness_m > a.char_thickness_m);
        assert!(d.kerf_radius_m < a.kerf_radius_m && d.char_thickness_m < a.char_thickness_m);
        // Default cautery: ~0.95 mm kerf radius, 0.3 mm char at 24 W, 2 mm/s.
        assert!(
            (a.kerf_radius_m - 0.000946).abs() < 1e-5,
            "{}",
            a.kerf_radius_m
        );
        assert!((a.char_thickness_m - 0.0003).abs() < 1e-9);
    }
}
