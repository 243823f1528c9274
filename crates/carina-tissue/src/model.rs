//! The tissue model: the main voxel grid, the retracted flap component and the cut log.

use crate::build::{Geometry, build_grid};
use crate::grid::{Aabb, VoxelGrid};
use crate::material::{MATERIALS, Material};
use crate::shape::TumorShape;
use crate::tops::ColumnTops;
use crate::{Result, TissueError};
use carina_core::Pose;
use carina_core::scene::Scene;
use carina_core::scene::TissueConfig;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// The tissue severed from the base and peeled back by the gripper: a rigid component.
///
/// Its voxels live in `grid`, a sub-box of the main grid's lattice expressed in the
/// *component* frame, which is the trachea frame as it was before the tissue moved (a voxel
/// keeps the indices/position it had in the pre-procedure model). `trachea_from_component`
/// maps those positions to where the tissue is now. The main grid reads air (with the
/// "moved" flag) where the flap's tissue used to be.
#[derive(Debug, Clone, PartialEq)]
pub struct Flap {
    pub(crate) grid: VoxelGrid,
    pub(crate) trachea_from_component: Pose,
    /// The gripper's pull on the flap at the latest retraction (N).
    pub(crate) tension_force_n: f64,
}

impl Flap {
    /// The flap's voxels (component frame).
    pub fn grid(&self) -> &VoxelGrid {
        &self.grid
    }

    /// Where the flap is: maps component-frame points to the trachea frame.
    pub fn trachea_from_component(&self) -> Pose {
        self.trachea_from_component
    }

    /// Material at a point given in the trachea frame.
    pub fn material_at_point(&self, point_in_trachea: &Point3<f64>) -> Material {
        let p = self
            .trachea_from_component
            .inverse_transform_point(point_in_trachea);
        self.grid.material_at_point(&p)
    }
}

/// What one cut (one [`TissueModel::begin_cut`] … next `begin_cut`) did.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CutRecord {
    /// 0-based cut index.
    pub index: usize,
    /// Tumor vaporized during the cut (mm³).
    pub removed_tumor_mm3: f64,
    /// Healthy tissue (base + trachea) vaporized during the cut (mm³).
    pub removed_healthy_mm3: f64,
    /// Trachea wall vaporized during the cut (mm³).
    pub removed_trachea_mm3: f64,
    /// Tissue newly charred during the cut (mm³).
    pub charred_mm3: f64,
    /// Energized tip path length (mm).
    pub path_length_mm: f64,
    /// Electrical energy delivered while the tip moved (J).
    pub energy_j: f64,
    /// Lowest kerf point relative to the true lumen surface under it (mm; negative = into the
    /// wall); `None` when the tip never passed over the pipe.
    pub min_kerf_clearance_mm: Option<f64>,
    /// Tumor moved into the flap by the retraction after this cut (mm³).
    pub tumor_severed_mm3: f64,
}

/// The voxel tissue model of one ex-vivo CAO phantom. Models are equal when their state is
/// (the column-top cache is derived from the grid and never differs between equal grids).
#[derive(Debug, Clone, PartialEq)]
pub struct TissueModel {
    pub(crate) config: TissueConfig,
    pub(crate) seed: u64,
    pub(crate) geometry: Geometry,
    pub(crate) grid: VoxelGrid,
    pub(crate) flap: Option<Flap>,
    pub(crate) initial_counts: [u64; 5],
    pub(crate) cuts: Vec<CutRecord>,
    pub(crate) pending: Option<crate::ablation::PendingSweep>,
    /// Per column of the main grid (`i + nx·j`): the lowest voxel layer any kerf reached, air
    /// included (`u16::MAX`: never); what lies below it is under a kerf ([`crate::bond`]).
    pub(crate) kerf_bottom: Vec<u16>,
    /// Each main-grid column's highest tissue voxel (a cache of `grid`).
    pub(crate) tops: ColumnTops,
}

impl TissueModel {
    /// The model of a scene's `[tissue]` table, seeded with the scene seed.
    pub fn from_scene(scene: &Scene) -> Result<TissueModel> {
        let ctx = scene.source.display().to_string();
        scene
            .tissue
            .validate(if ctx.is_empty() { "scene" } else { &ctx })?;
        Self::from_config(&scene.tissue, scene.seed)
    }

    /// Builds a model from a tissue config; errors name the offending field.
    pub fn from_config(config: &TissueConfig, seed: u64) -> Result<TissueModel> {
        let (grid, _) = build_grid(config, seed)?;
        let mut initial_counts = [0u64; 5];
        for v in grid.voxels() {
            initial_counts[v.material() as usize] += 1;
        }
        let [nx, ny, nz] = grid.dims();
        if nz >= usize::from(u16::MAX) {
            return Err(TissueError::invalid(
                "tissue",
                "voxel_size_m",
                format!(
                    "{nz} voxel layers; the kerf record holds at most {}",
                    u16::MAX - 1
                ),
            ));
        }
        Ok(Self {
            config: config.clone(),
            seed,
            geometry: Geometry::of(config),
            grid,
            flap: None,
            initial_counts,
            cuts: Vec::new(),
            pending: None,
            kerf_bottom: vec![u16::MAX; nx * ny],
            tops: ColumnTops::unknown(),
        })
    }

    /// The config the model was built from.
    pub fn config(&self) -> &TissueConfig {
        &self.config
    }

    /// The seed the model was built with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Derived dimensions.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The tumor shape this model was rasterized from.
    pub fn tumor_shape(&self) -> TumorShape {
        crate::build::tumor_shape(&self.config, self.seed)
    }

    /// The main voxel grid (trachea frame; tissue still in place).
    pub fn grid(&self) -> &VoxelGrid {
        &self.grid
    }

    /// Per main-grid column (`i + nx·j`): the layer index + 1 of its highest tissue voxel
    /// (0: none). Kept current as cuts and retractions change the grid; only the columns they
    /// touched are recomputed.
    pub fn column_tops(&mut self) -> &[u32] {
        self.tops.read(&self.grid)
    }

    /// The retracted flap, once a retraction has severed tissue.
    pub fn flap(&self) -> Option<&Flap> {
        self.flap.as_ref()
    }

    /// `world_from_trachea`, from the config's `pose`.
    pub fn world_from_trachea(&self) -> Pose {
        self.config.pose.to_pose()
    }

    /// Axis-aligned bounds of the main grid (trachea frame, m).
    pub fn bounds(&self) -> Aabb {
        self.grid.bounds()
    }

    /// The material at a point of the trachea frame: the flap where it holds tissue, else the
    /// main grid.
    pub fn material_at_point(&self, point_in_trachea: &Point3<f64>) -> Material {
        if let Some(f) = &self.flap {
            let m = f.material_at_point(point_in_trachea);
            if m.is_tissue() {
                return m;
            }
        }
        self.grid.material_at_point(point_in_trachea)
    }

    /// Top of the highest tissue voxel of the main grid in the column over `(x, y)` (m).
    pub fn column_top_z(&self, x: f64, y: f64) -> Option<f64> {
        self.grid.column_top_z(x, y)
    }

    /// The true (analytic) lumen surface `z = −√(r² − y²)` over the pipe, `None` off the pipe.
    /// Defined over the hole too (the surface the planner should follow).
    pub fn trachea_surface_z(&self, x: f64, y: f64) -> Option<f64> {
        self.geometry.trachea_surface_z(x, y)
    }

    /// Volume per material in the pre-procedure model (mm³), indexed by `Material as usize`.
    pub fn initial_volume_mm3(&self, m: Material) -> f64 {
        self.initial_counts[m as usize] as f64 * self.grid.voxel_volume_mm3()
    }

    /// Current volume per material in the main grid plus the flap (mm³).
    pub fn volume_mm3(&self, m: Material) -> f64 {
        let mut n = self.grid.count(m);
        if let Some(f) = &self.flap {
            n += f.grid.count(m);
        }
        n as f64 * self.grid.voxel_volume_mm3()
    }

    /// Volumes of all materials (mm³) in [`MATERIALS`] order.
    pub fn volumes_mm3(&self) -> [f64; 5] {
        MATERIALS.map(|m| self.volume_mm3(m))
    }

    /// The cut log.
    pub fn cuts(&self) -> &[CutRecord] {
        &self.cuts
    }

    /// Starts a new cut: later ablation is booked on it (pending ablation is applied to the
    /// previous cut first).
    pub fn begin_cut(&mut self) -> usize {
        self.flush_ablation();
        let index = self.cuts.len();
        self.cuts.push(CutRecord {
            index,
            ..CutRecord::default()
        });
        index
    }

    /// The open cut record (starting cut 0 when none is open).
    pub(crate) fn current_cut(&mut self) -> &mut CutRecord {
        if self.cuts.is_empty() {
            self.begin_cut();
        }
        let n = self.cuts.len() - 1;
        &mut self.cuts[n]
    }
}
