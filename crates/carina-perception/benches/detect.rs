//! Detection speed of the shipped CNN on the held-out frames of `datasets/synthetic_small`, at
//! the dataset's 612 × 512 and at the sim trial's 1224 × 1024, against the nearest-colour
//! baseline model run through the same pipeline in the same process (the ratio is the CNN's
//! cost over preprocessing + class map + boxes).
//!
//! The `perceive` group times what a trial cycle runs on one 1224 × 1024 frame on one thread:
//! detect, then segment the trachea and the tumor box, with the box-prompted segmenter and with
//! the class-map stand-in in the same run.
//!
//! `cargo bench -p carina-perception --bench detect` (needs ONNX Runtime: `make venv`).
//! Frames are cycled so that `OnnxPerception`'s one-frame cache never answers.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

use carina_core::RgbdFrame;
use carina_perception::onnx::{OnnxPerception, OnnxPromptSegmenter, find_onnxruntime};
use carina_perception::{
    BASELINE_MODEL, DEFAULT_MODEL, Detector, PROMPT_SEGMENTER_MODEL, Segmenter, segment_frame,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let root = carina_core::fixtures::workspace_root();
    let ort = find_onnxruntime(&root).unwrap_or_else(|e| panic!("{e}"));
    let small: Vec<RgbdFrame> = common::load(&root.join("datasets/synthetic_small"))
        .unwrap()
        .into_iter()
        .map(|s| s.frame)
        .collect();
    let big: Vec<RgbdFrame> = small
        .iter()
        .take(4)
        .map(|f| common::upsample2(f).unwrap())
        .collect();
    let mut g = c.benchmark_group("detect");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for (name, file) in [("cnn", DEFAULT_MODEL), ("colour_baseline", BASELINE_MODEL)] {
        let model = OnnxPerception::load(&root.join(file), &ort).unwrap();
        for (res, frames) in [("612x512", &small), ("1224x1024", &big)] {
            let mut i = 0;
            g.bench_function(format!("{name}/{res}"), |b| {
                b.iter(|| {
                    i = (i + 1) % frames.len();
                    black_box(model.detect(&frames[i]).unwrap())
                })
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("perceive");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    let detector = OnnxPerception::load(&root.join(DEFAULT_MODEL), &ort).unwrap();
    let prompt = OnnxPromptSegmenter::load(&root.join(PROMPT_SEGMENTER_MODEL), &ort).unwrap();
    let segmenters: [(&str, &dyn Segmenter); 2] =
        [("prompt_segmenter", &prompt), ("class_map", &detector)];
    for (name, segmenter) in segmenters {
        let mut i = 0;
        g.bench_function(format!("{name}/1224x1024"), |b| {
            b.iter(|| {
                i = (i + 1) % big.len();
                let boxes = detector.detect(&big[i]).unwrap();
                black_box(segment_frame(segmenter, &big[i], &boxes).unwrap())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
