//! Round-trip and robustness tests of the readers and writers.

use super::*;
use crate::io::pcd::write::encode_pcd;
use crate::io::ply::write::encode_ply;
use nalgebra::Point3;

fn sample_cloud(organized: bool, colors: bool) -> PointCloud {
    let (w, h) = (7u32, 5u32);
    let mut pts = Vec::new();
    let mut cols = Vec::new();
    for r in 0..h {
        for c in 0..w {
            let k = f64::from(r * w + c);
            let p = if organized && (r + c) % 4 == 0 {
                Point3::new(f64::NAN, f64::NAN, f64::NAN)
            } else {
                // Values that are not representable in decimal with few digits.
                Point3::new(
                    0.1 * k + 1e-17 * k,
                    -0.3 / (k + 1.0),
                    std::f64::consts::PI * k * 1e-3,
                )
            };
            pts.push(p);
            cols.push([(k * 7.0) as u8, (255 - r * 3) as u8, (c * 30) as u8]);
        }
    }
    PointCloud {
        frame: Frame::Camera,
        points_m: pts,
        colors: colors.then_some(cols),
        organized: organized.then_some((w, h)),
    }
}

fn same_bits(a: &PointCloud, b: &PointCloud) {
    assert_eq!(a.len(), b.len());
    assert_eq!(a.organized, b.organized);
    assert_eq!(a.colors, b.colors);
    for (p, q) in a.points_m.iter().zip(&b.points_m) {
        for k in 0..3 {
            let (x, y) = (p[k], q[k]);
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{x} vs {y}"
            );
        }
    }
}

fn all_encodings(c: &PointCloud, o: &WriteOptions) -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("pcd", encode_pcd(c, PcdFormat::Ascii, o)),
        ("pcd", encode_pcd(c, PcdFormat::Binary, o)),
        ("pcd", encode_pcd(c, PcdFormat::BinaryCompressed, o)),
        ("ply", encode_ply(c, PlyFormat::Ascii, o)),
        ("ply", encode_ply(c, PlyFormat::BinaryLittleEndian, o)),
    ]
}

fn decode(ext: &str, bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud> {
    let p = Path::new(if ext == "pcd" { "mem.pcd" } else { "mem.ply" });
    if ext == "pcd" {
        pcd::read_pcd_bytes(p, bytes, opts)
    } else {
        ply::read_ply_bytes(p, bytes, opts)
    }
}

#[test]
fn every_writer_round_trips_bit_exact() {
    for organized in [false, true] {
        for colors in [false, true] {
            let c = sample_cloud(organized, colors);
            for (ext, bytes) in all_encodings(&c, &WriteOptions::default()) {
                let back = decode(ext, &bytes, &ReadOptions::default()).unwrap();
                // Unorganized clouds hold only finite points, so compare against that.
                let want = if organized {
                    c.clone()
                } else {
                    c.to_unorganized()
                };
                same_bits(&want, &back);
            }
        }
    }
}

#[test]
fn f32_precision_round_trips_f32_values_and_scale_is_applied() {
    let mut c = sample_cloud(true, true);
    for p in &mut c.points_m {
        *p = p.map(|v| f64::from(v as f32));
    }
    let o = WriteOptions {
        precision: Precision::F32,
        scale: 1.0,
    };
    for (ext, bytes) in all_encodings(&c, &o) {
        same_bits(&c, &decode(ext, &bytes, &ReadOptions::default()).unwrap());
    }
    // Written in millimetres, read back with scale 0.001.
    let mm = WriteOptions {
        precision: Precision::F64,
        scale: 1000.0,
    };
    let r = ReadOptions {
        scale: 0.001,
        frame: Frame::Trachea,
    };
    for (ext, bytes) in all_encodings(&c, &mm) {
        let back = decode(ext, &bytes, &r).unwrap();
        assert_eq!(back.frame, Frame::Trachea);
        for (p, q) in c.points_m.iter().zip(&back.points_m) {
            if p.x.is_finite() {
                assert!((p - q).norm() < 1e-15, "{p} vs {q}");
            }
        }
    }
}

#[test]
fn truncated_and_corrupted_input_is_an_error_never_a_panic() {
    let c = sample_cloud(true, true);
    for (ext, bytes) in all_encodings(&c, &WriteOptions::default()) {
        for cut in 0..bytes.len() {
            // Ascii files cut at a line end can still be complete; all others must fail.
            let r = decode(ext, &bytes[..cut], &ReadOptions::default());
            if let Ok(back) = r {
                assert!(
                    back.len() == c.len(),
                    "{ext}: cut at {cut} gave a short cloud"
                );
            }
        }
        // Flip bytes deterministically: must not panic (result may be Ok for data bytes).
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..2000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let mut b = bytes.clone();
            let i = (state % b.len() as u64) as usize;
            b[i] = (state >> 32) as u8;
            let _ = decode(ext, &b, &ReadOptions::default());
        }
    }
    for garbage in [
        &b""[..],
        b"ply\n",
        b"VERSION 0.7\nDATA binary\n",
        b"\xff\xfe\x00",
        b"ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nend_header\n",
    ] {
        assert!(decode("pcd", garbage, &ReadOptions::default()).is_err());
        assert!(decode("ply", garbage, &ReadOptions::default()).is_err());
    }
}

#[test]
fn errors_name_file_and_field() {
    let hdr = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
    let e = decode("pcd", hdr.as_bytes(), &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("mem.pcd") && e.contains("SIZE"), "{e}");
    let huge = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4000000000\nHEIGHT 4000000000\nDATA binary\n";
    let e = decode("pcd", huge.as_bytes(), &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("DATA") || e.contains("POINTS"), "{e}");
    let bad = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1 2 3\n1 zz 3\n";
    let e = decode("pcd", bad.as_bytes(), &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("point 1") && e.contains("`y`"), "{e}");
    let ply = "ply\nformat ascii 1.0\nobj_info num_cols 3\nobj_info num_rows 2\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    let e = decode("ply", ply.as_bytes(), &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("num_cols"), "{e}");
    let e = read_point_cloud("cloud.xyz").unwrap_err().to_string();
    assert!(e.contains("cloud.xyz") && e.contains("extension"), "{e}");
    let e = read_point_cloud("/nonexistent/c.pcd").unwrap_err();
    assert!(matches!(e, CoreError::Io { .. }));
}

#[test]
fn ply_skips_other_properties_elements_and_lists() {
    // A face element before the vertices, a list and an extra property inside the vertex.
    let mut b = b"ply\nformat binary_little_endian 1.0\ncomment width: 2\ncomment height=1\nelement face 2\nproperty list uchar int vertex_indices\nelement vertex 2\nproperty float nx\nproperty float x\nproperty list uchar short junk\nproperty double y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\nend_header\n".to_vec();
    for _ in 0..2 {
        b.extend_from_slice(&[3u8]); // list count
        for k in 0..3i32 {
            b.extend_from_slice(&k.to_le_bytes());
        }
    }
    for i in 0..2u8 {
        b.extend_from_slice(&9.5f32.to_le_bytes());
        b.extend_from_slice(&(f32::from(i) + 0.25).to_le_bytes());
        b.push(2);
        b.extend_from_slice(&[1, 0, 2, 0]);
        b.extend_from_slice(&(-1.5f64).to_le_bytes());
        b.extend_from_slice(&2.0f32.to_le_bytes());
        b.extend_from_slice(&[10 + i, 20, 30, 255]);
    }
    let c = decode("ply", &b, &ReadOptions::default()).unwrap();
    assert_eq!(c.organized, None); // height 1: a row, kept unorganized
    assert_eq!(
        c.points_m,
        vec![Point3::new(0.25, -1.5, 2.0), Point3::new(1.25, -1.5, 2.0)]
    );
    assert_eq!(c.colors, Some(vec![[10, 20, 30], [11, 20, 30]]));
}
