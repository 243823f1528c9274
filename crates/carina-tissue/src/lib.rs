//! `carina-tissue`: the voxel model of the paper's ex-vivo CAO tissue phantom (a chicken base,
//! a porcine trachea half-pipe with a central hole, and a tumor growing through the hole into
//! the lumen), ablated by a virtual electrocautery and retracted by a gripper, with the outcome
//! metrics the paper reports. The voxel labels are exact ground truth: they play the role of
//! the paper's pre- and post-procedure CT.
//!
//! # Frames and storage
//! Everything is in the `trachea` frame (+x along the airway, +y across, +z up; origin on the
//! airway axis at the middle of the pipe; `world_from_trachea` = the scene's `tissue.pose`).
//! The [`VoxelGrid`] is dense, one byte per voxel ([`Voxel`]: current material, pre-procedure
//! material, moved flag), x fastest; [`VoxelGrid::material_at_index`] is the ray caster's
//! query. The default 0.25 mm voxels give 304 × 204 × 86 voxels (5.3 MB) for model 1.
//! Geometry construction is documented in [`build`]; [`random_config`] draws models within
//! the paper's ranges.
//!
//! # Ablation model ([`TissueModel::ablate_segment`])
//! The energized electrode is the segment from the tip back along the electrode axis for
//! `cautery.active_length_m`. During one simulation step the tip moves from `tip_from` to
//! `tip_to`; the step sweeps the parallelogram spanned by the motion and the active segment.
//! From the linear energy density `E' = P / v` (J/m; `v` clamped to
//! [`ablation::MIN_SPEED_M_PER_S`]; a tip at rest burns by how long it has dwelt,
//! [`carina_core::kerf::dwell_speed_m_per_s`]; the caller passes the tip's speed over its
//! electrode's footprint, one electrode diameter of path, [`carina_core::kerf::FootprintSpeed`],
//! since a point of tissue takes up energy for as long as the electrode takes to pass it):
//! * the vaporized cross-section is `A = η·E'/e_v` (η = `efficiency`, e_v =
//!   `vaporization_energy_j_per_m3`, the energy to heat water-rich tissue to 100 °C and boil
//!   it, ≈ 2.6 GJ/m³), and the kerf radius is `r_k = √(r_e² + A/π)` around the swept segment
//!   (r_e = `electrode_radius_m`: the electrode's own cross-section plus the vaporized area);
//!   voxels whose centre lies within `r_k` of the swept parallelogram become air;
//! * tissue within `r_k + t_c` with `t_c = k_c·E'` (k_c = `char_m_per_j_per_m`) turns to char
//!   (keeping its origin label).
//!
//! Removal is strictly increasing in power and decreasing in speed. With the defaults (24 W,
//! 2 mm/s, η = 0.5, r_e = 0.4 mm) `r_k` ≈ 0.95 mm (a ≈ 1.9 mm wide kerf) and `t_c` = 0.3 mm,
//! in the range reported for monopolar cutting of soft tissue. The lumped "energy per
//! vaporized volume" model is the steady-state form of the thermal ablation models used for
//! electrosurgery and laser cutting (J. A. Pearce, *Electrosurgery*, Chapman & Hall, 1986;
//! A. J. Welch & M. J. C. van Gemert, *Optical-Thermal Response of Laser-Irradiated Tissue*,
//! Springer, the chapters on steady-state ablation): e_v ≈ ρ·(c·ΔT + L_v) ≈
//! 1050 kg/m³ · (4.2 kJ/kg/K · 63 K + 2.26 MJ/kg) ≈ 2.6 GJ/m³. The char layer proportional to
//! linear energy is a first-order fit to the growth of the thermal-damage margin with
//! delivered energy, not a derived law; its coefficient is a scene parameter.
//!
//! Work touches only the voxels in the bounding box of the swept volume (air voxels are
//! skipped at the cost of one byte read), so cost scales with the swept volume, not the grid.
//! Steps that continue one straight motion with the same power and a kerf within 1 µm are
//! coalesced into chunks of ≤ half a voxel of tip travel (the same voxels as applying each
//! step, but for a voxel whose centre lies within 1 µm of the kerf's surface; the grid may lag the
//! tip by < half a voxel until [`TissueModel::flush_ablation`], which `begin_cut`, `retract`,
//! `summary` and the exports apply themselves). Zero power removes nothing.
//!
//! # What holds the tumor, and how the cuts free it ([`bond`], [`TissueModel::retract`])
//! * **Bonds.** The tumor is the chicken base's protrusion through the trachea's hole, the
//!   trachea is glued onto the base, and where the protrusion overhangs the lumen it only rests
//!   on the mucosa: tumor–base and trachea–base faces bond, tumor–trachea faces do not.
//! * **Tension tears the sheet at the notch.** A cut that keeps the clearance leaves a thin
//!   sheet of tumor under its kerf; where that sheet meets tissue the cautery never reached,
//!   the section drops from the full height to the sheet and the gripper's pull tears it there
//!   (the lateral face between a voxel under a kerf and one in an uncut column does not hold).
//! * **Undercutting.** So the cuts free the tumor once their kerfs, side by side, have severed
//!   the stem over the hole: the planner spaces its passes for that (`carina-planner`'s
//!   `pass_spacing_m`), and a piece joined to no anchor by holding faces is detached.
//! * **The hinge.** Each retraction peels the severed tissue back about the current cut front
//!   (the last place the cautery acted on tissue): the tissue on the gripper side of that
//!   front which no holding face joins to an anchor *on that side* moves into a separate rigid
//!   [`Flap`] and turns up about the front by the stage's travel over the hinge-to-grip
//!   distance, opening the cut so that the next pass reaches tissue still attached. The flap
//!   keeps the pre-procedure lattice positions (component frame, `trachea_from_component`); a
//!   ray caster transforms its ray and walks [`Flap::grid`] like the main grid
//!   ([`TissueModel::material_at_point`] looks in both).
//! * **The pull tears the last bridge.** The gripper holds a pull `F` on the flap
//!   (`planner.tension_force_n`, 1 N by default); the faces still holding the flap to anchored
//!   tissue carry it. The flap is *detached* once their area `A` cannot (`A · σ < F`, with the
//!   tissue's tensile strength `σ`, `tissue.tensile_strength_pa`, 0.25 MPa by default: at 1 N
//!   a bridge under 4 mm² tears), or once none is left. The uncut section behind the cut front
//!   that hinges the flap is tens of mm², so only a nearly severed flap comes away early.
//! * **The jaws pull what they hold** ([`hold`]). The tumor between the jaws is pulled whether a
//!   cut has severed it or not; the cuts cannot pass under the jaws, so it keeps a strip of its
//!   stem. When that strip and the flap's own bonds together cannot carry the pull, the held
//!   piece tears free with the flap.
//!
//! # Metrics ([`TissueModel::summary`] → [`OutcomeSummary`])
//! * **Tumor volume removed** (`tumor_volume_removed_pct`): as in the paper's pre/post CT
//!   comparison, the volume of tissue removed — vaporized plus detached (the detached flap and
//!   any tissue no longer connected to the base) — as a percentage of the pre-procedure tumor
//!   volume; it exceeds 100 % when healthy tissue went too. `tumor_only_removed_pct` counts
//!   only tissue labelled tumor before the procedure; `healthy_volume_removed_mm3` reports the
//!   healthy part (base + trachea) separately.
//! * **Perforation** (`perforated`, `min_wall_thickness_mm`): the wall is sampled along radial
//!   lines (one per voxel of lumen surface, outside the hole); a line with no wall tissue left
//!   (char counts as wall) is a perforation — the cut went through the full wall thickness.
//!   The smallest remaining thickness over all lines is reported too: the nominal thickness
//!   less the wall voxels the procedure removed along the line, so the voxel staircase of an
//!   untouched wall (up to a voxel short of nominal on a sampled line) does not read as thinning.
//!
//!   Wall thickness is a scene parameter. The shipped models and [`random_config`] use
//!   1.4–1.7 mm (the paper gives none). That is a decision, not a measurement: at the paper's
//!   24 W and 2 mm/s the kerf radius is 0.95 mm, so a tip path 1 mm below the lumen cuts
//!   ≈ 1.95 mm deep. Walls this thin make a 1 mm error toward the trachea a perforation, while
//!   the planned +1 mm clearance leaves the wall whole. A thicker wall (real porcine rings can
//!   be thicker) is one field in the scene; it only makes the model more forgiving.
//! * **Lumen reopening** (`lumen_reopening_pct`): the clinical criterion (Mudambi et al.
//!   2017: > 50 % of the nominal diameter). Per cross-section of the half-pipe,
//!   `100·√(A_free / A_lumen)`, the free area's equivalent diameter over the nominal one
//!   (A_lumen = the half-disc under the rim); the worst cross-section is reported.
//! * **Cut-surface RMSE** (`cut_surface_rmse_mm`): as in the paper, for every charred point of
//!   the post-procedure surface seen from above (the top voxel of each column over the pipe,
//!   when charred), the z difference to the goal surface (true lumen surface + planned offset,
//!   or a fitted surface via [`TissueModel::summary_with_surface`]); RMSE over those points.
//! * **Per-cut breakdown** (`cuts`): [`CutRecord`] per [`TissueModel::begin_cut`].

pub mod ablation;
pub mod bond;
pub mod build;
pub mod error;
pub mod export;
pub mod grid;
pub mod hold;
pub mod io;
pub mod material;
pub mod metrics;
pub mod model;
pub mod retract;
pub mod shape;
mod sweep;
mod tops;

pub use ablation::{AblationReport, KerfModel};
pub use build::{Geometry, random_config};
pub use error::{Result, TissueError};
pub use export::{SurfacePoint, VoxelMesh};
pub use grid::{Aabb, VoxelGrid};
pub use hold::JawHold;
pub use material::{Material, Voxel};
pub use metrics::{CutGoal, OutcomeSummary};
pub use model::{CutRecord, Flap, TissueModel};
pub use retract::{GripperPull, RetractReport, RetractSpec};
pub use shape::TumorShape;
