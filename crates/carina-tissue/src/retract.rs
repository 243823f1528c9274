//! Retraction: the gripper peels the severed tissue back about the current cut front.
//!
//! Model (a rigid hinge peel; the holding rule is [`crate::bond`]): at each retraction the
//! tissue on the flap side of the hinge plane (through `hinge_point`, normal `flap_direction`,
//! both horizontal) that no chain of holding faces — within that half-space — joins to an
//! anchor has been severed from the base. It moves out of the main grid into the [`Flap`]
//! component, joining the tissue severed by earlier cuts, and the whole flap is rotated as one
//! rigid body by `peel_angle_rad` about the hinge line (through `hinge_point`, along
//! `flap_direction × ẑ`), so its free end lifts up and back over the cut front and the
//! freshly cut boundary is exposed to the camera. Each retraction re-hinges the flap at the
//! given front (the pose is not cumulative). Collisions of the flap with other tissue are
//! not modelled.
//!
//! The gripper holds a pull of `tension_force_n` on the flap. Whatever still holds the flap —
//! the faces between its voxels and anchored tissue of the main grid that hold
//! ([`Bonds::holds`], in the pre-procedure lattice) — carries that pull. When their total area
//! `A` is too small to carry it, `A · σ < F` with `σ` the tissue's tensile strength
//! (`tissue.tensile_strength_pa`), the bridge tears and the flap is *detached*: it has come
//! away. A flap with no holding face left is detached whatever the pull; with no pull
//! (`F = 0`) that is the only way. The hinge behind the cut front is the uncut section of the
//! tumor, tens of mm², so the tear only frees a flap the cuts have nearly severed: the last
//! strand of a stem, a sliver missed between kerfs.

use crate::bond::{Bonds, anchored_mask};
use crate::grid::{NEIGHBOURS_6, VoxelGrid, offset};
use crate::hold::JawHold;
use crate::material::{Material, Voxel};
use crate::model::{Flap, TissueModel};
use crate::{Result, TissueError};
use carina_core::Pose;
use nalgebra::{Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Where and how far the gripper peels the severed tissue back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RetractSpec {
    /// A point on the hinge line: the current cut front (trachea frame, m).
    pub hinge_point_in_trachea: Point3<f64>,
    /// Horizontal direction from the hinge into the severed flap (trachea frame; its z
    /// component is ignored).
    pub flap_direction_in_trachea: Vector3<f64>,
    /// Peel angle (rad, 0..=π): how far the flap's free end is lifted about the hinge.
    pub peel_angle_rad: f64,
    /// The pull the gripper holds on the flap (N, ≥ 0; see the module docs).
    pub tension_force_n: f64,
    /// The tissue between the jaws, pulled too ([`crate::hold`]); `None`: only the flap is.
    #[serde(default)]
    pub hold: Option<JawHold>,
}

/// Where the gripper holds the tumor and how hard it pulls.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GripperPull {
    /// The grip point (trachea frame, m).
    pub grip_in_trachea: Point3<f64>,
    /// The tissue between the jaws.
    pub hold: Option<JawHold>,
    /// The pull (N, ≥ 0).
    pub tension_force_n: f64,
}

/// What a retraction did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RetractReport {
    /// Voxels newly moved into the flap.
    pub severed_voxels: u64,
    /// Tumor newly moved into the flap (mm³, by pre-procedure label).
    pub severed_tumor_mm3: f64,
    /// Healthy tissue newly moved into the flap (mm³).
    pub severed_healthy_mm3: f64,
    /// Total tissue in the flap now (mm³).
    pub flap_volume_mm3: f64,
    /// True when the flap no longer touches tissue in the main grid.
    pub flap_detached: bool,
}

/// Peel angle per metre of gripper retraction is 1 / (hinge-to-grip distance), at least this
/// lever (m).
pub const MIN_PEEL_LEVER_M: f64 = 0.002;

impl RetractSpec {
    /// The peel of a gripper holding the tissue at `pull.grip_in_trachea` whose stage has
    /// retracted `stage_m` along the airway, the cut front at `hinge_in_trachea`: the hinge
    /// line runs across the airway through the front, and the flap turns by the retraction over
    /// the hinge-to-grip distance along the airway (rad, at most π); the pull and the jaws'
    /// hold are `pull`'s. `None` when the grip is on the hinge line.
    pub fn gripper_peel(
        hinge_in_trachea: Point3<f64>,
        pull: &GripperPull,
        stage_m: f64,
    ) -> Option<Self> {
        let grip = pull.grip_in_trachea;
        let d = Vector3::new(grip.x - hinge_in_trachea.x, 0.0, 0.0);
        (d.norm() > 1e-9).then(|| Self {
            hinge_point_in_trachea: hinge_in_trachea,
            flap_direction_in_trachea: d,
            peel_angle_rad: (stage_m / d.norm().max(MIN_PEEL_LEVER_M))
                .clamp(0.0, std::f64::consts::PI),
            tension_force_n: pull.tension_force_n,
            hold: pull.hold,
        })
    }
}

/// The rigid hinge rotation of a retraction, `trachea_from_component`.
pub fn hinge_pose(spec: &RetractSpec) -> Option<Pose> {
    let s = Vector3::new(
        spec.flap_direction_in_trachea.x,
        spec.flap_direction_in_trachea.y,
        0.0,
    );
    let axis = Unit::try_new(s.cross(&Vector3::z()), 1e-12)?;
    let r = UnitQuaternion::from_axis_angle(&axis, spec.peel_angle_rad);
    let h = spec.hinge_point_in_trachea.coords;
    Some(Translation3::from(h) * r * Translation3::from(-h))
}

impl TissueModel {
    /// Peels the severed tissue back (see the module docs); books the severed tumor on the
    /// current cut.
    pub fn retract(&mut self, spec: &RetractSpec) -> Result<RetractReport> {
        const CTX: &str = "retract";
        let finite = spec.hinge_point_in_trachea.iter().all(|c| c.is_finite())
            && spec.flap_direction_in_trachea.iter().all(|c| c.is_finite());
        if !finite {
            return Err(TissueError::invalid(
                CTX,
                "hinge_point/flap_direction",
                "must be finite",
            ));
        }
        if !(spec.peel_angle_rad.is_finite()
            && (0.0..=std::f64::consts::PI).contains(&spec.peel_angle_rad))
        {
            return Err(TissueError::invalid(
                CTX,
                "peel_angle_rad",
                "must be in [0, π]",
            ));
        }
        if !(spec.tension_force_n.is_finite() && spec.tension_force_n >= 0.0) {
            return Err(TissueError::invalid(
                CTX,
                "tension_force_n",
                "must be finite and ≥ 0",
            ));
        }
        let pose = hinge_pose(spec).ok_or_else(|| {
            TissueError::invalid(
                CTX,
                "flap_direction_in_trachea",
                "must have a non-zero horizontal part",
            )
        })?;
        self.flush_ablation();
        let s = Vector3::new(
            spec.flap_direction_in_trachea.x,
            spec.flap_direction_in_trachea.y,
            0.0,
        )
        .normalize();
        let h = spec.hinge_point_in_trachea;
        let grid = &self.grid;
        // (centre(i, j, k) − h)·s is affine in (i, j) (s is horizontal).
        let c0 = (grid.center_of(0, 0, 0) - h).dot(&s);
        let (ax, ay) = (s.x * grid.voxel_size_m(), s.y * grid.voxel_size_m());
        let side = |i: usize, j: usize, _k: usize| c0 + i as f64 * ax + j as f64 * ay > 0.0;
        let anchored = anchored_mask(grid, &self.kerf_bottom, side);
        // The sheet under a kerf is below the cut: it stays, whatever it is joined to.
        let bonds = Bonds::of(grid, &self.kerf_bottom);
        let [nx, ny, nz] = grid.dims();
        let mut severed: Vec<usize> = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let n = grid.linear_index(i, j, k);
                    if !anchored[n]
                        && grid.voxels()[n].material().is_tissue()
                        && side(i, j, k)
                        && !bonds.under_kerf(n)
                    {
                        severed.push(n);
                    }
                }
            }
        }
        let (mut tumor, mut healthy) = self.move_to_flap(&severed);
        // The jaws pull on what they hold too: a held piece whose last strip (with the flap's
        // own bonds) cannot carry the pull tears free and joins the flap.
        if let Some(hold) = spec.hold.filter(|_| spec.tension_force_n > 0.0) {
            let piece = self.held_piece(&hold, side);
            let carried = self.carried_faces(spec.tension_force_n);
            if !piece.is_empty() && self.faces_holding_piece_and_flap(&piece, carried) < carried {
                let (t, h) = self.move_to_flap(&piece);
                (tumor, healthy) = (tumor + t, healthy + h);
                severed.extend(piece);
            }
        }
        let vv = self.grid.voxel_volume_mm3();
        if let Some(f) = &mut self.flap {
            f.trachea_from_component = pose;
            f.tension_force_n = spec.tension_force_n;
        }
        self.current_cut().tumor_severed_mm3 += tumor as f64 * vv;
        let flap_volume_mm3 = self.flap.as_ref().map_or(0.0, |f| {
            f.grid
                .voxels()
                .iter()
                .filter(|v| v.material().is_tissue())
                .count() as f64
                * vv
        });
        Ok(RetractReport {
            severed_voxels: severed.len() as u64,
            severed_tumor_mm3: tumor as f64 * vv,
            severed_healthy_mm3: healthy as f64 * vv,
            flap_volume_mm3,
            flap_detached: self.flap_detached(),
        })
    }

    /// True when a flap with tissue in it exists and what still holds it cannot carry the
    /// gripper's pull (see the module docs): the faces by which anchored tissue of the main
    /// grid holds its tissue ([`Bonds::holds`], as face neighbours in the pre-procedure
    /// lattice) are none, or their area times the tensile strength is less than the pull. A
    /// flap whose tissue was all vaporized has not come away.
    pub fn flap_detached(&self) -> bool {
        if self.flap.is_none() {
            return false;
        }
        self.flap_detached_given(&anchored_mask(&self.grid, &self.kerf_bottom, |_, _, _| {
            true
        }))
    }

    /// [`TissueModel::flap_detached`] with the main grid's anchored mask already computed.
    pub(crate) fn flap_detached_given(&self, anchored: &[bool]) -> bool {
        let Some(f) = &self.flap else {
            return false;
        };
        let carried = self.carried_faces(f.tension_force_n);
        f.grid.voxels().iter().any(|v| v.material().is_tissue())
            && self.flap_holding_faces(anchored, carried) < carried
    }

    /// Fewest holding faces that carry a pull of `tension_force_n` at the tissue's tensile
    /// strength (at least 1: with no pull only a flap held by nothing comes away).
    pub(crate) fn carried_faces(&self, tension_force_n: f64) -> usize {
        let face_m2 = self.grid.voxel_size_m().powi(2);
        let faces = tension_force_n / (self.config.tensile_strength_pa * face_m2);
        (faces.ceil() as usize).max(1)
    }

    /// Faces by which anchored main-grid tissue (`anchored`) holds the flap's tissue
    /// ([`Bonds::holds`], as face neighbours in the pre-procedure lattice), counted up to
    /// `limit`; 0 without a flap.
    pub(crate) fn flap_holding_faces(&self, anchored: &[bool], limit: usize) -> usize {
        let Some(f) = &self.flap else {
            return 0;
        };
        let off = lattice_offset(&self.grid, &f.grid);
        let bonds = Bonds::of(&self.grid, &self.kerf_bottom);
        // Only tissue that is itself held in place can hold the flap: a free piece it touches
        // comes away with it.
        let [fx, fy, fz] = f.grid.dims();
        let mut holding = 0usize;
        for k in 0..fz {
            for j in 0..fy {
                for i in 0..fx {
                    if !f.grid.is_occupied(i, j, k) {
                        continue;
                    }
                    let fv = f.grid.voxels()[f.grid.linear_index(i, j, k)];
                    let at = [i + off[0], j + off[1], k + off[2]];
                    holding += self.anchored_faces(&bonds, anchored, at, fv);
                    if holding >= limit {
                        return holding;
                    }
                }
            }
        }
        holding
    }

    /// Faces by which anchored main-grid tissue (`anchored`) holds tissue `v` lying at
    /// main-grid voxel `at` ([`Bonds::holds`], as face neighbours in that lattice).
    pub(crate) fn anchored_faces(
        &self,
        bonds: &Bonds,
        anchored: &[bool],
        at: [usize; 3],
        v: Voxel,
    ) -> usize {
        let [i, j, k] = at;
        let n = self.grid.linear_index(i, j, k);
        NEIGHBOURS_6
            .iter()
            .filter(|d| {
                offset(i, j, k, **d).is_some_and(|[x, y, z]| {
                    let m = self.grid.linear_index(x, y, z);
                    anchored[m] && bonds.holds(n, v, m, self.grid.voxels()[m])
                })
            })
            .count()
    }

    /// Moves main-grid voxels `idx` into the flap (grown to cover them); returns the tumor and
    /// healthy voxels moved.
    fn move_to_flap(&mut self, idx: &[usize]) -> (u64, u64) {
        if idx.is_empty() {
            return (0, 0);
        }
        let [nx, ny, _] = self.grid.dims();
        let ijk = |n: usize| [n % nx, (n / nx) % ny, n / (nx * ny)];
        let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
        for &n in idx {
            for (a, c) in ijk(n).into_iter().enumerate() {
                lo[a] = lo[a].min(c);
                hi[a] = hi[a].max(c);
            }
        }
        let mut flap = self.take_flap_covering(lo, hi);
        let off = lattice_offset(&self.grid, &flap.grid);
        let (mut tumor, mut healthy) = (0, 0);
        for &n in idx {
            let v = self.grid.voxels()[n];
            match v.origin() {
                Material::Tumor => tumor += 1,
                m if m.is_healthy() => healthy += 1,
                _ => {}
            }
            let [i, j, k] = ijk(n);
            flap.grid.set_voxel(i - off[0], j - off[1], k - off[2], v);
            self.grid.voxels_mut()[n] = v.moved_out();
        }
        self.tops.mark(([lo[0], lo[1]], [hi[0], hi[1]]));
        self.flap = Some(flap);
        (tumor, healthy)
    }

    /// The current flap grown to cover main-grid indices `lo..=hi` (a fresh one if none).
    fn take_flap_covering(&mut self, lo: [usize; 3], hi: [usize; 3]) -> Flap {
        let s = self.grid.voxel_size_m();
        let origin = self.grid.origin_m();
        let (mut lo, mut hi) = (lo, hi);
        let old = self.flap.take();
        if let Some(f) = &old {
            let off = lattice_offset(&self.grid, &f.grid);
            let d = f.grid.dims();
            for a in 0..3 {
                lo[a] = lo[a].min(off[a]);
                hi[a] = hi[a].max(off[a] + d[a] - 1);
            }
        }
        let dims = [hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1];
        let o = origin + Vector3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64) * s;
        let mut grid = VoxelGrid::new(dims, o, s);
        let pose = old
            .as_ref()
            .map_or(Pose::identity(), |f| f.trachea_from_component);
        let old_tension = old.as_ref().map_or(0.0, |f| f.tension_force_n);
        if let Some(f) = old {
            let off = lattice_offset(&self.grid, &f.grid);
            let [fx, fy, fz] = f.grid.dims();
            for k in 0..fz {
                for j in 0..fy {
                    for i in 0..fx {
                        if let Some(v) = f.grid.voxel(i, j, k).filter(|v| *v != Voxel::AIR) {
                            grid.set_voxel(
                                i + off[0] - lo[0],
                                j + off[1] - lo[1],
                                k + off[2] - lo[2],
                                v,
                            );
                        }
                    }
                }
            }
        }
        Flap {
            grid,
            trachea_from_component: pose,
            tension_force_n: old_tension,
        }
    }
}

/// Index offset of a lattice-aligned sub-grid inside the main grid.
pub(crate) fn lattice_offset(main: &VoxelGrid, sub: &VoxelGrid) -> [usize; 3] {
    let d = (sub.origin_m() - main.origin_m()) / main.voxel_size_m();
    [d.x, d.y, d.z].map(|c| c.round().max(0.0) as usize)
}
