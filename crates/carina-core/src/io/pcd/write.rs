//! PCD writer.

use crate::io::{Precision, WriteOptions, check_cloud, lzf, pack_rgb, write_bytes};
use crate::{PointCloud, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The PCD data encoding to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PcdFormat {
    /// `DATA ascii`: one point per line.
    Ascii,
    /// `DATA binary`: packed little-endian records.
    Binary,
    /// `DATA binary_compressed`: fields stored one after another, LZF-compressed.
    BinaryCompressed,
}

/// Writes `cloud` as PCD with default [`WriteOptions`] (f64 coordinates in metres).
///
/// Fields are `x y z` (+ `rgb`, PCL packed `0x00RRGGBB` typed `F 4`, when the cloud has
/// colours). Organized clouds write `WIDTH w HEIGHT h`; others `WIDTH n HEIGHT 1`.
pub fn write_pcd(path: impl AsRef<Path>, cloud: &PointCloud, format: PcdFormat) -> Result<()> {
    write_pcd_with(path, cloud, format, &WriteOptions::default())
}

/// Writes `cloud` as PCD with explicit options.
pub fn write_pcd_with(
    path: impl AsRef<Path>,
    cloud: &PointCloud,
    format: PcdFormat,
    opts: &WriteOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_cloud(path, cloud, opts)?;
    let bytes = encode_pcd(cloud, format, opts);
    write_bytes(path, &bytes)
}

/// Encodes a (checked) cloud into PCD bytes.
pub(crate) fn encode_pcd(cloud: &PointCloud, format: PcdFormat, opts: &WriteOptions) -> Vec<u8> {
    let n = cloud.len();
    let (w, h) = cloud.organized.unwrap_or((n as u32, 1));
    let (sz, csz) = match opts.precision {
        Precision::F64 => (8usize, "8"),
        Precision::F32 => (4usize, "4"),
    };
    let has_rgb = cloud.colors.is_some();
    let mut head = String::new();
    let _ = writeln!(
        head,
        "# .PCD v0.7 - Point Cloud Data file format (written by carina)"
    );
    let _ = writeln!(head, "VERSION 0.7");
    let (f, s, t, c) = if has_rgb {
        (
            "x y z rgb",
            format!("{csz} {csz} {csz} 4"),
            "F F F F",
            "1 1 1 1",
        )
    } else {
        ("x y z", format!("{csz} {csz} {csz}"), "F F F", "1 1 1")
    };
    let _ = writeln!(head, "FIELDS {f}\nSIZE {s}\nTYPE {t}\nCOUNT {c}");
    let _ = writeln!(
        head,
        "WIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}"
    );
    let enc = match format {
        PcdFormat::Ascii => "ascii",
        PcdFormat::Binary => "binary",
        PcdFormat::BinaryCompressed => "binary_compressed",
    };
    let _ = writeln!(head, "DATA {enc}");
    let mut out = head.into_bytes();
    let k = opts.scale;
    let coord = |i: usize, a: usize| cloud.points_m[i][a] * k;
    let rgb_bits = |i: usize| cloud.colors.as_ref().map(|c| pack_rgb(c[i])).unwrap_or(0);
    let put = |buf: &mut Vec<u8>, v: f64| match opts.precision {
        Precision::F64 => buf.extend_from_slice(&v.to_le_bytes()),
        Precision::F32 => buf.extend_from_slice(&(v as f32).to_le_bytes()),
    };
    match format {
        PcdFormat::Ascii => {
            let mut s = String::with_capacity(n * 40);
            for i in 0..n {
                for a in 0..3 {
                    let v = coord(i, a);
                    // `{}` prints the shortest string that parses back to the same value.
                    let _ = match opts.precision {
                        Precision::F64 => write!(s, "{}", Fmt(v)),
                        Precision::F32 => write!(s, "{}", Fmt(f64::from(v as f32)).f32()),
                    };
                    s.push(if a < 2 || has_rgb { ' ' } else { '\n' });
                }
                if has_rgb {
                    let _ = writeln!(s, "{}", rgb_bits(i));
                }
            }
            out.extend_from_slice(s.as_bytes());
        }
        PcdFormat::Binary => {
            out.reserve(n * (3 * sz + 4));
            for i in 0..n {
                for a in 0..3 {
                    put(&mut out, coord(i, a));
                }
                if has_rgb {
                    out.extend_from_slice(&rgb_bits(i).to_le_bytes());
                }
            }
        }
        PcdFormat::BinaryCompressed => {
            let mut raw = Vec::with_capacity(n * (3 * sz + 4));
            for a in 0..3 {
                for i in 0..n {
                    put(&mut raw, coord(i, a));
                }
            }
            if has_rgb {
                for i in 0..n {
                    raw.extend_from_slice(&rgb_bits(i).to_le_bytes());
                }
            }
            let comp = lzf::compress(&raw);
            out.extend_from_slice(&(comp.len() as u32).to_le_bytes());
            out.extend_from_slice(&(raw.len() as u32).to_le_bytes());
            out.extend_from_slice(&comp);
        }
    }
    out
}

/// Float formatting that spells NaN/infinity the way PCL and C's `strtod` read them.
pub(crate) struct Fmt(pub f64);

impl Fmt {
    pub(crate) fn f32(self) -> Fmt32 {
        Fmt32(self.0 as f32)
    }
}

pub(crate) struct Fmt32(f32);

impl std::fmt::Display for Fmt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        match special(v) {
            Some(s) => f.write_str(s),
            None if plain(v) => write!(f, "{v}"),
            None => write!(f, "{v:e}"),
        }
    }
}

impl std::fmt::Display for Fmt32 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        match special(f64::from(v)) {
            Some(s) => f.write_str(s),
            None if plain(f64::from(v)) => write!(f, "{v}"),
            None => write!(f, "{v:e}"),
        }
    }
}

/// Plain decimal for moderate magnitudes, exponent notation otherwise (both round-trip).
fn plain(v: f64) -> bool {
    v == 0.0 || (1e-5..1e15).contains(&v.abs())
}

fn special(v: f64) -> Option<&'static str> {
    if v.is_nan() {
        Some("nan")
    } else if v == f64::INFINITY {
        Some("inf")
    } else if v == f64::NEG_INFINITY {
        Some("-inf")
    } else {
        None
    }
}
