//! Reads the four real PCL files shipped in `tests/data/pcl` (written by the Point Cloud
//! Library; origin and licence in its README). Expected coordinates were decoded independently (a separate Python/numpy LZF
//! decoder) and are the f32 values stored in the files.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::io::{PcdFormat, read_point_cloud, write_pcd};
use carina_core::nalgebra::Point3;
use std::path::PathBuf;

/// The shipped PCL sample files.
fn samples() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/pcl");
    assert!(
        dir.join("README.md").is_file(),
        "the PCL sample files are missing from {}",
        dir.display()
    );
    dir
}

/// `want`: the f32 values stored in the file, written as their exact f64 widening.
fn check_point(p: &Point3<f64>, want: [f64; 3]) {
    for k in 0..3 {
        assert_eq!(p[k], want[k], "coordinate {k} of {p}");
        assert_eq!(f64::from(p[k] as f32), p[k], "an f32 value widened exactly");
    }
}

/// `want`: decimal text of an ascii file's `F 4` field (parsed as f32, as PCL does).
fn check_ascii_point(p: &Point3<f64>, want: [f32; 3]) {
    check_point(p, want.map(f64::from));
}

#[test]
fn bunny_ascii_unorganized() {
    let c = read_point_cloud(samples().join("bunny.pcd")).unwrap();
    assert_eq!(c.len(), 397);
    assert_eq!(c.organized, None);
    assert!(c.colors.is_none());
    check_ascii_point(&c.points_m[0], [0.0054216, 0.11349, 0.040749]);
    check_ascii_point(&c.points_m[198], [0.01097, 0.11058, 0.039648]);
    check_ascii_point(&c.points_m[396], [-0.07793, 0.17516, -0.0444]);
}

#[test]
fn colored_cloud_binary_with_normals_skipped() {
    let c = read_point_cloud(samples().join("colored_cloud.pcd")).unwrap();
    assert_eq!(c.len(), 1000);
    // WIDTH 1 × HEIGHT 1000: PCL calls HEIGHT > 1 organized, and so do we.
    assert_eq!(c.organized, Some((1, 1000)));
    assert_eq!(c.valid_count(), 1000);
    check_point(
        &c.points_m[0],
        [-0.8550515174865723, -0.6315085887908936, 1.4670000076293945],
    );
    check_point(
        &c.points_m[500],
        [0.3818571865558624, -0.37846291065216064, 0.890999972820282],
    );
    check_point(
        &c.points_m[999],
        [0.2712914049625397, -0.3860686123371124, 0.9129999876022339],
    );
    let col = c.colors.as_ref().unwrap();
    assert_eq!(col[0], [0x6c, 0x6d, 0x69]);
    assert_eq!(col[500], [0x8e, 0x8c, 0x85]);
    assert_eq!(col[999], [0xa8, 0xb5, 0xb0]);
}

#[test]
fn milk_binary_compressed_unorganized() {
    let c = read_point_cloud(samples().join("milk_color.pcd")).unwrap();
    assert_eq!(c.len(), 13_704);
    assert_eq!(c.organized, None);
    check_point(
        &c.points_m[0],
        [
            -0.13160760700702667,
            -0.2095429003238678,
            0.7720000147819519,
        ],
    );
    check_point(
        &c.points_m[6852],
        [
            -0.053214289247989655,
            -0.2518810033798218,
            0.7450001239776611,
        ],
    );
    check_point(
        &c.points_m[13_703],
        [
            0.013806669972836971,
            -0.18820670247077942,
            0.7630000114440918,
        ],
    );
    let col = c.colors.as_ref().unwrap();
    assert_eq!(col[0], [0x67, 0x5a, 0x55]);
    assert_eq!(col[13_703], [0x59, 0x53, 0x4e]);
}

#[test]
fn table_scene_binary_compressed_organized_with_nan() {
    let c = read_point_cloud(samples().join("table_scene_mug_stereo_textured.pcd")).unwrap();
    assert_eq!(c.len(), 307_200);
    assert_eq!(c.organized, Some((640, 480)));
    assert_eq!(c.valid_count(), 209_280);
    assert!(c.points_m[0].x.is_nan());
    check_point(
        &c.points_m[6538],
        [-0.3819099962711334, -0.448199987411499, 2.0257999897003174],
    );
    check_point(
        &c.points_m[158_452],
        [
            0.04211200028657913,
            0.019070999696850777,
            0.7781000137329102,
        ],
    );
    check_point(
        &c.points_m[300_789],
        [0.22537000477313995, 0.17903999984264374, 0.7029200196266174],
    );
    let col = c.colors.as_ref().unwrap();
    assert_eq!(col[158_452], [0x9d, 0x9e, 0x69]);
    assert_eq!(col[300_789], [0xe9, 0xeb, 0x13]);

    // Our compressed writer round-trips this real organized cloud bit-exactly.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.pcd");
    write_pcd(&p, &c, PcdFormat::BinaryCompressed).unwrap();
    let back = read_point_cloud(&p).unwrap();
    assert_eq!(back.organized, c.organized);
    assert_eq!(back.colors, c.colors);
    for (a, b) in c.points_m.iter().zip(&back.points_m) {
        for k in 0..3 {
            assert!(a[k].to_bits() == b[k].to_bits() || (a[k].is_nan() && b[k].is_nan()));
        }
    }
}

#[test]
fn truncated_real_files_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "bunny.pcd",
        "colored_cloud.pcd",
        "milk_color.pcd",
        "table_scene_mug_stereo_textured.pcd",
    ] {
        let bytes = std::fs::read(samples().join(name)).unwrap();
        let p = dir.path().join(name);
        // PCL's binary_compressed writer leaves bytes after the compressed block: a cut past
        // the block's end (header + 8 + compressed size) is still a complete file.
        let data = bytes.windows(5).position(|w| w == b"DATA ").unwrap();
        let body = data + bytes[data..].iter().position(|&b| b == b'\n').unwrap() + 1;
        let complete = if bytes[data..body].starts_with(b"DATA binary_compressed") {
            let csize = u32::from_le_bytes(bytes[body..body + 4].try_into().unwrap()) as usize;
            body + 8 + csize
        } else {
            bytes.len()
        };
        for k in 0..40 {
            let cut = bytes.len() * k / 40;
            if cut >= complete {
                continue;
            }
            // An ascii file may end in trailing whitespace: a cut there is still complete.
            if bytes[cut..].iter().all(u8::is_ascii_whitespace) {
                continue;
            }
            std::fs::write(&p, &bytes[..cut]).unwrap();
            let r = read_point_cloud(&p);
            assert!(
                r.is_err(),
                "{name} cut at {cut} of {} bytes was accepted",
                bytes.len()
            );
            let msg = r.unwrap_err().to_string();
            assert!(msg.contains(name), "{msg}");
        }
    }
}
