//! COCO-style annotations: images, one annotation per class present (box, area, uncompressed
//! column-major RLE, and the PNG mask file), categories.
//!
//! [`read_coco`] reads such a file back (fields other tools add are ignored) and checks it
//! within bounds: at most [`MAX_COCO_BYTES`]; image sizes within
//! [`carina_core::io::capture::MAX_IMAGE_SIDE_PX`] / [`MAX_IMAGE_PIXELS`]; every annotation's
//! image and category exist, its box lies inside the image, its RLE covers exactly
//! `height × width` pixels (sums in checked u64) and its area equals the RLE's foreground;
//! file names are relative and stay inside the dataset folder. Errors name the file and the
//! field (`annotations[3].segmentation.counts`).

use crate::material::{CLASS_NAMES, OBJECT_CLASSES};
use crate::{CameraError, Result};
use carina_core::io::capture::{MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE_PX};
use serde::{Deserialize, Serialize};
use std::path::{Component, Path};

/// Largest COCO file [`read_coco`] accepts (bytes).
pub const MAX_COCO_BYTES: u64 = 64 << 20;

/// The COCO file.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Coco {
    /// Dataset description.
    #[serde(default)]
    pub info: CocoInfo,
    /// Images.
    pub images: Vec<CocoImage>,
    /// Annotations.
    pub annotations: Vec<CocoAnnotation>,
    /// Categories (ids 1..=5 as in the label images).
    pub categories: Vec<CocoCategory>,
}

/// `info`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct CocoInfo {
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Generator seed.
    #[serde(default)]
    pub seed: u64,
}

/// One image.
#[derive(Debug, Clone, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Rle {
    /// Run lengths, starting with background.
    pub counts: Vec<u32>,
    /// `[height, width]`.
    pub size: [u32; 2],
}

/// One object (all pixels of one class in one image).
#[derive(Debug, Clone, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Serialize, Deserialize)]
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

/// Reads and checks a COCO annotation file (see the [module docs](self) for the bounds).
pub fn read_coco(path: &Path) -> Result<Coco> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| CameraError::io(path, e))?;
    let mut bytes = Vec::new();
    file.take(MAX_COCO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| CameraError::io(path, e))?;
    let ctx = path.display().to_string();
    if bytes.len() as u64 > MAX_COCO_BYTES {
        return Err(CameraError::invalid(
            ctx,
            "<file>",
            format!("larger than {MAX_COCO_BYTES} bytes (limit MAX_COCO_BYTES)"),
        ));
    }
    let coco: Coco = serde_json::from_slice(&bytes).map_err(|e| {
        CameraError::invalid(
            &ctx,
            format!("line {} column {}", e.line(), e.column()),
            e.to_string(),
        )
    })?;
    coco.validate(&ctx)?;
    Ok(coco)
}

/// Fails unless `name` is a non-empty relative path that stays inside the dataset folder.
fn check_relative(ctx: &str, field: &str, name: &str) -> Result<()> {
    let p = Path::new(name);
    let inside = !name.is_empty()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if inside {
        Ok(())
    } else {
        Err(CameraError::invalid(
            ctx,
            field,
            format!("`{name}` must be a relative path inside the dataset folder"),
        ))
    }
}

impl Coco {
    /// Checks the references, boxes, RLEs and file names; `ctx` (the file) and the field are
    /// in the error.
    pub fn validate(&self, ctx: &str) -> Result<()> {
        let bad = |field: String, message: String| CameraError::invalid(ctx, field, message);
        let mut sizes = std::collections::BTreeMap::new();
        for (i, im) in self.images.iter().enumerate() {
            let (w, h) = (im.width, im.height);
            if w == 0
                || h == 0
                || w > MAX_IMAGE_SIDE_PX
                || h > MAX_IMAGE_SIDE_PX
                || u64::from(w) * u64::from(h) > MAX_IMAGE_PIXELS
            {
                return Err(bad(
                    format!("images[{i}].width/height"),
                    format!(
                        "{w} x {h} px is empty or exceeds the limit ({MAX_IMAGE_SIDE_PX} px a side, {MAX_IMAGE_PIXELS} px in all)"
                    ),
                ));
            }
            for (f, name) in [
                ("file_name", &im.file_name),
                ("depth_file", &im.depth_file),
                ("label_file", &im.label_file),
            ] {
                check_relative(ctx, &format!("images[{i}].{f}"), name)?;
            }
            if sizes.insert(im.id, (w, h)).is_some() {
                return Err(bad(
                    format!("images[{i}].id"),
                    format!("duplicate id {}", im.id),
                ));
            }
        }
        let cats: std::collections::BTreeSet<u8> = self.categories.iter().map(|c| c.id).collect();
        for (i, a) in self.annotations.iter().enumerate() {
            let at = |f: &str| format!("annotations[{i}].{f}");
            let &(w, h) = sizes
                .get(&a.image_id)
                .ok_or_else(|| bad(at("image_id"), format!("no image with id {}", a.image_id)))?;
            if !cats.contains(&a.category_id) {
                return Err(bad(
                    at("category_id"),
                    format!("no category with id {}", a.category_id),
                ));
            }
            let [x, y, bw, bh] = a.bbox.map(u64::from);
            if bw == 0 || bh == 0 || x + bw > u64::from(w) || y + bh > u64::from(h) {
                return Err(bad(
                    at("bbox"),
                    format!("{:?} is empty or outside the {w} x {h} image", a.bbox),
                ));
            }
            if a.segmentation.size != [h, w] {
                return Err(bad(
                    at("segmentation.size"),
                    format!(
                        "{:?} does not match the image's [height, width] = [{h}, {w}]",
                        a.segmentation.size
                    ),
                ));
            }
            let (total, fg) =
                a.segmentation
                    .counts
                    .iter()
                    .enumerate()
                    .fold((0u64, 0u64), |(t, fg), (k, &c)| {
                        (
                            t + u64::from(c),
                            fg + if k % 2 == 1 { u64::from(c) } else { 0 },
                        )
                    });
            if total != u64::from(w) * u64::from(h) {
                return Err(bad(
                    at("segmentation.counts"),
                    format!(
                        "runs cover {total} pixels, the image has {}",
                        u64::from(w) * u64::from(h)
                    ),
                ));
            }
            if fg != a.area || a.area > bw * bh {
                return Err(bad(
                    at("area"),
                    format!(
                        "{} does not match the RLE's {fg} pixels inside its box",
                        a.area
                    ),
                ));
            }
            if a.iscrowd > 1 {
                return Err(bad(at("iscrowd"), format!("{} is not 0 or 1", a.iscrowd)));
            }
            check_relative(ctx, &at("mask_file"), &a.mask_file)?;
        }
        Ok(())
    }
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

    #[test]
    fn the_shipped_annotations_read_back_and_bad_fields_are_named() {
        let root = carina_core::fixtures::workspace_root().join("datasets/synthetic_small");
        let coco = read_coco(&root.join("coco.json")).unwrap();
        assert_eq!(coco.images.len(), 12);
        assert!(!coco.annotations.is_empty());
        let mut broken = coco.clone();
        broken.annotations[2].segmentation.counts[0] += 1;
        let e = broken.validate("x.json").unwrap_err().to_string();
        assert!(
            e.contains("x.json") && e.contains("annotations[2].segmentation.counts"),
            "{e}"
        );
        let mut broken = coco;
        broken.images[0].file_name = "../../etc/passwd".into();
        let e = broken.validate("x.json").unwrap_err().to_string();
        assert!(e.contains("images[0].file_name"), "{e}");
    }
}
