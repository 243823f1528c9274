//! PCD (Point Cloud Library) files, versions .5–0.7.
//!
//! Reading handles `DATA ascii`, `binary` and `binary_compressed` (LZF, fields stored one after
//! another). `x y z` may have any numeric type; `rgb`/`rgba` are PCL packed colours; fields named
//! anything else (including PCL's `_` padding) are skipped whatever their TYPE, SIZE and COUNT.
//! `VIEWPOINT` is parsed for validity but not applied (PCL does not apply it either).
//! `HEIGHT > 1` means organized (`WIDTH × HEIGHT`, NaN kept).

pub(crate) mod write;

pub use write::{PcdFormat, write_pcd, write_pcd_with};

use super::{ReadOptions, Scalar, assemble, lzf, parse_err, unpack_rgb};
use crate::{PointCloud, Result};
use std::path::Path;

#[derive(Debug, Clone)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
    /// Byte offset inside one point record.
    offset: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Data {
    Ascii,
    Binary,
    Compressed,
}

#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    width: usize,
    height: usize,
    points: usize,
    data: Data,
    /// Byte offset of the data section.
    body: usize,
    /// Record size in bytes.
    stride: usize,
}

/// Splits `bytes[start..]` at the next `\n`: returns the line (without `\r\n`) and the next start.
fn next_line(bytes: &[u8], start: usize) -> Option<(&[u8], usize)> {
    if start >= bytes.len() {
        return None;
    }
    let rest = &bytes[start..];
    let (line, next) = match rest.iter().position(|&b| b == b'\n') {
        Some(i) => (&rest[..i], start + i + 1),
        None => (rest, bytes.len()),
    };
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    Some((line, next))
}

fn scalar_of(ty: &str, size: usize) -> Option<Scalar> {
    Some(match (ty, size) {
        ("F", 4) => Scalar::F32,
        ("F", 8) => Scalar::F64,
        ("I", 1) => Scalar::I8,
        ("I", 2) => Scalar::I16,
        ("I", 4) => Scalar::I32,
        ("I", 8) => Scalar::I64,
        ("U", 1) => Scalar::U8,
        ("U", 2) => Scalar::U16,
        ("U", 4) => Scalar::U32,
        ("U", 8) => Scalar::U64,
        _ => return None,
    })
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header> {
    let mut names: Option<Vec<String>> = None;
    let mut sizes: Option<Vec<usize>> = None;
    let mut types: Option<Vec<String>> = None;
    let mut counts: Option<Vec<usize>> = None;
    let (mut width, mut height, mut points) = (None, None, None);
    let mut pos = 0;
    let mut lineno = 0;
    loop {
        let Some((raw, next)) = next_line(bytes, pos) else {
            return Err(parse_err(path, "header", "file ends before the DATA line"));
        };
        lineno += 1;
        pos = next;
        let line = std::str::from_utf8(raw)
            .map_err(|_| parse_err(path, format!("header line {lineno}"), "not ASCII text"))?;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut toks = line.split_whitespace();
        let key = toks.next().unwrap_or("").to_ascii_uppercase();
        let vals: Vec<&str> = toks.collect();
        let at = |k: &str| format!("header line {lineno} ({k})");
        let num = |v: &[&str], k: &str| -> Result<usize> {
            match v {
                [one] => one
                    .parse::<usize>()
                    .map_err(|_| parse_err(path, at(k), format!("`{one}` is not a count"))),
                _ => Err(parse_err(path, at(k), "expected one number")),
            }
        };
        match key.as_str() {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => names = Some(vals.iter().map(|s| s.to_string()).collect()),
            "SIZE" => {
                let v: std::result::Result<Vec<usize>, _> =
                    vals.iter().map(|s| s.parse::<usize>()).collect();
                sizes = Some(v.map_err(|_| parse_err(path, at("SIZE"), "not a list of sizes"))?);
            }
            "TYPE" => types = Some(vals.iter().map(|s| s.to_ascii_uppercase()).collect()),
            "COUNT" => {
                let v: std::result::Result<Vec<usize>, _> =
                    vals.iter().map(|s| s.parse::<usize>()).collect();
                counts = Some(v.map_err(|_| parse_err(path, at("COUNT"), "not a list of counts"))?);
            }
            "WIDTH" => width = Some(num(&vals, "WIDTH")?),
            "HEIGHT" => height = Some(num(&vals, "HEIGHT")?),
            "POINTS" => points = Some(num(&vals, "POINTS")?),
            "VIEWPOINT" => {
                if vals.len() != 7 || vals.iter().any(|v| v.parse::<f64>().is_err()) {
                    return Err(parse_err(path, at("VIEWPOINT"), "expected 7 numbers"));
                }
            }
            "DATA" => {
                let data = match vals.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                    Some("ascii") => Data::Ascii,
                    Some("binary") => Data::Binary,
                    Some("binary_compressed") => Data::Compressed,
                    other => {
                        return Err(parse_err(
                            path,
                            at("DATA"),
                            format!("unknown data encoding {other:?}"),
                        ));
                    }
                };
                return finish_header(
                    path, names, sizes, types, counts, width, height, points, data, pos,
                );
            }
            other => {
                return Err(parse_err(path, at(other), "unknown header keyword"));
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn finish_header(
    path: &Path,
    names: Option<Vec<String>>,
    sizes: Option<Vec<usize>>,
    types: Option<Vec<String>>,
    counts: Option<Vec<usize>>,
    width: Option<usize>,
    height: Option<usize>,
    points: Option<usize>,
    data: Data,
    body: usize,
) -> Result<Header> {
    let names = names.ok_or_else(|| parse_err(path, "FIELDS", "missing"))?;
    let sizes = sizes.ok_or_else(|| parse_err(path, "SIZE", "missing"))?;
    let types = types.ok_or_else(|| parse_err(path, "TYPE", "missing"))?;
    let counts = counts.unwrap_or_else(|| vec![1; names.len()]);
    for (k, len) in [
        ("SIZE", sizes.len()),
        ("TYPE", types.len()),
        ("COUNT", counts.len()),
    ] {
        if len != names.len() {
            return Err(parse_err(
                path,
                k,
                format!("{len} entries for {} FIELDS", names.len()),
            ));
        }
    }
    let width = width.ok_or_else(|| parse_err(path, "WIDTH", "missing"))?;
    let height = height.unwrap_or(1);
    let grid = width
        .checked_mul(height)
        .ok_or_else(|| parse_err(path, "WIDTH", "WIDTH x HEIGHT overflows"))?;
    let points = points.unwrap_or(grid);
    if points != grid {
        return Err(parse_err(
            path,
            "POINTS",
            format!("{points} points but WIDTH x HEIGHT = {width} x {height}"),
        ));
    }
    let mut fields = Vec::with_capacity(names.len());
    let mut offset = 0usize;
    for i in 0..names.len() {
        let scalar = scalar_of(&types[i], sizes[i]).ok_or_else(|| {
            parse_err(
                path,
                format!("TYPE/SIZE of field `{}`", names[i]),
                format!("unsupported type {} of size {}", types[i], sizes[i]),
            )
        })?;
        if counts[i] == 0 {
            return Err(parse_err(
                path,
                format!("COUNT of field `{}`", names[i]),
                "is 0",
            ));
        }
        fields.push(Field {
            name: names[i].clone(),
            scalar,
            count: counts[i],
            offset,
        });
        offset = counts[i]
            .checked_mul(sizes[i])
            .and_then(|b| b.checked_add(offset))
            .ok_or_else(|| parse_err(path, "SIZE", "record size overflows"))?;
    }
    for axis in ["x", "y", "z"] {
        if !fields.iter().any(|f| f.name == axis && f.count == 1) {
            return Err(parse_err(
                path,
                "FIELDS",
                format!("no scalar field `{axis}`"),
            ));
        }
    }
    Ok(Header {
        fields,
        width,
        height,
        points,
        data,
        body,
        stride: offset,
    })
}

/// Indices of the fields the reader uses.
struct Layout {
    xyz: [usize; 3],
    rgb: Option<usize>,
}

fn layout(h: &Header) -> Layout {
    let find = |n: &str| h.fields.iter().position(|f| f.name == n && f.count == 1);
    let rgb = find("rgb")
        .or_else(|| find("rgba"))
        .filter(|&i| h.fields[i].scalar.size() == 4);
    Layout {
        // `finish_header` checked that x, y and z exist.
        xyz: [
            find("x").unwrap_or(0),
            find("y").unwrap_or(0),
            find("z").unwrap_or(0),
        ],
        rgb,
    }
}

pub(crate) fn read_pcd_bytes(path: &Path, bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud> {
    let h = parse_header(path, bytes)?;
    let lay = layout(&h);
    let body = &bytes[h.body.min(bytes.len())..];
    let n = h.points;
    let (xyz, rgb) = match h.data {
        Data::Ascii => read_ascii(path, &h, &lay, body)?,
        Data::Binary => {
            let need = n
                .checked_mul(h.stride)
                .ok_or_else(|| parse_err(path, "POINTS", "data size overflows"))?;
            if body.len() < need {
                return Err(parse_err(
                    path,
                    "DATA",
                    format!(
                        "binary data has {} bytes, {n} points need {need}",
                        body.len()
                    ),
                ));
            }
            decode_records(&h, &lay, |f, i| {
                let o = i * h.stride + h.fields[f].offset;
                &body[o..o + h.fields[f].scalar.size()]
            })
        }
        Data::Compressed => {
            let raw = decompress_body(path, &h, body)?;
            // Field f of point i lives at (sum of earlier fields' column bytes) + i * field bytes.
            let col: Vec<usize> = h.fields.iter().map(|f| f.offset * n).collect();
            let fb: Vec<usize> = h.fields.iter().map(|f| f.scalar.size() * f.count).collect();
            decode_records(&h, &lay, |f, i| {
                let o = col[f] + i * fb[f];
                &raw[o..o + h.fields[f].scalar.size()]
            })
        }
    };
    let organized = if h.height > 1 {
        let w = u32::try_from(h.width).map_err(|_| parse_err(path, "WIDTH", "too large"))?;
        let hh = u32::try_from(h.height).map_err(|_| parse_err(path, "HEIGHT", "too large"))?;
        Some((w, hh))
    } else {
        None
    };
    Ok(assemble(xyz, rgb, organized, opts))
}

type Decoded = (Vec<[f64; 3]>, Option<Vec<[u8; 3]>>);

/// Decodes every point; `get(field, point)` returns the field's first value bytes.
fn decode_records<'a>(h: &Header, lay: &Layout, get: impl Fn(usize, usize) -> &'a [u8]) -> Decoded {
    let mut xyz = Vec::with_capacity(h.points);
    let mut rgb = lay.rgb.map(|_| Vec::with_capacity(h.points));
    for i in 0..h.points {
        let v = |f: usize| h.fields[f].scalar.decode(get(f, i), true);
        xyz.push([v(lay.xyz[0]), v(lay.xyz[1]), v(lay.xyz[2])]);
        if let (Some(f), Some(c)) = (lay.rgb, rgb.as_mut()) {
            let b = get(f, i);
            c.push(unpack_rgb(u32::from_le_bytes([b[0], b[1], b[2], b[3]])));
        }
    }
    (xyz, rgb)
}

fn decompress_body(path: &Path, h: &Header, body: &[u8]) -> Result<Vec<u8>> {
    if body.len() < 8 {
        return Err(parse_err(
            path,
            "DATA",
            "binary_compressed: missing the two size words",
        ));
    }
    let csize = u32::from_le_bytes([body[0], body[1], body[2], body[3]]) as usize;
    let usize_ = u32::from_le_bytes([body[4], body[5], body[6], body[7]]) as usize;
    let need = h
        .points
        .checked_mul(h.stride)
        .ok_or_else(|| parse_err(path, "POINTS", "data size overflows"))?;
    if usize_ != need {
        return Err(parse_err(
            path,
            "DATA",
            format!(
                "binary_compressed: uncompressed size {usize_}, {} points need {need}",
                h.points
            ),
        ));
    }
    if body.len() - 8 < csize {
        return Err(parse_err(
            path,
            "DATA",
            format!(
                "binary_compressed: {csize} compressed bytes declared, {} present",
                body.len() - 8
            ),
        ));
    }
    // An LZF reference of 2-3 bytes expands to at most 264: reject absurd ratios before allocating.
    if usize_ > csize.saturating_mul(132).saturating_add(64) {
        return Err(parse_err(
            path,
            "DATA",
            format!("binary_compressed: {csize} bytes cannot expand to {usize_}"),
        ));
    }
    lzf::decompress(&body[8..8 + csize], usize_)
        .map_err(|m| parse_err(path, "DATA", format!("binary_compressed: {m}")))
}

fn read_ascii(path: &Path, h: &Header, lay: &Layout, body: &[u8]) -> Result<Decoded> {
    let text =
        std::str::from_utf8(body).map_err(|_| parse_err(path, "DATA", "ascii data is not text"))?;
    let cap = h.points.min(body.len() / 2 + 1);
    let mut xyz = Vec::with_capacity(cap);
    let mut rgb = lay.rgb.map(|_| Vec::with_capacity(cap));
    // Token index of each field's first value.
    let mut first = Vec::with_capacity(h.fields.len());
    let mut ntok = 0;
    for f in &h.fields {
        first.push(ntok);
        ntok += f.count;
    }
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    for i in 0..h.points {
        let line = lines.next().ok_or_else(|| {
            parse_err(
                path,
                "DATA",
                format!("ascii data ends after {i} of {} points", h.points),
            )
        })?;
        let toks: Vec<&str> = line.split_whitespace().collect();
        if toks.len() != ntok {
            return Err(parse_err(
                path,
                format!("DATA point {i}"),
                format!("{} values, FIELDS/COUNT need {ntok}", toks.len()),
            ));
        }
        let val = |f: usize| -> Result<f64> {
            let t = toks[first[f]];
            h.fields[f].scalar.parse(t).ok_or_else(|| {
                parse_err(
                    path,
                    format!("DATA point {i} field `{}`", h.fields[f].name),
                    format!("`{t}` is not a {:?}", h.fields[f].scalar),
                )
            })
        };
        xyz.push([val(lay.xyz[0])?, val(lay.xyz[1])?, val(lay.xyz[2])?]);
        if let (Some(f), Some(c)) = (lay.rgb, rgb.as_mut()) {
            let t = toks[first[f]];
            // PCL writes packed colours as the integer value of their bits; accept a float too.
            let bits = t
                .parse::<u32>()
                .ok()
                .or_else(|| t.parse::<f32>().ok().map(f32::to_bits));
            let bits = bits.ok_or_else(|| {
                parse_err(
                    path,
                    format!("DATA point {i} field `{}`", h.fields[f].name),
                    format!("`{t}` is not a packed colour"),
                )
            })?;
            c.push(unpack_rgb(bits));
        }
    }
    Ok((xyz, rgb))
}
