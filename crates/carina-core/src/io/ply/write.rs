//! PLY writer.

use crate::io::pcd::write::Fmt;
use crate::io::{Precision, WriteOptions, check_cloud, write_bytes};
use crate::{PointCloud, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The PLY encoding to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyFormat {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLittleEndian,
}

/// Writes `cloud` as PLY with default [`WriteOptions`] (f64 coordinates in metres).
///
/// One `vertex` element with `x y z` (+ `uchar red green blue`). An organized cloud writes its
/// grid as `obj_info num_cols W` / `obj_info num_rows H` (PCL's convention), row-major, NaN kept.
pub fn write_ply(path: impl AsRef<Path>, cloud: &PointCloud, format: PlyFormat) -> Result<()> {
    write_ply_with(path, cloud, format, &WriteOptions::default())
}

/// Writes `cloud` as PLY with explicit options.
pub fn write_ply_with(
    path: impl AsRef<Path>,
    cloud: &PointCloud,
    format: PlyFormat,
    opts: &WriteOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_cloud(path, cloud, opts)?;
    write_bytes(path, &encode_ply(cloud, format, opts))
}

pub(crate) fn encode_ply(cloud: &PointCloud, format: PlyFormat, opts: &WriteOptions) -> Vec<u8> {
    let n = cloud.len();
    let mut head = String::from("ply\n");
    let _ = writeln!(
        head,
        "format {} 1.0",
        match format {
            PlyFormat::Ascii => "ascii",
            PlyFormat::BinaryLittleEndian => "binary_little_endian",
        }
    );
    let _ = writeln!(
        head,
        "comment written by carina; units: metres x {}",
        opts.scale
    );
    if let Some((w, h)) = cloud.organized {
        let _ = writeln!(head, "obj_info num_cols {w}\nobj_info num_rows {h}");
    }
    let ty = match opts.precision {
        Precision::F64 => "double",
        Precision::F32 => "float",
    };
    let _ = writeln!(head, "element vertex {n}");
    for a in ["x", "y", "z"] {
        let _ = writeln!(head, "property {ty} {a}");
    }
    if cloud.colors.is_some() {
        for c in ["red", "green", "blue"] {
            let _ = writeln!(head, "property uchar {c}");
        }
    }
    head.push_str("end_header\n");
    let mut out = head.into_bytes();
    let k = opts.scale;
    match format {
        PlyFormat::Ascii => {
            let mut s = String::with_capacity(n * 40);
            for (i, p) in cloud.points_m.iter().enumerate() {
                for a in 0..3 {
                    let v = p[a] * k;
                    let _ = match opts.precision {
                        Precision::F64 => write!(s, "{}", Fmt(v)),
                        Precision::F32 => write!(s, "{}", Fmt(v).f32()),
                    };
                    if a < 2 {
                        s.push(' ');
                    }
                }
                if let Some(c) = &cloud.colors {
                    let _ = write!(s, " {} {} {}", c[i][0], c[i][1], c[i][2]);
                }
                s.push('\n');
            }
            out.extend_from_slice(s.as_bytes());
        }
        PlyFormat::BinaryLittleEndian => {
            for (i, p) in cloud.points_m.iter().enumerate() {
                for a in 0..3 {
                    let v = p[a] * k;
                    match opts.precision {
                        Precision::F64 => out.extend_from_slice(&v.to_le_bytes()),
                        Precision::F32 => out.extend_from_slice(&(v as f32).to_le_bytes()),
                    }
                }
                if let Some(c) = &cloud.colors {
                    out.extend_from_slice(&c[i]);
                }
            }
        }
    }
    out
}
