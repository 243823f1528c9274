//! Dataset generation: files, COCO consistency with the masks, determinism.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_camera::dataset::{DatasetSpec, generate};
use carina_core::io::capture::{PngPixels, read_png};
use carina_core::scene::{CameraResolution, Scene};
use std::path::Path;

#[test]
fn generated_dataset_is_consistent_and_deterministic() {
    let template = Scene::load(carina_core::fixtures::scene_path("model_1")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let spec = |out: &Path| DatasetSpec {
        scenes: 3,
        seed: 11,
        resolution: CameraResolution::Sub4x4,
        out: out.to_path_buf(),
        threads: 2,
        distance_m: carina_camera::dataset::DEFAULT_DISTANCE_M,
    };
    let mut calls = 0;
    let summary = generate(&spec(dir.path()), &template, &mut |_, _| calls += 1).unwrap();
    assert_eq!((summary.images, calls), (3, 3));
    let coco: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("coco.json")).unwrap())
            .unwrap();
    assert_eq!(coco["images"].as_array().unwrap().len(), 3);
    assert_eq!(coco["categories"].as_array().unwrap().len(), 5);
    let anns = coco["annotations"].as_array().unwrap();
    assert!(anns.len() >= 6, "{}", anns.len());
    for a in anns {
        let mask_file = dir.path().join(a["mask_file"].as_str().unwrap());
        let PngPixels::Gray8(mask) = read_png(&mask_file, 612, 512).unwrap() else {
            panic!()
        };
        let area = mask.iter().filter(|m| **m == 255).count() as u64;
        assert_eq!(area, a["area"].as_u64().unwrap());
        let rle: Vec<u64> = a["segmentation"]["counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_u64().unwrap())
            .collect();
        assert_eq!(rle.iter().sum::<u64>(), 612 * 512);
        assert_eq!(rle.iter().skip(1).step_by(2).sum::<u64>(), area);
        let b: Vec<u64> = a["bbox"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        // Every mask pixel lies inside the box and the box is tight.
        let (mut x0, mut y0, mut x1, mut y1) = (u64::MAX, u64::MAX, 0, 0);
        for (i, m) in mask.iter().enumerate() {
            if *m == 255 {
                let (x, y) = ((i % 612) as u64, (i / 612) as u64);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
        assert_eq!(b, vec![x0, y0, x1 - x0 + 1, y1 - y0 + 1]);
    }
    // Same seed, same images.
    let dir2 = tempfile::tempdir().unwrap();
    generate(&spec(dir2.path()), &template, &mut |_, _| {}).unwrap();
    for f in [
        "images/00002.png",
        "depth/00003_depth.png",
        "labels/00001_label.png",
    ] {
        assert_eq!(
            std::fs::read(dir.path().join(f)).unwrap(),
            std::fs::read(dir2.path().join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn shipped_small_dataset_and_trachea_clouds_read_back() {
    let root = carina_core::fixtures::workspace_root().join("datasets");
    let coco: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("synthetic_small/coco.json")).unwrap(),
    )
    .unwrap();
    let images = coco["images"].as_array().unwrap();
    assert!(images.len() >= 10);
    for im in images {
        let f = root
            .join("synthetic_small")
            .join(im["file_name"].as_str().unwrap());
        assert!(matches!(
            read_png(&f, 612, 512).unwrap(),
            PngPixels::Rgb8(_)
        ));
    }
    for m in 1..=4 {
        let c = carina_core::io::read_point_cloud(
            root.join(format!("trachea_clouds/model_{m}_trachea.pcd")),
        )
        .unwrap();
        assert!(c.valid_count() > 5_000, "model_{m}: {}", c.valid_count());
        // World frame: points near the tissue at the origin, below the rim.
        assert!(
            c.valid_points()
                .all(|p| p.coords.norm() < 0.06 && p.z < 0.005)
        );
    }
}
