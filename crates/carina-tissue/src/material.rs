//! Materials and the one-byte voxel encoding.
//!
//! A voxel is one byte: bits 0–2 hold the current [`Material`], bits 3–5 the material the voxel
//! had in the pre-procedure model (its *origin*, the "pre-procedure CT" label), and bit 6 is
//! set when the voxel's tissue was moved out of the grid into the retracted flap component
//! (the main grid then reads [`Material::Air`] there).

use serde::{Deserialize, Serialize};

/// Tissue material of a voxel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Material {
    /// Empty space (also vaporized tissue).
    Air = 0,
    /// Chicken base block (healthy; also the tissue plugging the wall hole).
    Base = 1,
    /// Porcine trachea wall (cartilage; healthy).
    Trachea = 2,
    /// Tumor protrusion.
    Tumor = 3,
    /// Charred tissue left around a cautery cut (its origin says what it was).
    Char = 4,
}

/// All materials, indexed by their `u8` code.
pub const MATERIALS: [Material; 5] = [
    Material::Air,
    Material::Base,
    Material::Trachea,
    Material::Tumor,
    Material::Char,
];

const DECODE: [Material; 8] = [
    Material::Air,
    Material::Base,
    Material::Trachea,
    Material::Tumor,
    Material::Char,
    Material::Air,
    Material::Air,
    Material::Air,
];

impl Material {
    /// Decodes the low three bits of a code (codes 5–7 read as air).
    #[inline]
    pub fn from_bits(bits: u8) -> Material {
        DECODE[(bits & 7) as usize]
    }

    /// True for anything but air.
    #[inline]
    pub fn is_tissue(self) -> bool {
        self != Material::Air
    }

    /// True for healthy tissue (base or trachea).
    #[inline]
    pub fn is_healthy(self) -> bool {
        matches!(self, Material::Base | Material::Trachea)
    }

    /// Lower-case name (`"tumor"`).
    pub fn name(self) -> &'static str {
        match self {
            Material::Air => "air",
            Material::Base => "base",
            Material::Trachea => "trachea",
            Material::Tumor => "tumor",
            Material::Char => "char",
        }
    }

    /// A display colour (sRGB) for plots and point exports.
    pub fn color_rgb(self) -> [u8; 3] {
        match self {
            Material::Air => [0, 0, 0],
            Material::Base => [230, 170, 150],
            Material::Trachea => [235, 225, 205],
            Material::Tumor => [185, 70, 80],
            Material::Char => [45, 35, 30],
        }
    }
}

/// The packed one-byte voxel (current material, origin material, moved flag).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Voxel(pub u8);

const MOVED_BIT: u8 = 1 << 6;

impl Voxel {
    /// Air that was air in the pre-procedure model.
    pub const AIR: Voxel = Voxel(0);

    /// A pristine voxel of `m` (origin = current = `m`).
    #[inline]
    pub fn pristine(m: Material) -> Voxel {
        Voxel((m as u8) | ((m as u8) << 3))
    }

    /// The current material.
    #[inline]
    pub fn material(self) -> Material {
        Material::from_bits(self.0)
    }

    /// The pre-procedure material.
    #[inline]
    pub fn origin(self) -> Material {
        Material::from_bits(self.0 >> 3)
    }

    /// True when the tissue was moved into the retracted flap component.
    #[inline]
    pub fn moved(self) -> bool {
        self.0 & MOVED_BIT != 0
    }

    /// The same voxel with its current material replaced (origin and flag kept).
    #[inline]
    pub fn with_material(self, m: Material) -> Voxel {
        Voxel((self.0 & !7) | m as u8)
    }

    /// The voxel left behind when its tissue moves to the flap: air, origin kept, flag set.
    #[inline]
    pub fn moved_out(self) -> Voxel {
        Voxel((self.0 & !7) | MOVED_BIT)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voxel_packing_round_trips() {
        for &m in &MATERIALS {
            let v = Voxel::pristine(m);
            assert_eq!(v.material(), m);
            assert_eq!(v.origin(), m);
            assert!(!v.moved());
            let c = v.with_material(Material::Char);
            assert_eq!(c.material(), Material::Char);
            assert_eq!(c.origin(), m);
            let o = c.moved_out();
            assert_eq!(o.material(), Material::Air);
            assert_eq!(o.origin(), m);
            assert!(o.moved());
        }
        assert_eq!(Material::from_bits(7), Material::Air);
    }
}
