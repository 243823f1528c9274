//! The tissue model as decimated coloured points, one entity per material.

use crate::convert::{decimate, stride};
use crate::paths;
use crate::recorder::Recorder;
use nalgebra::Point3;
use re_sdk_types::archetypes::Points3D;
use re_sdk_types::datatypes::Rgba32;

/// What a set of tissue points is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TissueMaterial {
    /// Tumor still in place.
    Tumor,
    /// Trachea wall.
    Trachea,
    /// The base block the trachea rests on (healthy tissue).
    Base,
    /// Charred tissue around the cuts.
    Char,
    /// Tissue removed so far (where it was).
    Removed,
}

impl TissueMaterial {
    /// Every material, in entity order.
    pub const ALL: [TissueMaterial; 5] = [
        TissueMaterial::Tumor,
        TissueMaterial::Trachea,
        TissueMaterial::Base,
        TissueMaterial::Char,
        TissueMaterial::Removed,
    ];

    /// The entity name (`world/tissue/<name>`).
    pub fn name(self) -> &'static str {
        match self {
            TissueMaterial::Tumor => "tumor",
            TissueMaterial::Trachea => "trachea",
            TissueMaterial::Base => "base",
            TissueMaterial::Char => "char",
            TissueMaterial::Removed => "removed",
        }
    }

    /// RGBA colour (removed tissue is faint).
    pub fn rgba(self) -> [u8; 4] {
        match self {
            TissueMaterial::Tumor => [230, 70, 80, 255],
            TissueMaterial::Trachea => [240, 200, 180, 255],
            TissueMaterial::Base => [200, 150, 120, 255],
            TissueMaterial::Char => [50, 35, 25, 255],
            TissueMaterial::Removed => [120, 120, 255, 60],
        }
    }
}

impl Recorder {
    /// Replaces the points of one tissue material (world frame), decimated by stride to at most
    /// [`crate::RecorderOptions::max_tissue_points`]; the point radius grows with the stride so
    /// the decimated set still looks solid. Call after each cut (an empty set clears it).
    pub fn log_tissue(
        &self,
        material: TissueMaterial,
        points_in_world: &[Point3<f64>],
        voxel_size_m: f64,
    ) {
        let max = self.with(|st, _| st.options.max_tissue_points);
        let s = stride(points_in_world.len(), max);
        let pts = decimate(points_in_world.iter(), max);
        let radius = 0.5 * voxel_size_m.abs() * (s as f64).cbrt();
        let [r, g, b, a] = material.rgba();
        let points = Points3D::new(pts)
            .with_radii([radius as f32])
            .with_colors([Rgba32::from_unmultiplied_rgba(r, g, b, a)]);
        let entity = paths::tissue(material.name());
        self.with(|st, rec| st.log(rec, &entity, &points));
    }
}
