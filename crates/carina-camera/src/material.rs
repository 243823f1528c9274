//! What a ray can hit and each surface's look, and the label class (`carina_core::label`) of each.
//!
//! Label image ids (`<stem>_label.png`, COCO `category_id`):
//!
//! | id | class | surfaces |
//! |---|---|---|
//! | 0 | background | nothing hit, grounding plate, black felt, chicken base block |
//! | 1 | trachea | trachea wall voxels |
//! | 2 | tumor | tumor voxels |
//! | 3 | char | charred voxels (any origin) |
//! | 4 | gripper | gripper jaws |
//! | 5 | tool | cautery tool |

/// A surface kind: voxel materials plus the analytic objects of the cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Surface {
    /// Nothing (air / no hit).
    None = 0,
    /// Chicken base block.
    Base = 1,
    /// Trachea wall.
    Trachea = 2,
    /// Tumor.
    Tumor = 3,
    /// Charred tissue.
    Char = 4,
    /// Grounding plate (aluminium).
    Plate = 5,
    /// Black felt under the tissue.
    Felt = 6,
    /// Gripper jaws (steel).
    Gripper = 7,
    /// Cautery tool.
    Tool = 8,
}

pub use carina_core::label::{CLASS_NAMES, LabelClass, OBJECT_CLASSES};

const DECODE: [Surface; 9] = [
    Surface::None,
    Surface::Base,
    Surface::Trachea,
    Surface::Tumor,
    Surface::Char,
    Surface::Plate,
    Surface::Felt,
    Surface::Gripper,
    Surface::Tool,
];

impl Surface {
    /// Decodes a `u8` code (unknown codes read as `None`).
    #[inline]
    pub fn from_code(code: u8) -> Surface {
        DECODE.get(code as usize).copied().unwrap_or(Surface::None)
    }

    /// The surface a tissue voxel material shows.
    #[inline]
    pub fn from_material(m: carina_tissue::Material) -> Surface {
        use carina_tissue::Material as M;
        match m {
            M::Air => Surface::None,
            M::Base => Surface::Base,
            M::Trachea => Surface::Trachea,
            M::Tumor => Surface::Tumor,
            M::Char => Surface::Char,
        }
    }

    /// The label class of this surface.
    #[inline]
    pub fn label(self) -> LabelClass {
        match self {
            Surface::Trachea => LabelClass::Trachea,
            Surface::Tumor => LabelClass::Tumor,
            Surface::Char => LabelClass::Char,
            Surface::Gripper => LabelClass::Gripper,
            Surface::Tool => LabelClass::Tool,
            Surface::None | Surface::Base | Surface::Plate | Surface::Felt => {
                LabelClass::Background
            }
        }
    }

    /// Linear diffuse albedo (RGB in [0, 1]).
    pub fn albedo(self) -> [f32; 3] {
        match self {
            Surface::None => [0.0, 0.0, 0.0],
            Surface::Base => [0.85, 0.60, 0.52],
            Surface::Trachea => [0.90, 0.84, 0.76],
            Surface::Tumor => [0.70, 0.26, 0.30],
            Surface::Char => [0.12, 0.09, 0.08],
            Surface::Plate => [0.62, 0.63, 0.65],
            Surface::Felt => [0.05, 0.05, 0.06],
            Surface::Gripper => [0.72, 0.73, 0.76],
            Surface::Tool => [0.30, 0.45, 0.80],
        }
    }

    /// Amplitude of the colour texture (relative brightness variation).
    pub fn texture_amplitude(self) -> f32 {
        match self {
            Surface::Base | Surface::Trachea | Surface::Tumor => 0.18,
            Surface::Char => 0.35,
            Surface::Felt => 0.4,
            Surface::Plate | Surface::Gripper | Surface::Tool => 0.05,
            Surface::None => 0.0,
        }
    }

    /// True for wet tissue (specular highlights, speckle and specular dropouts).
    #[inline]
    pub fn is_wet(self) -> bool {
        matches!(self, Surface::Base | Surface::Trachea | Surface::Tumor)
    }

    /// True for surfaces that are tissue voxels.
    #[inline]
    pub fn is_tissue(self) -> bool {
        matches!(
            self,
            Surface::Base | Surface::Trachea | Surface::Tumor | Surface::Char
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_labels_follow_the_table() {
        for code in 0..9u8 {
            assert_eq!(Surface::from_code(code) as u8, code);
        }
        assert_eq!(Surface::from_code(200), Surface::None);
        assert_eq!(Surface::Felt.label(), LabelClass::Background);
        assert_eq!(Surface::Char.label() as u8, 3);
        assert_eq!(CLASS_NAMES[Surface::Tool.label() as usize], "tool");
        // Char is dark: far below every tissue albedo.
        let lum = |s: Surface| s.albedo().iter().sum::<f32>();
        assert!(lum(Surface::Char) < 0.25 * lum(Surface::Tumor));
    }
}
