use super::*;

/// A 20 x 10 map from a label picture; confidence 0.8 everywhere.
fn map(paint: &[(u8, usize, usize, usize, usize)]) -> ClassMap {
    let (w, h) = (20usize, 10usize);
    let mut label = vec![class_id::BACKGROUND; w * h];
    for &(c, x0, y0, x1, y1) in paint {
        for y in y0..y1 {
            for x in x0..x1 {
                label[y * w + x] = c;
            }
        }
    }
    ClassMap {
        width_px: w as u32,
        height_px: h as u32,
        confidence: vec![0.8; w * h],
        label,
    }
}

#[test]
fn detect_boxes_the_large_components_and_drops_specks() {
    // Two trachea halves split by the tool, and a 1-px trachea speck far away.
    let m = map(&[
        (class_id::TRACHEA, 2, 2, 6, 8),
        (class_id::TOOL, 6, 0, 8, 10),
        (class_id::TRACHEA, 8, 3, 12, 8),
        (class_id::TRACHEA, 19, 9, 20, 10),
    ]);
    let b = m.detect(DetectionClass::Trachea).unwrap();
    assert_eq!(
        (
            b.bbox.min_x_px,
            b.bbox.min_y_px,
            b.bbox.max_x_px,
            b.bbox.max_y_px
        ),
        (2.0, 2.0, 12.0, 8.0)
    );
    assert!((b.score - 0.8).abs() < 1e-6);
    assert!(m.detect(DetectionClass::Tumor).is_none());
}

#[test]
fn segment_is_restricted_to_the_prompt_box_and_class() {
    let m = map(&[
        (class_id::TRACHEA, 0, 0, 10, 10),
        (class_id::TUMOR, 4, 4, 6, 6),
    ]);
    let prompt = LabeledBox {
        class: DetectionClass::Trachea,
        bbox: Box2 {
            min_x_px: 3.0,
            min_y_px: 0.0,
            max_x_px: 8.0,
            max_y_px: 10.0,
        },
        score: 1.0,
    };
    let mask = m.segment_in_box(&prompt).unwrap();
    assert_eq!(
        mask.count(),
        5 * 10 - 4,
        "columns 3..8, minus the 2 x 2 tumor"
    );
    assert!(!mask.get(2, 5) && mask.get(3, 5) && mask.get(7, 5) && !mask.get(8, 5));
    let mut bad = prompt;
    bad.bbox.max_x_px = f64::NAN;
    assert!(
        m.segment_in_box(&bad)
            .unwrap_err()
            .to_string()
            .contains("max_x_px")
    );
    bad.bbox.max_x_px = 3.0;
    assert!(
        m.segment_in_box(&bad)
            .unwrap_err()
            .to_string()
            .contains("empty")
    );
}

#[test]
fn from_probs_upsamples_and_takes_the_argmax() {
    // 2 x 1 model output: left pixel tumor, right pixel trachea; upsample to 4 x 2.
    let mut probs = vec![0.0f32; class_id::COUNT * 2];
    probs[class_id::TUMOR as usize * 2] = 0.9;
    probs[class_id::TRACHEA as usize * 2] = 0.1;
    probs[class_id::TRACHEA as usize * 2 + 1] = 0.7;
    probs[class_id::TUMOR as usize * 2 + 1] = 0.3;
    let m = ClassMap::from_probs(&probs, 2, 1, 4, 2).unwrap();
    assert_eq!(&m.label[..4], &[2, 2, 1, 1]);
    assert_eq!(&m.label[4..], &[2, 2, 1, 1]);
    // Column 1 samples x = 0.25: tumor 0.9*0.75 + 0.3*0.25 = 0.75.
    assert!((m.confidence[1] - 0.75).abs() < 1e-6);
    assert!(ClassMap::from_probs(&probs[1..], 2, 1, 4, 2).is_err());
}
