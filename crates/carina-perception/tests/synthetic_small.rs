//! The shipped model on the held-out test set `datasets/synthetic_small` (seed 2026, never used
//! in training): mask IoU, box IoU and inference time, against the colour baseline measured the
//! same way. Fails (does not skip) when ONNX Runtime is missing: run `make venv`.

use anyhow::{Context, Result};
use carina_core::{DetectionClass, Mask};
use carina_perception::onnx::{OnnxPerception, find_onnxruntime};
use carina_perception::{
    BASELINE_MODEL, DEFAULT_MODEL, Detector, box_iou, mask_box, mask_iou, segment_frame,
};
mod common;

use common::{Sample, class_mask, load, upsample2};
use std::path::PathBuf;
use std::time::Instant;

/// Measured on this set when the model was trained (models/README.md) minus a margin of 0.03.
const MIN_MEAN_TRACHEA_IOU: f64 = 0.775; // measured 0.805
const MIN_MEAN_TUMOR_IOU: f64 = 0.724; // measured 0.754
/// Every frame's detected box must overlap its ground-truth box at least this much (measured
/// minimum 0.590 trachea, 0.402 tumor).
const MIN_BOX_IOU: f64 = 0.35;

fn root() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

#[derive(Default)]
struct Scores {
    mask: [Vec<f64>; 2],
    boxes: [Vec<f64>; 2],
    scores: Vec<f64>,
    ms: Vec<f64>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn evaluate(model: &OnnxPerception, samples: &[Sample]) -> Result<Scores> {
    let mut out = Scores::default();
    for s in samples {
        let t = Instant::now();
        let boxes = model.detect(&s.frame)?;
        out.ms.push(t.elapsed().as_secs_f64() * 1e3);
        let seg = segment_frame(model, &s.frame, &boxes);
        let mut line = format!("  {}:", s.stem);
        for (c, (class, id)) in [(DetectionClass::Trachea, 1u8), (DetectionClass::Tumor, 2)]
            .into_iter()
            .enumerate()
        {
            let truth = class_mask(s, id)?;
            let Some(truth_box) = mask_box(&truth) else {
                continue;
            };
            let det = boxes.iter().find(|b| b.class == class);
            let b_iou = det.map_or(0.0, |b| box_iou(&b.bbox, &truth_box));
            let pred = match (&seg, class) {
                (Ok(seg), DetectionClass::Trachea) => seg.trachea_mask.clone(),
                (Ok(seg), DetectionClass::Tumor) => seg.tumor_mask.clone(),
                (Err(_), _) => Mask::empty(truth.width_px, truth.height_px),
            };
            let m_iou = mask_iou(&pred, &truth).unwrap_or(0.0);
            out.mask[c].push(m_iou);
            out.boxes[c].push(b_iou);
            if let Some(b) = det {
                assert!(
                    (0.0..=1.0).contains(&b.score),
                    "{}: score {}",
                    s.stem,
                    b.score
                );
                out.scores.push(b.score);
            }
            line += &format!(
                " {class:?} mask {m_iou:.3} box {b_iou:.3} score {:.3};",
                det.map_or(f64::NAN, |b| b.score)
            );
        }
        println!("{line}");
    }
    Ok(out)
}

#[test]
fn shipped_model_on_synthetic_small() -> Result<()> {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let samples = load(&root.join("datasets/synthetic_small"))?;
    assert_eq!(samples.len(), 12);
    let mut means = Vec::new();
    for name in [DEFAULT_MODEL, BASELINE_MODEL] {
        let model = OnnxPerception::load(&root.join(name), &ort)?;
        println!("{name}:");
        let s = evaluate(&model, &samples)?;
        let m = [
            mean(&s.mask[0]),
            mean(&s.mask[1]),
            mean(&s.boxes[0]),
            mean(&s.boxes[1]),
        ];
        println!(
            "{name}: mean mask IoU trachea {:.3} tumor {:.3}; mean box IoU trachea {:.3} tumor {:.3}; \
             min box IoU trachea {:.3} tumor {:.3}; mean score {:.3}; detect {:.0} ms/frame (612x512, median)",
            m[0],
            m[1],
            m[2],
            m[3],
            s.boxes[0].iter().cloned().fold(1.0, f64::min),
            s.boxes[1].iter().cloned().fold(1.0, f64::min),
            mean(&s.scores),
            median(s.ms.clone()),
        );
        means.push((m, s));
    }
    let (cnn, cnn_s) = &means[0];
    let (base, _) = &means[1];
    assert!(
        cnn[0] >= MIN_MEAN_TRACHEA_IOU,
        "trachea mask IoU {:.3}",
        cnn[0]
    );
    assert!(cnn[1] >= MIN_MEAN_TUMOR_IOU, "tumor mask IoU {:.3}", cnn[1]);
    assert!(
        cnn[0] > base[0] && cnn[1] > base[1],
        "model {cnn:?} does not beat the baseline {base:?}"
    );
    for c in 0..2 {
        for (i, b) in cnn_s.boxes[c].iter().enumerate() {
            assert!(*b >= MIN_BOX_IOU, "class {c} frame {i}: box IoU {b:.3}");
        }
    }
    Ok(())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

#[test]
fn full_resolution_frames_are_resized_to_the_model() -> Result<()> {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let model = OnnxPerception::load(&root.join(DEFAULT_MODEL), &ort)?;
    let samples = load(&root.join("datasets/synthetic_small"))?;
    let s = &samples[0];
    let small = model.class_map(&s.frame)?;
    let big_frame = upsample2(&s.frame)?;
    let t = Instant::now();
    let big = model.class_map(&big_frame)?;
    println!(
        "class map at 1224x1024: {:.0} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!((big.width_px, big.height_px), (1224, 1024));
    // The 2x2 box average of the upsampled frame is the original frame, so the class maps agree
    // (up to the bilinear upsampling of the probabilities at class borders).
    let w = 1224usize;
    let same = (0..big.label.len())
        .filter(|&i| big.label[i] == small.label[(i / w / 2) * 612 + (i % w) / 2])
        .count();
    let agree = same as f64 / big.label.len() as f64;
    println!("label agreement 1224x1024 vs 612x512: {agree:.5}");
    assert!(agree > 0.995, "{agree}");
    let (a, b) = (model.detect(&s.frame)?, model.detect(&big_frame)?);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let mut scaled = x.bbox;
        (
            scaled.min_x_px,
            scaled.min_y_px,
            scaled.max_x_px,
            scaled.max_y_px,
        ) = (
            2.0 * scaled.min_x_px,
            2.0 * scaled.min_y_px,
            2.0 * scaled.max_x_px,
            2.0 * scaled.max_y_px,
        );
        assert!(box_iou(&scaled, &y.bbox) > 0.9, "{x:?} vs {y:?}");
    }
    Ok(())
}

/// Rust preprocessing + argmax must reproduce what `training/train.py` measured through the
/// Python preprocessing and onnxruntime (models/training_summary.json, unprompted argmax IoU).
#[test]
fn rust_preprocessing_matches_the_training_pipeline() -> Result<()> {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let samples = load(&root.join("datasets/synthetic_small"))?;
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
        root.join("models/training_summary.json"),
    )?)?;
    for (name, key) in [(DEFAULT_MODEL, "cnn"), (BASELINE_MODEL, "baseline")] {
        let model = OnnxPerception::load(&root.join(name), &ort)?;
        let mut ious = [Vec::new(), Vec::new()];
        for s in &samples {
            let map = model.class_map(&s.frame)?;
            for (c, id) in [1u8, 2].into_iter().enumerate() {
                ious[c].extend(mask_iou(&map.class_mask(id), &class_mask(s, id)?));
            }
        }
        for (c, class) in ["trachea", "tumor"].into_iter().enumerate() {
            let python = summary[key]["unprompted_test_iou"][class]
                .as_f64()
                .context("summary")?;
            let rust = mean(&ious[c]);
            println!("{key} {class}: unprompted IoU rust {rust:.5} python {python:.5}");
            assert!(
                (rust - python).abs() < 2e-3,
                "{key} {class}: rust {rust} python {python}"
            );
        }
    }
    Ok(())
}

#[test]
fn missing_model_file_is_a_clear_error() {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let err = OnnxPerception::load(&root.join("models/does_not_exist.onnx"), &ort).unwrap_err();
    assert!(
        err.to_string().contains("does_not_exist.onnx") && err.to_string().contains("make models"),
        "{err}"
    );
}

#[test]
fn malformed_or_foreign_model_files_are_clear_errors() -> Result<()> {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let dir = tempfile::tempdir()?;
    // Not an ONNX file at all.
    let junk = dir.path().join("junk.onnx");
    std::fs::write(&junk, b"this is not a protobuf")?;
    let err = OnnxPerception::load(&junk, &ort).unwrap_err().to_string();
    assert!(err.contains("junk.onnx"), "{err}");
    // A valid ONNX file cut short.
    let cut = dir.path().join("cut.onnx");
    let bytes = std::fs::read(root.join(DEFAULT_MODEL))?;
    std::fs::write(&cut, &bytes[..bytes.len() / 2])?;
    let err = OnnxPerception::load(&cut, &ort).unwrap_err().to_string();
    assert!(err.contains("cut.onnx"), "{err}");
    Ok(())
}

/// A frame in which the camera sees nothing (background colour, no depth): the detector finds
/// nothing, not a box, and the flags say there is no trachea.
#[test]
fn an_empty_frame_gives_nothing_found_and_the_no_trachea_flag() -> Result<()> {
    let root = root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let model = OnnxPerception::load(&root.join(DEFAULT_MODEL), &ort)?;
    let samples = load(&root.join("datasets/synthetic_small"))?;
    let k = samples[0].frame.intrinsics;
    let n = k.pixel_count();
    let empty = carina_core::RgbdFrame::new(
        vec![[8, 8, 10]; n],
        vec![f32::NAN; n],
        k,
        samples[0].frame.world_from_camera,
        0.0,
    )?;
    let boxes = model.detect(&empty)?;
    assert!(boxes.is_empty(), "{boxes:?}");
    let flags = carina_perception::perception_flags(&empty, &boxes, None);
    assert_eq!(flags, [carina_core::PerceptionFlag::NoTrachea]);
    Ok(())
}
