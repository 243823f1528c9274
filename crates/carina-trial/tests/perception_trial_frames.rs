//! Perception on frames like a trial's: rendered at the trial's 2 × 2 resolution with the camera
//! 0.45–0.70 m above the target (the held-out seed 33; the segmenter trained on seed 31 and was
//! validated on 32), mid-procedure states with char, flaps, gripper and tool. The shipped
//! detector's boxes prompt both segmenters; the box-prompted one must do better than the
//! class-map stand-in on the same boxes, and reach the figures below with tight boxes. The
//! nearest-colour baseline model, through the class-map pipeline, is scored beside them.
//! Run with `--nocapture` for the table (by cut count).

use carina_camera::dataset::{DatasetSpec, SnapshotGenerator, TRIAL_DISTANCE_M};
use carina_core::PerceptionFlag;
use carina_core::scene::{CameraResolution, Scene};
use carina_core::{DetectionClass, LabeledBox, Mask, RgbdFrame};
use carina_perception::BASELINE_MODEL;
use carina_perception::onnx::{OnnxPerception, find_onnxruntime};
use carina_perception::{
    Detector, Segmenter, box_iou, mask_box, mask_iou, segment_frame, segmentation_flags,
};
use carina_trial::{SegmenterChoice, load_perception};

/// Frames rendered (the first of the seed's sequence).
const FRAMES: usize = 16;
/// The box-prompted segmenter's mask IoU, means over the frames, with tight boxes and with the
/// detector's boxes: measured 0.931 / 0.893 and 0.928 / 0.894 (trachea / tumor) on these frames
/// when the model was trained; the floors are #15's figures for a held-out set (0.90 / 0.80),
/// less 0.02 on the trachea for these 16 frames' spread (std 0.015 over 60).
const MIN_TRACHEA_IOU: f64 = 0.88;
const MIN_TUMOR_IOU: f64 = 0.80;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// How often the gripper flag is raised over the frames with the jaws in view (at least 50
/// pixels) and a gripper box from the detector: with the
/// shipped segmentation, and with the paper's fault put in (the trachea mask taking the jaws
/// for wall: the true gripper pixels added to it).
#[derive(Default)]
struct GripperFlag {
    frames: usize,
    shipped: usize,
    fault: usize,
}

#[derive(Default)]
struct Row {
    detector_box: [Vec<f64>; 2],
    class_map: [Vec<f64>; 2],
    prompt: [Vec<f64>; 2],
    prompt_tight: [Vec<f64>; 2],
    /// The nearest-colour baseline model through the same class-map pipeline: its own boxes'
    /// IoU and its masks'.
    colour_box: [Vec<f64>; 2],
    colour_mask: [Vec<f64>; 2],
}

#[test]
fn the_prompted_segmenter_beats_the_class_map_on_trial_like_frames() {
    let template = Scene::load(carina_core::fixtures::scene_path("model_1")).unwrap();
    let spec = DatasetSpec {
        scenes: FRAMES,
        seed: 33,
        resolution: CameraResolution::Sub2x2,
        out: std::env::temp_dir(),
        threads: 2,
        distance_m: TRIAL_DISTANCE_M,
    };
    let generator = SnapshotGenerator::new(&spec, &template).unwrap();
    let prompted = load_perception(None, &SegmenterChoice::Prompt).unwrap();
    let detector = &prompted.detector;
    let prompt = prompted.segmenter();
    let class_map: &dyn Segmenter = detector;
    let root = carina_core::fixtures::workspace_root();
    let colour = OnnxPerception::load(
        &root.join(BASELINE_MODEL),
        &find_onnxruntime(&root).unwrap(),
    )
    .unwrap();
    let mut by_cuts: std::collections::BTreeMap<u32, Row> = Default::default();
    let mut gripper_flag = GripperFlag::default();
    for i in 0..FRAMES {
        let snap = generator.snapshot(i).unwrap();
        let f = &snap.frame;
        let frame = RgbdFrame::new(
            f.color.clone(),
            f.depth_m.clone(),
            f.intrinsics,
            f.world_from_camera,
            0.0,
        )
        .unwrap();
        let boxes = detector.detect(&frame).unwrap();
        let colour_boxes = colour.detect(&frame).unwrap();
        let jaws_in_view = f.label.iter().filter(|l| **l == 4).count() >= 50;
        if let (true, Some(b), Ok(seg)) = (
            jaws_in_view,
            detector.gripper_box(&frame).unwrap(),
            segment_frame(prompt, &frame, &boxes),
        ) {
            let gripper = prompt.segment_gripper(&frame, &b).unwrap();
            let raised = |seg: &carina_perception::Segmentation| {
                segmentation_flags(seg, gripper.as_ref())
                    .iter()
                    .any(|f| matches!(f, PerceptionFlag::GripperInTrachea { .. }))
            };
            let mut fault = seg.clone();
            for (t, l) in fault.trachea_mask.data.iter_mut().zip(&f.label) {
                *t |= *l == 4;
            }
            gripper_flag.frames += 1;
            gripper_flag.shipped += usize::from(raised(&seg));
            gripper_flag.fault += usize::from(raised(&fault));
        }
        let row = by_cuts.entry(snap.state.cuts).or_default();
        for (c, (class, id)) in [(DetectionClass::Trachea, 1u8), (DetectionClass::Tumor, 2)]
            .into_iter()
            .enumerate()
        {
            let truth = Mask::from_data(
                f.intrinsics.width_px,
                f.intrinsics.height_px,
                f.label.iter().map(|l| *l == id).collect(),
            )
            .unwrap();
            let Some(true_box) = mask_box(&truth) else {
                continue;
            };
            let iou = |m: &Mask| mask_iou(m, &truth).unwrap();
            let tight = LabeledBox {
                class,
                bbox: true_box,
                score: 1.0,
            };
            row.prompt_tight[c].push(iou(&prompt.segment(&frame, &tight).unwrap()));
            match colour_boxes.iter().find(|b| b.class == class) {
                Some(b) => {
                    row.colour_box[c].push(box_iou(&b.bbox, &true_box));
                    row.colour_mask[c].push(iou(&colour.segment(&frame, b).unwrap()));
                }
                None => {
                    row.colour_box[c].push(0.0);
                    row.colour_mask[c].push(0.0);
                }
            }
            match boxes.iter().find(|b| b.class == class) {
                Some(b) => {
                    row.detector_box[c].push(box_iou(&b.bbox, &true_box));
                    row.class_map[c].push(iou(&class_map.segment(&frame, b).unwrap()));
                    row.prompt[c].push(iou(&prompt.segment(&frame, b).unwrap()));
                }
                None => {
                    // Nothing found counts as a miss for every segmenter alike.
                    row.detector_box[c].push(0.0);
                    row.class_map[c].push(0.0);
                    row.prompt[c].push(0.0);
                }
            }
        }
    }
    let mut all = Row::default();
    println!(
        "cuts frames | detector box IoU tr/tu | class-map mask tr/tu | prompted mask tr/tu | prompted, tight box tr/tu"
    );
    for (cuts, r) in &by_cuts {
        println!(
            "{cuts:>4} {:>6} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3}",
            r.detector_box[0].len(),
            mean(&r.detector_box[0]),
            mean(&r.detector_box[1]),
            mean(&r.class_map[0]),
            mean(&r.class_map[1]),
            mean(&r.prompt[0]),
            mean(&r.prompt[1]),
            mean(&r.prompt_tight[0]),
            mean(&r.prompt_tight[1]),
            mean(&r.colour_box[0]),
            mean(&r.colour_box[1]),
            mean(&r.colour_mask[0]),
            mean(&r.colour_mask[1]),
        );
        for c in 0..2 {
            all.detector_box[c].extend(&r.detector_box[c]);
            all.class_map[c].extend(&r.class_map[c]);
            all.prompt[c].extend(&r.prompt[c]);
            all.prompt_tight[c].extend(&r.prompt_tight[c]);
            all.colour_box[c].extend(&r.colour_box[c]);
            all.colour_mask[c].extend(&r.colour_mask[c]);
        }
    }
    let m = |v: &[Vec<f64>; 2]| [mean(&v[0]), mean(&v[1])];
    let (cm, pr, tight) = (m(&all.class_map), m(&all.prompt), m(&all.prompt_tight));
    let (cb, cw) = (m(&all.colour_box), m(&all.colour_mask));
    let d = m(&all.detector_box);
    println!(
        " all {FRAMES:>6} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3}",
        d[0], d[1], cm[0], cm[1], pr[0], pr[1], tight[0], tight[1], cb[0], cb[1], cw[0], cw[1]
    );
    for c in 0..2 {
        assert!(
            pr[c] > cm[c],
            "class {c}: prompted {:.3} is not better than the class map {:.3} on the same boxes",
            pr[c],
            cm[c]
        );
    }
    let g = &gripper_flag;
    println!(
        "jaws in view and detected in {} frames: flag raised on {} with the shipped segmentation, on {} with the gripper added to the trachea mask",
        g.frames, g.shipped, g.fault
    );
    // The flag catches the paper's fault on most frames, and is rarely raised without it. It
    // misses where the class-map detector's gripper box is far off the jaws (box IoU < 0.25 on
    // two of these frames, measured 14 of 16 caught): the flag is as good as that box.
    assert!(g.frames >= FRAMES / 2, "{} frames", g.frames);
    assert!(
        4 * g.fault >= 3 * g.frames,
        "the fault went unflagged on {} of {}",
        g.frames - g.fault,
        g.frames
    );
    assert!(
        4 * g.shipped <= g.frames,
        "raised on {} of {}",
        g.shipped,
        g.frames
    );
    for (what, v) in [("tight boxes", tight), ("detector boxes", pr)] {
        assert!(
            v[0] >= MIN_TRACHEA_IOU && v[1] >= MIN_TUMOR_IOU,
            "{what}: trachea / tumor mask IoU {:.3} / {:.3}",
            v[0],
            v[1]
        );
    }
}
