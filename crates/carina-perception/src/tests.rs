use super::*;
use carina_core::{Box2, CameraIntrinsics, Pose};

/// A segmenter that returns fixed masks per class, whatever the box.
struct Fixed {
    trachea: Mask,
    tumor: Mask,
}

impl Segmenter for Fixed {
    fn segment(&self, _frame: &RgbdFrame, prompt: &LabeledBox) -> Result<Mask> {
        Ok(match prompt.class {
            DetectionClass::Trachea => self.trachea.clone(),
            DetectionClass::Tumor => self.tumor.clone(),
        })
    }
}

fn frame() -> RgbdFrame {
    let k = CameraIntrinsics::centered(4, 4, 100.0);
    let mut depth = vec![0.5f32; 16];
    depth[15] = f32::NAN;
    RgbdFrame::new(vec![[9; 3]; 16], depth, k, Pose::identity(), 0.0).unwrap()
}

fn labeled(class: DetectionClass, score: f64) -> LabeledBox {
    LabeledBox {
        class,
        bbox: Box2 {
            min_x_px: 0.0,
            min_y_px: 0.0,
            max_x_px: 4.0,
            max_y_px: 4.0,
        },
        score,
    }
}

fn fixed() -> Fixed {
    // Trachea: everything; tumor: the 2 x 2 block at the bottom right (one pixel without depth).
    let tumor = (0..16).map(|i| i % 4 >= 2 && i / 4 >= 2).collect();
    Fixed {
        trachea: Mask::from_data(4, 4, vec![true; 16]).unwrap(),
        tumor: Mask::from_data(4, 4, tumor).unwrap(),
    }
}

#[test]
fn trachea_cloud_excludes_tumor_pixels() {
    let boxes = [
        labeled(DetectionClass::Tumor, 0.9),
        labeled(DetectionClass::Trachea, 0.8),
    ];
    let s = segment_frame(&fixed(), &frame(), &boxes).unwrap();
    assert_eq!(s.trachea_mask.count(), 16, "the mask is the segmenter's");
    assert_eq!(s.trachea_cloud_in_world.len(), 12);
    assert_eq!(
        s.tumor_cloud_in_world.len(),
        3,
        "one tumor pixel has no depth"
    );
    for p in s.trachea_cloud_in_world.valid_points() {
        assert!(
            !s.tumor_cloud_in_world.points_m.contains(p),
            "point {p} is in both clouds"
        );
    }
    assert_eq!(s.trachea_cloud_in_world.frame, carina_core::Frame::World);
}

#[test]
fn segment_frame_names_the_missing_class() {
    let err =
        segment_frame(&fixed(), &frame(), &[labeled(DetectionClass::Trachea, 0.9)]).unwrap_err();
    assert!(matches!(
        err,
        PerceptionError::MissingClass {
            class: DetectionClass::Tumor,
            given: 1
        }
    ));
    assert!(err.to_string().contains("no Tumor box"), "{err}");
    let err =
        segment_frame(&fixed(), &frame(), &[labeled(DetectionClass::Tumor, 0.9)]).unwrap_err();
    assert!(err.to_string().contains("no Trachea box"), "{err}");
}

#[test]
fn segment_frame_uses_the_best_box_per_class() {
    /// Records which scores it was prompted with.
    struct Spy(std::sync::Mutex<Vec<f64>>);
    impl Segmenter for Spy {
        fn segment(&self, f: &RgbdFrame, p: &LabeledBox) -> Result<Mask> {
            self.0.lock().unwrap().push(p.score);
            Ok(Mask::empty(f.intrinsics.width_px, f.intrinsics.height_px))
        }
    }
    let spy = Spy(Default::default());
    let boxes = [
        labeled(DetectionClass::Trachea, 0.3),
        labeled(DetectionClass::Trachea, 0.7),
        labeled(DetectionClass::Tumor, 0.6),
        labeled(DetectionClass::Tumor, 0.2),
    ];
    segment_frame(&spy, &frame(), &boxes).unwrap();
    assert_eq!(*spy.0.lock().unwrap(), vec![0.7, 0.6]);
}

#[test]
fn segment_frame_rejects_masks_of_the_wrong_size() {
    let mut bad = fixed();
    bad.tumor = Mask::empty(2, 2);
    let boxes = [
        labeled(DetectionClass::Tumor, 0.9),
        labeled(DetectionClass::Trachea, 0.8),
    ];
    let err = segment_frame(&bad, &frame(), &boxes).unwrap_err();
    assert!(err.to_string().contains("segmenter tumor mask"), "{err}");
}
