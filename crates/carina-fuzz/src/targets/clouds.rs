//! PCD and PLY targets (in memory, through `read_point_cloud_bytes`).

use super::{dict, rejected, seed_file};
use crate::engine::{Target, Verdict};
use carina_core::io::{
    PcdFormat, PlyFormat, Precision, ReadOptions, WriteOptions, read_point_cloud_bytes,
    write_pcd_with, write_ply_with,
};
use carina_core::{Frame, PointCloud};
use nalgebra::Point3;
use std::path::Path;
use std::time::Duration;

/// Small clouds in every shape the writers produce.
fn sample_clouds() -> Vec<PointCloud> {
    let pts: Vec<Point3<f64>> = (0..12)
        .map(|i| {
            let f = f64::from(i);
            if i % 5 == 3 {
                Point3::new(f64::NAN, f64::NAN, f64::NAN)
            } else {
                Point3::new(0.01 * f, -0.02 * f, 0.4 + 0.001 * f)
            }
        })
        .collect();
    let colors: Vec<[u8; 3]> = (0..12).map(|i| [i as u8 * 20, 7, 255 - i as u8]).collect();
    let organized = PointCloud {
        frame: Frame::Camera,
        points_m: pts.clone(),
        colors: Some(colors),
        organized: Some((4, 3)),
    };
    let plain = PointCloud::new(
        Frame::Camera,
        pts.into_iter().filter(|p| p.x.is_finite()).collect(),
    );
    vec![organized, plain]
}

fn written(ext: &str, write: impl Fn(&Path, &PointCloud, &WriteOptions)) -> Vec<(String, Vec<u8>)> {
    let dir = tempfile::tempdir().ok();
    let Some(dir) = dir else { return Vec::new() };
    let mut out = Vec::new();
    for (ci, c) in sample_clouds().iter().enumerate() {
        for (pi, precision) in [Precision::F64, Precision::F32].into_iter().enumerate() {
            let p = dir.path().join(format!("s{ci}{pi}.{ext}"));
            let o = WriteOptions {
                precision,
                ..WriteOptions::default()
            };
            write(&p, c, &o);
            if let Ok(b) = std::fs::read(&p) {
                out.push((format!("generated {ext} cloud {ci} precision {pi}"), b));
            }
        }
    }
    out
}

/// Invariants of an accepted cloud.
fn check_cloud(c: &PointCloud) -> Result<Verdict, String> {
    if let Some(col) = &c.colors
        && col.len() != c.len()
    {
        return Err(format!("{} colours for {} points", col.len(), c.len()));
    }
    match c.organized {
        Some((w, h)) if u64::from(w) * u64::from(h) != c.len() as u64 => {
            Err(format!("organized {w} x {h} with {} entries", c.len()))
        }
        None if c
            .points_m
            .iter()
            .any(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())) =>
        {
            Err("unorganized cloud keeps a non-finite point".into())
        }
        _ => Ok(Verdict::Accepted),
    }
}

const MARKERS: [&str; 1] = ["field `"];

fn cloud_target(
    name: &'static str,
    file: &'static str,
    seeds: Vec<(String, Vec<u8>)>,
    tokens: &[&str],
) -> Target {
    let opts = ReadOptions::default();
    Target {
        name,
        seeds,
        dict: dict(tokens),
        max_len: 64 << 10,
        // ≤ 32 bytes per point + colour for at most one point per input byte, plus 1 MB.
        mem_limit: |len| super::limit(1 << 20, 64, len),
        time_limit: Duration::from_millis(250),
        harness: Box::new(
            move |b| match read_point_cloud_bytes(Path::new(file), b, &opts) {
                Ok(c) => check_cloud(&c),
                Err(e) => rejected(e.to_string(), file, &MARKERS),
            },
        ),
    }
}

/// PCD: ascii, binary, binary_compressed seeds (+ a shipped trachea cloud).
pub fn pcd() -> Target {
    let mut seeds = Vec::new();
    for (f, tag) in [
        (PcdFormat::Ascii, "pcd_ascii"),
        (PcdFormat::Binary, "pcd_binary"),
        (PcdFormat::BinaryCompressed, "pcd_compressed"),
    ] {
        seeds.extend(
            written("pcd", |p, c, o| {
                let _ = write_pcd_with(p, c, f, o);
            })
            .into_iter()
            .map(|(n, b)| (format!("{tag}: {n}"), b)),
        );
    }
    seeds.push((
        "absurd POINTS".into(),
        b"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 16000000000000000000\nHEIGHT 1\nPOINTS 16000000000000000000\nDATA binary\n\0\0\0\0".to_vec(),
    ));
    seeds.extend(seed_file("datasets/trachea_clouds/model_1_trachea.pcd"));
    cloud_target(
        "pcd",
        "fuzz_input.pcd",
        seeds,
        &[
            "VERSION .7\n",
            "FIELDS x y z rgb\n",
            "SIZE 4 4 4 4\n",
            "TYPE F F F U\n",
            "COUNT 1 1 1 1\n",
            "WIDTH ",
            "HEIGHT ",
            "POINTS ",
            "VIEWPOINT 0 0 0 1 0 0 0\n",
            "DATA ascii\n",
            "DATA binary\n",
            "DATA binary_compressed\n",
            " _ ",
            " normal_x ",
            " rgba ",
            " 8 ",
            " I ",
            " U ",
            " F ",
            "\n",
        ],
    )
}

/// PLY: ascii, binary little- and big-endian seeds.
pub fn ply() -> Target {
    let mut seeds = Vec::new();
    for (f, tag) in [
        (PlyFormat::Ascii, "ply_ascii"),
        (PlyFormat::BinaryLittleEndian, "ply_binary_le"),
    ] {
        seeds.extend(
            written("ply", |p, c, o| {
                let _ = write_ply_with(p, c, f, o);
            })
            .into_iter()
            .map(|(n, b)| (format!("{tag}: {n}"), b)),
        );
    }
    seeds.push((
        "big endian with faces".into(),
        b"ply\nformat binary_big_endian 1.0\ncomment width 1 height 1\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\x3f\x80\0\0\x40\0\0\0\x40\x40\0\0\x03\0\0\0\0\0\0\0\x01\0\0\0\x02".to_vec(),
    ));
    seeds.push((
        "ascii with a list before the vertices".into(),
        b"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n3 0 1 2\n0 0 1 255 0 0\n1 1 1 0 255 0\n".to_vec(),
    ));
    seeds.push((
        "absurd vertex count".into(),
        b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec(),
    ));
    cloud_target(
        "ply",
        "fuzz_input.ply",
        seeds,
        &[
            "ply\n",
            "format ascii 1.0\n",
            "format binary_little_endian 1.0\n",
            "format binary_big_endian 1.0\n",
            "element vertex ",
            "element face ",
            "property float x\n",
            "property uchar red\n",
            "property list uchar int vertex_indices\n",
            "property list int int idx\n",
            "obj_info num_cols ",
            "obj_info num_rows ",
            "comment width=",
            "end_header\n",
            "\n",
        ],
    )
}
