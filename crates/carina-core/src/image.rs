//! Image-space boxes and masks.

use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};

/// An axis-aligned box in pixel coordinates (`min` inclusive, `max` exclusive).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Box2 {
    /// Left edge (px).
    pub min_x_px: f64,
    /// Top edge (px).
    pub min_y_px: f64,
    /// Right edge (px).
    pub max_x_px: f64,
    /// Bottom edge (px).
    pub max_y_px: f64,
}

impl Box2 {
    /// Area (px²); zero for an empty or inverted box.
    pub fn area_px2(&self) -> f64 {
        (self.max_x_px - self.min_x_px).max(0.0) * (self.max_y_px - self.min_y_px).max(0.0)
    }

    /// The overlap of two boxes (empty, area 0, when they do not overlap).
    pub fn intersection(&self, other: &Box2) -> Box2 {
        Box2 {
            min_x_px: self.min_x_px.max(other.min_x_px),
            min_y_px: self.min_y_px.max(other.min_y_px),
            max_x_px: self.max_x_px.min(other.max_x_px),
            max_y_px: self.max_y_px.min(other.max_y_px),
        }
    }

    /// Intersection over union with another box (0 when both are empty).
    pub fn iou(&self, other: &Box2) -> f64 {
        let inter = self.intersection(other).area_px2();
        let union = self.area_px2() + other.area_px2() - inter;
        if union <= 0.0 { 0.0 } else { inter / union }
    }
}

/// A binary mask, row-major, one `bool` per pixel.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Mask {
    /// Width (px).
    pub width_px: u32,
    /// Height (px).
    pub height_px: u32,
    /// Row-major pixels.
    pub data: Vec<bool>,
}

impl Mask {
    /// An all-false mask.
    pub fn empty(width_px: u32, height_px: u32) -> Self {
        Self {
            width_px,
            height_px,
            data: vec![false; width_px as usize * height_px as usize],
        }
    }

    /// Builds a mask, checking the buffer size.
    pub fn from_data(width_px: u32, height_px: u32, data: Vec<bool>) -> Result<Self> {
        let n = width_px as usize * height_px as usize;
        if data.len() != n {
            return Err(CoreError::SizeMismatch {
                what: "Mask.data",
                expected: n,
                actual: data.len(),
            });
        }
        Ok(Self {
            width_px,
            height_px,
            data,
        })
    }

    /// Value at pixel `(u, v)`; false outside.
    pub fn get(&self, u: u32, v: u32) -> bool {
        u < self.width_px && v < self.height_px && self.data[(v * self.width_px + u) as usize]
    }

    /// Number of set pixels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|b| **b).count()
    }

    /// Intersection over union with another mask of the same size.
    pub fn iou(&self, other: &Mask) -> Result<f64> {
        if self.data.len() != other.data.len() {
            return Err(CoreError::SizeMismatch {
                what: "Mask.iou",
                expected: self.data.len(),
                actual: other.data.len(),
            });
        }
        let (mut inter, mut union) = (0usize, 0usize);
        for (a, b) in self.data.iter().zip(&other.data) {
            inter += (*a && *b) as usize;
            union += (*a || *b) as usize;
        }
        Ok(if union == 0 {
            0.0
        } else {
            inter as f64 / union as f64
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_iou_of_half_overlap() {
        let a = Box2 {
            min_x_px: 0.0,
            min_y_px: 0.0,
            max_x_px: 2.0,
            max_y_px: 1.0,
        };
        let b = Box2 {
            min_x_px: 1.0,
            min_y_px: 0.0,
            max_x_px: 3.0,
            max_y_px: 1.0,
        };
        assert!((a.iou(&b) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(a.iou(&a), 1.0);
    }

    #[test]
    fn mask_iou() {
        let a = Mask::from_data(2, 1, vec![true, true]).unwrap();
        let b = Mask::from_data(2, 1, vec![true, false]).unwrap();
        assert_eq!(a.iou(&b).unwrap(), 0.5);
        assert!(Mask::from_data(2, 2, vec![true]).is_err());
    }
}
