//! Point-cloud files: PCD (PCL) and PLY readers and writers.
//!
//! * [`read_point_cloud`] picks the reader by extension (`.pcd`, `.ply`, case-insensitive).
//! * [`write_pcd`] writes `ascii`, `binary` or `binary_compressed` (LZF) PCD.
//! * [`write_ply`] writes `ascii` or `binary_little_endian` PLY.
//!
//! **Units.** Coordinates in the file are taken to be metres and are multiplied by
//! [`ReadOptions::scale`] on reading (use `0.001` for files in millimetres, as Zivid writes
//! them). Writers write metres unless [`WriteOptions::scale`] says otherwise.
//!
//! **Organized clouds.** A PCD with `HEIGHT > 1`, or a PLY that states its grid (see [`ply`]),
//! is read as organized: every entry is kept, with NaN coordinates where no point was measured.
//! An unorganized file keeps only its finite points (the [`PointCloud`] invariant); any entry
//! with a NaN or infinite coordinate is dropped, colours kept in step.
//!
//! **Colour.** PCD `rgb`/`rgba` fields hold PCL's packed colour (the 4 bytes of the field are
//! read as a `u32` `0xAARRGGBB`, whether the field is typed `F` or `U`). PLY uses `red`,
//! `green`, `blue` vertex properties. Every other field or property (normals, curvature,
//! intensity, any type, size and count) is skipped.
//!
//! Files carry no frame tag: the cloud is tagged with [`ReadOptions::frame`].
//!
//! Errors are [`CoreError::Io`] (cannot read/write) or [`CoreError::Parse`] naming the file and
//! the header line/field or data element; malformed or truncated input never panics.
//!
//! # Bounds
//!
//! Files are outside data and may be truncated, corrupt or crafted. The readers hold to:
//!
//! * **file size**: at most [`MAX_CLOUD_FILE_BYTES`] (checked while reading, so a device file
//!   or a FIFO is an error, not a hang or an out-of-memory abort);
//! * **counts against bytes**: a header's point/vertex count is checked against the bytes
//!   actually present before anything is allocated for it (binary: `count × record size` must
//!   fit in the data; ascii: at most one entry per 2 (PCD) or 3 (PLY) bytes of data is
//!   reserved; `binary_compressed`: the declared sizes must agree with the header and with the
//!   largest LZF expansion of the compressed bytes). A header claiming 1.6 × 10¹⁹ points is an
//!   error naming the field in microseconds and a few kB;
//! * memory stays within a small multiple of the file size (≤ 32 bytes per point, plus colour);
//! * no recursion; every count, offset and size is checked arithmetic.
//!
//! [`capture`] states the bounds of the capture files (images, JSON).

pub mod capture;
pub mod cloud_set;
mod lzf;
pub mod pcd;
pub mod ply;

pub use cloud_set::{cloud_files, read_cloud_set};
pub use pcd::{PcdFormat, write_pcd, write_pcd_with};
pub use ply::{PlyFormat, write_ply, write_ply_with};

use crate::{CoreError, Frame, PointCloud, Result};
use std::path::{Path, PathBuf};

/// Options for reading a point-cloud file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadOptions {
    /// Factor from file units to metres (1.0: the file is in metres; 0.001: millimetres).
    pub scale: f64,
    /// The frame the returned cloud is tagged with.
    pub frame: Frame,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            frame: Frame::Camera,
        }
    }
}

/// Scalar type of the coordinates a writer emits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// 64-bit floats: lossless for `PointCloud` (the default).
    #[default]
    F64,
    /// 32-bit floats: what PCL's `PointXYZ`/`PointXYZRGB` and most tools expect.
    F32,
}

/// Options for writing a point-cloud file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WriteOptions {
    /// Coordinate precision in the file.
    pub precision: Precision,
    /// Factor from metres to file units (1.0: metres; 1000.0: millimetres).
    pub scale: f64,
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self {
            precision: Precision::F64,
            scale: 1.0,
        }
    }
}

/// Largest point-cloud file the readers accept (bytes): 1 GiB (a full-resolution Zivid 2+ M60
/// capture, 2448 × 2048 points as `x y z rgb` f32, is 80 MB binary, ~250 MB ascii).
pub const MAX_CLOUD_FILE_BYTES: u64 = 1 << 30;

/// Reads a `.pcd` or `.ply` file (chosen by extension) with default [`ReadOptions`].
pub fn read_point_cloud(path: impl AsRef<Path>) -> Result<PointCloud> {
    read_point_cloud_with(path, &ReadOptions::default())
}

/// Reads a `.pcd` or `.ply` file (chosen by extension).
pub fn read_point_cloud_with(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<PointCloud> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !(opts.scale.is_finite() && opts.scale > 0.0) {
        return Err(parse_err(
            path,
            "scale",
            format!("must be finite and > 0, got {}", opts.scale),
        ));
    }
    if !matches!(ext.as_deref(), Some("pcd" | "ply")) {
        return Err(parse_err(
            path,
            "extension",
            "unknown point-cloud format (expected .pcd or .ply)",
        ));
    }
    let bytes = read_bytes_limited(path, MAX_CLOUD_FILE_BYTES)?;
    read_point_cloud_bytes(path, &bytes, opts)
}

/// Parses the bytes of a `.pcd` or `.ply` file (chosen by the extension of `path`, which is
/// otherwise used only in error messages) — the same reader as [`read_point_cloud_with`], for
/// data that is already in memory.
pub fn read_point_cloud_bytes(path: &Path, bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !(opts.scale.is_finite() && opts.scale > 0.0) {
        return Err(parse_err(
            path,
            "scale",
            format!("must be finite and > 0, got {}", opts.scale),
        ));
    }
    if bytes.len() as u64 > MAX_CLOUD_FILE_BYTES {
        return Err(parse_err(
            path,
            "<file>",
            format!("larger than {MAX_CLOUD_FILE_BYTES} bytes (limit MAX_CLOUD_FILE_BYTES)"),
        ));
    }
    match ext.as_deref() {
        Some("pcd") => pcd::read_pcd_bytes(path, bytes, opts),
        Some("ply") => ply::read_ply_bytes(path, bytes, opts),
        _ => Err(parse_err(
            path,
            "extension",
            "unknown point-cloud format (expected .pcd or .ply)",
        )),
    }
}

/// Reads at most `limit` bytes of `path`; a longer file is a [`CoreError::Parse`] naming the
/// limit (read through `take`, so device files and FIFOs cannot make it hang or exhaust memory).
pub(crate) fn read_bytes_limited(path: &Path, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let io_err = |source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io_err)?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(io_err)?;
    if bytes.len() as u64 > limit {
        return Err(parse_err(
            path,
            "<file>",
            format!("larger than {limit} bytes (the reader's limit)"),
        ));
    }
    Ok(bytes)
}

pub(crate) fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).map_err(|source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    })
}

pub(crate) fn parse_err(
    path: &Path,
    field: impl Into<String>,
    msg: impl Into<String>,
) -> CoreError {
    CoreError::Parse {
        path: PathBuf::from(path),
        field: field.into(),
        message: msg.into(),
    }
}

/// Checks a cloud before writing: colours and grid must agree with the point count.
pub(crate) fn check_cloud(path: &Path, cloud: &PointCloud, opts: &WriteOptions) -> Result<()> {
    if let Some(c) = &cloud.colors
        && c.len() != cloud.len()
    {
        return Err(parse_err(
            path,
            "colors",
            format!("{} colours for {} points", c.len(), cloud.len()),
        ));
    }
    if let Some((w, h)) = cloud.organized
        && (w as usize) * (h as usize) != cloud.len()
    {
        return Err(parse_err(
            path,
            "organized",
            format!("{w} x {h} grid for {} points", cloud.len()),
        ));
    }
    if !(opts.scale.is_finite() && opts.scale > 0.0) {
        return Err(parse_err(
            path,
            "scale",
            format!("must be finite and > 0, got {}", opts.scale),
        ));
    }
    Ok(())
}

/// A numeric scalar type as stored in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    /// Decodes one value from exactly `size()` bytes.
    pub(crate) fn decode(self, b: &[u8], little: bool) -> f64 {
        let mut a = [0u8; 8];
        let n = self.size().min(b.len());
        a[..n].copy_from_slice(&b[..n]);
        if !little {
            a[..n].reverse();
        }
        match self {
            Scalar::I8 => f64::from(a[0] as i8),
            Scalar::U8 => f64::from(a[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([a[0], a[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([a[0], a[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::I64 => i64::from_le_bytes(a) as f64,
            Scalar::U64 => u64::from_le_bytes(a) as f64,
            Scalar::F32 => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::F64 => f64::from_le_bytes(a),
        }
    }

    /// Parses one ASCII token of this type.
    pub(crate) fn parse(self, tok: &str) -> Option<f64> {
        match self {
            Scalar::F32 => tok.parse::<f32>().ok().map(f64::from),
            Scalar::F64 => tok.parse::<f64>().ok(),
            Scalar::I8 | Scalar::I16 | Scalar::I32 | Scalar::I64 => {
                tok.parse::<i64>().ok().map(|v| v as f64)
            }
            Scalar::U8 | Scalar::U16 | Scalar::U32 | Scalar::U64 => {
                tok.parse::<u64>().ok().map(|v| v as f64)
            }
        }
    }
}

/// Unpacks PCL's packed colour `0x00RRGGBB` (alpha ignored).
pub(crate) fn unpack_rgb(bits: u32) -> [u8; 3] {
    [(bits >> 16) as u8, (bits >> 8) as u8, bits as u8]
}

/// Packs an RGB8 colour the PCL way, `0x00RRGGBB` (alpha byte 0, so the bits read as a
/// finite `f32` when the field is typed `F`).
pub(crate) fn pack_rgb(c: [u8; 3]) -> u32 {
    (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2])
}

/// Builds the cloud from decoded entries, applying scale and the organized/unorganized rule.
pub(crate) fn assemble(
    xyz: Vec<[f64; 3]>,
    colors: Option<Vec<[u8; 3]>>,
    organized: Option<(u32, u32)>,
    opts: &ReadOptions,
) -> PointCloud {
    use nalgebra::Point3;
    let s = opts.scale;
    let pts: Vec<Point3<f64>> = xyz
        .iter()
        .map(|p| Point3::new(p[0] * s, p[1] * s, p[2] * s))
        .collect();
    let cloud = PointCloud {
        frame: opts.frame,
        points_m: pts,
        colors,
        organized,
    };
    if organized.is_some() {
        cloud
    } else {
        cloud.to_unorganized()
    }
}

#[cfg(test)]
mod tests;
