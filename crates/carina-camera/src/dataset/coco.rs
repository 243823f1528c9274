//! COCO-style annotations: images, one annotation per class present (box, area, uncompressed
//! column-major RLE, and the PNG mask file), categories.

use crate::surface::{CLASS_NAMES, OBJECT_CLASSES};
use serde::Serialize;

/// The COCO file.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Coco {
    /// Dataset description.
    pub info: CocoInfo,
    /// Images.
    pub images: Vec<CocoImage>,
    /// Annotations.
    pub annotations: Vec<CocoAnnotation>,
    /// Categories (ids 1..=5 as in the label images).
    pub categories: Vec<CocoCategory>,
}

/// `info`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct CocoInfo {
    /// Free text.
    pub description: String,
    /// Generator seed.
    pub seed: u64,
}

/// One image.
#[derive(Debug, Clone, Serialize)]
pub struct CocoImage {
    /// Id.
    pub id: u64,
    /// Colour PNG, relative to the dataset folder.
    pub file_name: String,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// 16-bit depth PNG (0.1 mm units).
    pub depth_file: String,
    /// 8-bit label PNG (ids = category ids, 0 background).
    pub label_file: String,
}

/// Uncompressed RLE (`counts` alternate background/foreground runs, column-major).
#[derive(Debug, Clone, Serialize)]
pub struct Rle {
    /// Run lengths, starting with background.
    pub counts: Vec<u32>,
    /// `[height, width]`.
    pub size: [u32; 2],
}

/// One object (all pixels of one class in one image).
#[derive(Debug, Clone, Serialize)]
pub struct CocoAnnotation {
    /// Id.
    pub id: u64,
    /// Image id.
    pub image_id: u64,
    /// Category id (= label id).
    pub category_id: u8,
    /// `[x, y, w, h]` (px).
    pub bbox: [u32; 4],
    /// Pixel count.
    pub area: u64,
    /// Always 0.
    pub iscrowd: u8,
    /// The mask as RLE.
    pub segmentation: Rle,
    /// The mask as an 8-bit PNG (255 = object), relative to the dataset folder.
    pub mask_file: String,
}

/// A category.
#[derive(Debug, Clone, Serialize)]
pub struct CocoCategory {
    /// Id.
    pub id: u8,
    /// Name.
    pub name: String,
    /// Always `"cao"`.
    pub supercategory: String,
}

/// The five object categories.
pub fn categories() -> Vec<CocoCategory> {
    OBJECT_CLASSES
        .iter()
        .map(|c| CocoCategory {
            id: *c as u8,
            name: CLASS_NAMES[*c as usize].into(),
            supercategory: "cao".into(),
        })
        .collect()
}

/// Box `[x, y, w, h]`, area and column-major RLE of the pixels equal to `id` in a row-major
/// label image; `None` when absent.
pub fn describe(label: &[u8], width: u32, height: u32, id: u8) -> Option<([u32; 4], u64, Rle)> {
    let (w, h) = (width as usize, height as usize);
    let (mut x0, mut y0, mut x1, mut y1, mut area) = (usize::MAX, usize::MAX, 0, 0, 0u64);
    let mut counts = Vec::new();
    let (mut cur, mut run) = (false, 0u32);
    for x in 0..w {
        for y in 0..h {
            let on = label[y * w + x] == id;
            if on {
                area += 1;
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
            if on != cur {
                counts.push(run);
                run = 0;
                cur = on;
            }
            run += 1;
        }
    }
    counts.push(run);
    (area > 0).then(|| {
        (
            [
                x0 as u32,
                y0 as u32,
                (x1 - x0 + 1) as u32,
                (y1 - y0 + 1) as u32,
            ],
            area,
            Rle {
                counts,
                size: [height, width],
            },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_area_and_rle() {
        // 3 × 2 image, class 2 at (1,0) and (2,1).
        let label = [0, 2, 0, 0, 0, 2];
        let (bbox, area, rle) = describe(&label, 3, 2, 2).unwrap();
        assert_eq!(bbox, [1, 0, 2, 2]);
        assert_eq!(area, 2);
        // Column-major: col0 = [0,0], col1 = [2,0], col2 = [0,2] → 0 0 1 0 0 1.
        assert_eq!(rle.counts, vec![2, 1, 2, 1]);
        assert_eq!(rle.counts.iter().sum::<u32>(), 6);
        assert!(describe(&label, 3, 2, 4).is_none());
    }
}
