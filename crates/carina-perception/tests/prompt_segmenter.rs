//! The shipped box-prompted segmenter on `datasets/synthetic_small` (never used in training):
//! the Rust crop and back-mapping reproduce the training side's IoU (a divergence of either
//! definition shows here), loose and shifted boxes give the tight box's mask, and bad model
//! files are errors naming the file. Fails (does not skip) when ONNX Runtime is missing.

use anyhow::{Context, Result};
use carina_core::{Box2, DetectionClass, LabeledBox};
use carina_perception::onnx::{OnnxPromptSegmenter, find_onnxruntime};
use carina_perception::{PROMPT_SEGMENTER_MODEL, mask_box, mask_iou};
mod common;

use common::{Sample, class_mask, load};
use std::path::PathBuf;

fn root() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

fn segmenter() -> Result<OnnxPromptSegmenter> {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    Ok(OnnxPromptSegmenter::load(
        &root.join(PROMPT_SEGMENTER_MODEL),
        &ort,
    )?)
}

/// `b` scaled by `scale` about its centre and shifted by `shift` of its size.
fn transformed(b: &Box2, scale: f64, shift_x: f64, shift_y: f64) -> Box2 {
    let (w, h) = (b.max_x_px - b.min_x_px, b.max_y_px - b.min_y_px);
    let cx = 0.5 * (b.min_x_px + b.max_x_px) + shift_x * w;
    let cy = 0.5 * (b.min_y_px + b.max_y_px) + shift_y * h;
    Box2 {
        min_x_px: cx - 0.5 * scale * w,
        min_y_px: cy - 0.5 * scale * h,
        max_x_px: cx + 0.5 * scale * w,
        max_y_px: cy + 0.5 * scale * h,
    }
}

const CLASSES: [(DetectionClass, u8, &str); 2] = [
    (DetectionClass::Trachea, 1, "trachea"),
    (DetectionClass::Tumor, 2, "tumor"),
];

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Per class: IoU against the truth of the tight box's mask, of the transformed boxes' masks,
/// and IoU of each transformed box's mask with the tight box's mask.
struct Measured {
    tight: [Vec<f64>; 2],
    loose: [Vec<f64>; 2],
    loose_vs_tight: [Vec<f64>; 2],
    quality: [Vec<f64>; 2],
}

fn measure(
    seg: &OnnxPromptSegmenter,
    samples: &[Sample],
    jitters: &[(f64, f64, f64)],
) -> Result<Measured> {
    let mut m = Measured {
        tight: Default::default(),
        loose: Default::default(),
        loose_vs_tight: Default::default(),
        quality: Default::default(),
    };
    for s in samples {
        for (c, (class, id, _)) in CLASSES.iter().enumerate() {
            let truth = class_mask(s, *id)?;
            let Some(bbox) = mask_box(&truth) else {
                continue;
            };
            let prompt = |bbox| LabeledBox {
                class: *class,
                bbox,
                score: 1.0,
            };
            let (tight, q) = seg.segment_scored(&s.frame, &prompt(bbox))?;
            m.tight[c].push(mask_iou(&tight, &truth).context("size")?);
            m.quality[c].push(q);
            for &(scale, dx, dy) in jitters {
                let (mask, _) =
                    seg.segment_scored(&s.frame, &prompt(transformed(&bbox, scale, dx, dy)))?;
                m.loose[c].push(mask_iou(&mask, &truth).context("size")?);
                m.loose_vs_tight[c].push(mask_iou(&mask, &tight).context("size")?);
            }
        }
    }
    Ok(m)
}

/// The card's figure for `datasets/synthetic_small`, tight boxes, as training measured it.
fn card_iou(class: &str) -> Result<f64> {
    let card: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
        root().join("models/prompt_seg_card.json"),
    )?)?;
    card["eval"]["synthetic_small"]["scale1.0x1.0_shift0.0,0.0"][class]["mean"]
        .as_f64()
        .with_context(|| format!("no synthetic_small tight-box {class} IoU in the card"))
}

#[test]
fn tight_boxes_reproduce_the_training_side_and_loose_boxes_the_tight_mask() -> Result<()> {
    let seg = segmenter()?;
    let samples = load(&root().join("datasets/synthetic_small"))?;
    // A box 1.3 times the object's, and the tight box shifted by 10 % along x and along y.
    let jitters = [(1.3, 0.0, 0.0), (1.0, 0.1, 0.0), (1.0, 0.0, 0.1)];
    let m = measure(&seg, &samples, &jitters)?;
    for (c, (_, _, name)) in CLASSES.iter().enumerate() {
        let (tight, loose) = (mean(&m.tight[c]), mean(&m.loose[c]));
        let agree = mean(&m.loose_vs_tight[c]);
        println!(
            "{name}: tight-box IoU {tight:.4} (card {:.4}), loose/shifted {loose:.4}, loose vs tight mask {agree:.4}, predicted IoU {:.3}",
            card_iou(name)?,
            mean(&m.quality[c])
        );
        // Same crop, same network, same back-mapping: only float summation order differs.
        assert!(
            (tight - card_iou(name)?).abs() < 2e-3,
            "{name}: Rust {tight:.4} against the card's {:.4}: crop.rs and prompt_crop.py disagree",
            card_iou(name)?
        );
        // #15: a loose or shifted box gives the object's mask, within 0.05 IoU of the tight one.
        assert!(
            (tight - loose).abs() <= 0.05,
            "{name}: tight {tight:.4}, loose/shifted {loose:.4}"
        );
        assert!(agree >= 0.9, "{name}: loose vs tight mask IoU {agree:.4}");
    }
    Ok(())
}

#[test]
fn a_box_can_add_pixels_the_box_does_not_hold() -> Result<()> {
    // The class-map stand-in could only remove pixels; a genuinely prompted segmenter given a
    // box that cuts the object in half still returns pixels on the far side of the box edge.
    let seg = segmenter()?;
    let samples = load(&root().join("datasets/synthetic_small"))?;
    let s = &samples[0];
    let truth = class_mask(s, 2)?;
    let bbox = mask_box(&truth).context("tumor in frame 1")?;
    let half = Box2 {
        max_x_px: 0.5 * (bbox.min_x_px + bbox.max_x_px) + 0.1 * (bbox.max_x_px - bbox.min_x_px),
        ..bbox
    };
    let prompt = LabeledBox {
        class: DetectionClass::Tumor,
        bbox: half,
        score: 1.0,
    };
    let (mask, _) = seg.segment_scored(&s.frame, &prompt)?;
    let w = mask.width_px as usize;
    let outside = mask
        .data
        .iter()
        .enumerate()
        .filter(|(i, m)| **m && (i % w) as f64 >= half.max_x_px)
        .count();
    let truth_outside = truth
        .data
        .iter()
        .enumerate()
        .filter(|(i, m)| **m && (i % w) as f64 >= half.max_x_px)
        .count();
    assert!(
        outside as f64 >= 0.3 * truth_outside as f64,
        "{outside} mask pixels beyond the box edge, {truth_outside} tumor pixels there"
    );
    Ok(())
}

#[test]
fn bad_segmenter_files_are_errors_naming_the_file() -> Result<()> {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let dir = tempfile::tempdir()?;
    let good = std::fs::read(root.join(PROMPT_SEGMENTER_MODEL))?;
    let write = |name: &str, bytes: &[u8]| -> Result<PathBuf> {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes)?;
        Ok(p)
    };
    let err = |p: &PathBuf| OnnxPromptSegmenter::load(p, &ort).unwrap_err().to_string();
    // Junk, and a valid file cut short.
    let e = err(&write("junk.onnx", b"not a protobuf at all")?);
    assert!(e.contains("junk.onnx"), "{e}");
    let e = err(&write("cut.onnx", &good[..good.len() / 2])?);
    assert!(e.contains("cut.onnx"), "{e}");
    // The class-map model is not a segmenter: wrong kind / input.
    let e = err(&root.join(carina_perception::DEFAULT_MODEL));
    assert!(
        e.contains("carina_seg_cnn.onnx") && e.contains("carina.kind"),
        "{e}"
    );
    // Three classes named where the outputs have two (same byte length, so the file stays valid).
    let at = find(&good, b"trachea,tumor").context("classes in the metadata")?;
    let mut three = good.clone();
    three[at..at + 13].copy_from_slice(b"trachea,tum,r");
    let e = err(&write("three.onnx", &three)?);
    assert!(e.contains("three.onnx") && e.contains("mask_prob"), "{e}");
    // A crop size that disagrees with the input shape.
    let at = find(&good, b"carina.crop_size").context("crop size in the metadata")?;
    let value = at + b"carina.crop_size".len() + 2;
    let mut size = good.clone();
    size[value] = b'9';
    let e = err(&write("size.onnx", &size)?);
    assert!(
        e.contains("size.onnx") && e.contains("carina.crop_size"),
        "{e}"
    );
    Ok(())
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}
