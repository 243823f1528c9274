//! Building the voxel model from scene parameters, and the random model generator.
//!
//! Geometry (trachea frame; `r` = inner radius, `R = r + t` outer radius, `L` = pipe length):
//! * **Trachea wall**: the lower half-shell `r ≤ √(y² + z²) ≤ R`, `z ≤ 0`, `|x| ≤ L/2`, minus
//!   the hole `√(x² + (y − y₀)²) < hole_radius` (`y₀` = `tumor.offset_y_m`, 0 on the axis),
//!   which is plugged with base tissue (the chicken the tumor grows out of).
//! * **Base block**: `|x| ≤ length/2`, `|y| ≤ width/2`, top face at
//!   `z_top = min(−R + thickness/2, 0)` (the pipe is pressed half the block's thickness into
//!   the chicken), bottom at `z_top − thickness`; the pipe's own volume (`√(y²+z²) < R`,
//!   `z ≤ 0`, `|x| ≤ L/2`) is carved out of it.
//! * **Tumor**: the [`TumorShape`] of the config rooted at the lumen floor under the hole's
//!   centre, `(0, y₀, −√(r² − y₀²))`, filling
//!   the free lumen inside it: voxels that are air after wall and base are placed, with
//!   `|x| ≤ L/2`, `|y| < r` and either `z > 0` or `√(y² + z²) < r`.
//!
//! A voxel takes the label of its centre (exact, CT-like ground truth at voxel resolution).

use crate::grid::VoxelGrid;
use crate::material::{Material, Voxel};
use crate::shape::TumorShape;
use crate::{Result, TissueError};
use carina_core::scene::{BaseBlockConfig, PoseConfig, TissueConfig, TracheaConfig, TumorConfig};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Derived dimensions of a tissue model (m), in the trachea frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Lumen (inner) radius.
    pub inner_radius_m: f64,
    /// Outer wall radius.
    pub outer_radius_m: f64,
    /// Half of the pipe length.
    pub half_length_m: f64,
    /// Radius of the wall hole.
    pub hole_radius_m: f64,
    /// Across-airway position of the hole's (and the tumor's) centre.
    pub hole_center_y_m: f64,
    /// Half extents of the base block in x and y.
    pub block_half_m: [f64; 2],
    /// Base block top face height.
    pub block_top_z_m: f64,
    /// Base block bottom face height.
    pub block_bottom_z_m: f64,
}

impl Geometry {
    /// The geometry of a (validated) config.
    pub fn of(cfg: &TissueConfig) -> Self {
        let t = &cfg.trachea;
        let outer = t.inner_radius_m + t.wall_thickness_m;
        let top = (-outer + cfg.base.thickness_m / 2.0).min(0.0);
        Self {
            inner_radius_m: t.inner_radius_m,
            outer_radius_m: outer,
            half_length_m: t.length_m / 2.0,
            hole_radius_m: t.hole_radius_m,
            hole_center_y_m: cfg.tumor.offset_y_m,
            block_half_m: [cfg.base.length_m / 2.0, cfg.base.width_m / 2.0],
            block_top_z_m: top,
            block_bottom_z_m: top - cfg.base.thickness_m,
        }
    }

    /// The true lumen surface height `−√(r² − y²)` over the pipe (`|x| ≤ L/2`, `|y| ≤ r`).
    pub fn trachea_surface_z(&self, x: f64, y: f64) -> Option<f64> {
        let r = self.inner_radius_m;
        (x.abs() <= self.half_length_m && y.abs() <= r).then(|| -(r * r - y * y).max(0.0).sqrt())
    }

    /// The goal surface of a cut `offset_m` clear of the wall: the lumen surface moved inward
    /// along its normal by the offset, `−√((r − offset)² − y²)` over the pipe (`|y| < r −
    /// offset`). The one definition the planner aims at, the resectable share is counted
    /// above and the cut-surface RMSE is measured against.
    pub fn goal_surface_z(&self, x: f64, y: f64, offset_m: f64) -> Option<f64> {
        let r = self.inner_radius_m - offset_m;
        (x.abs() <= self.half_length_m && y.abs() < r && r > 0.0)
            .then(|| -(r * r - y * y).max(0.0).sqrt())
    }

    /// True when `(x, y)` lies over the wall hole.
    pub fn in_hole(&self, x: f64, y: f64) -> bool {
        let dy = y - self.hole_center_y_m;
        x * x + dy * dy < self.hole_radius_m * self.hole_radius_m
    }

    /// Where the tumor is rooted: the lumen floor under the hole's centre.
    pub fn tumor_root(&self) -> Point3<f64> {
        let (r, y) = (self.inner_radius_m, self.hole_center_y_m);
        Point3::new(0.0, y, -(r * r - y * y).max(0.0).sqrt())
    }

    /// The label of a point before any tumor is added (air, base or trachea).
    pub fn static_material(&self, p: &Point3<f64>) -> Material {
        let rho2 = p.y * p.y + p.z * p.z;
        let in_pipe = p.x.abs() <= self.half_length_m && p.z <= 0.0;
        let (ri, ro) = (self.inner_radius_m, self.outer_radius_m);
        if in_pipe && rho2 < ri * ri {
            return Material::Air;
        }
        if in_pipe && rho2 <= ro * ro {
            return if self.in_hole(p.x, p.y) {
                Material::Base
            } else {
                Material::Trachea
            };
        }
        let in_block = p.x.abs() <= self.block_half_m[0]
            && p.y.abs() <= self.block_half_m[1]
            && p.z >= self.block_bottom_z_m
            && p.z <= self.block_top_z_m;
        if in_block {
            Material::Base
        } else {
            Material::Air
        }
    }

    /// True when a tumor may occupy `p` (the free lumen region, see the module docs).
    pub fn tumor_allowed(&self, p: &Point3<f64>) -> bool {
        let ri = self.inner_radius_m;
        p.x.abs() <= self.half_length_m
            && p.y.abs() < ri
            && (p.z > 0.0 || p.y * p.y + p.z * p.z < ri * ri)
    }
}

/// Mixes the scene seed with the tumor's shape seed (SplitMix64 finalizer).
pub fn mix_seed(seed: u64, shape_seed: u64) -> u64 {
    let mut z = seed ^ shape_seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The tumor shape of a config for a scene seed, rooted at [`Geometry::tumor_root`].
pub fn tumor_shape(cfg: &TissueConfig, seed: u64) -> TumorShape {
    let floor = Geometry::of(cfg).tumor_root();
    TumorShape::from_config(&cfg.tumor, floor, mix_seed(seed, cfg.tumor.shape_seed))
}

/// Validates a config (the error names the field) and rasterizes it.
pub(crate) fn build_grid(cfg: &TissueConfig, seed: u64) -> Result<(VoxelGrid, TumorShape)> {
    cfg.validate("tissue config")?;
    let g = Geometry::of(cfg);
    let s = cfg.voxel_size_m;
    let shape = tumor_shape(cfg, seed);
    let margin = 2.0 * s;
    let tumor_top = shape.center_m.z + shape.semi_axes_m.z * shape.max_profile();
    let min = Point3::new(
        -g.block_half_m[0].max(g.half_length_m) - margin,
        -g.block_half_m[1].max(g.outer_radius_m) - margin,
        g.block_bottom_z_m.min(-g.outer_radius_m) - margin,
    );
    let max_z = tumor_top.max(0.0).max(g.block_top_z_m) + 0.002 + margin;
    let dims = [
        ((-min.x * 2.0) / s).ceil() as usize,
        ((-min.y * 2.0) / s).ceil() as usize,
        ((max_z - min.z) / s).ceil() as usize,
    ];
    let total = dims[0] as f64 * dims[1] as f64 * dims[2] as f64;
    if total > 4.0e8 {
        return Err(TissueError::invalid(
            "tissue config",
            "tissue.voxel_size_m",
            format!("grid of {dims:?} voxels is too large (> 4e8); use larger voxels"),
        ));
    }
    let mut grid = VoxelGrid::new(dims, min, s);
    let reach = shape.semi_axes_m * shape.max_profile();
    let (lo, hi) = (shape.center_m - reach, shape.center_m + reach);
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let p = grid.center_of(i, j, k);
                let mut m = g.static_material(&p);
                if m == Material::Air
                    && (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a])
                    && g.tumor_allowed(&p)
                    && shape.contains(&p)
                {
                    m = Material::Tumor;
                }
                if m != Material::Air {
                    grid.set_voxel(i, j, k, Voxel::pristine(m));
                }
            }
        }
    }
    Ok((grid, shape))
}

/// A random tissue model within the paper's ranges (all lengths in m):
/// base 70–80 × 48–55 × 10–14 mm; pipe 70–75 mm long (≤ base length), inner radius 9–12 mm,
/// wall 1.4–1.7 mm, hole radius 55–80 % of the inner radius; tumor diameter 16–24 mm, height
/// 50–100 % of the inner radius, eccentricity 0–0.6, 0–5 lobes of amplitude 0.05–0.2, noise
/// 0.03–0.15; voxel 0.25 mm; pose at the world origin. Deterministic in `seed`.
pub fn random_config(seed: u64) -> TissueConfig {
    let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(seed, 0x0071_550e));
    let base = BaseBlockConfig {
        length_m: rng.random_range(0.070..0.080),
        width_m: rng.random_range(0.048..0.055),
        thickness_m: rng.random_range(0.010..0.014),
    };
    let inner = rng.random_range(0.009..0.012);
    let trachea = TracheaConfig {
        length_m: rng.random_range(0.070f64..0.075).min(base.length_m),
        inner_radius_m: inner,
        wall_thickness_m: rng.random_range(0.0014..0.0017),
        hole_radius_m: inner * rng.random_range(0.55..0.80),
    };
    let lobes = rng.random_range(0..=5u32);
    let tumor = TumorConfig {
        diameter_m: rng.random_range(0.016..0.024),
        height_m: inner * rng.random_range(0.5..1.0),
        eccentricity: rng.random_range(0.0..0.6),
        lobes,
        lobe_amplitude: if lobes == 0 {
            0.0
        } else {
            rng.random_range(0.05..0.2)
        },
        noise_amplitude: rng.random_range(0.03..0.15),
        shape_seed: rng.random_range(0..u32::MAX as u64),
        offset_y_m: 0.0,
    };
    TissueConfig {
        voxel_size_m: 0.00025,
        pose: PoseConfig::default(),
        base,
        trachea,
        tumor,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_off_axis_tumor_grows_through_its_own_hole() {
        let mut cfg = random_config(4);
        let r = cfg.trachea.inner_radius_m;
        let y0 = r - cfg.trachea.hole_radius_m - 0.001;
        cfg.tumor.offset_y_m = y0;
        cfg.validate("test").unwrap();
        let g = Geometry::of(&cfg);
        assert!(g.in_hole(0.0, y0) && !g.in_hole(0.0, -y0));
        let root = g.tumor_root();
        assert!((root.y - y0).abs() < 1e-15);
        // On the lumen floor under the hole's centre.
        assert!((root.y.hypot(root.z) - r).abs() < 1e-12 && root.z < 0.0);
        assert_eq!(tumor_shape(&cfg, 1).center_m, root);
        // A hole pushed past the lumen is refused, naming the field.
        cfg.tumor.offset_y_m = r - cfg.trachea.hole_radius_m + 1e-4;
        let e = cfg.validate("test").unwrap_err().to_string();
        assert!(e.contains("tissue.tumor.offset_y_m"), "{e}");
    }
}
