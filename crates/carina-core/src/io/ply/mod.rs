//! PLY files: `format ascii 1.0`, `binary_little_endian 1.0` (and, for reading,
//! `binary_big_endian 1.0`).
//!
//! The `vertex` element's `x y z` (any numeric type) are the points; `red green blue` (uchar,
//! or float in [0, 1]) are the colours; every other property, list properties and every other
//! element (faces, …) are skipped.
//!
//! **Organized (ordered) clouds**, as Zivid and PCL export them: the grid size is taken from a
//! header line `obj_info` or `comment` that carries `num_cols W` / `num_rows H` (PCL's writer)
//! or `width W` / `height H` (also written `width: W` or `width=W`). When both are found and
//! `W × H` equals the vertex count, vertices are row-major pixels with NaN where no point was
//! measured; a grid that does not match the vertex count is an error. Without a grid the cloud
//! is unorganized and non-finite vertices are dropped.

pub(crate) mod write;

pub use write::{PlyFormat, write_ply, write_ply_with};

use super::{ReadOptions, Scalar, assemble, parse_err};
use crate::{PointCloud, Result};
use std::path::Path;

#[derive(Debug, Clone)]
enum Prop {
    Scalar { name: String, ty: Scalar },
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Enc {
    Ascii,
    Little,
    Big,
}

fn ply_type(t: &str) -> Option<Scalar> {
    Some(match t {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

/// Looks for `num_cols`/`width` and `num_rows`/`height` values in a comment or obj_info line.
fn grid_hint(text: &str, w: &mut Option<usize>, h: &mut Option<usize>) {
    let norm: String = text
        .chars()
        .map(|c| if c == ':' || c == '=' { ' ' } else { c })
        .collect();
    let toks: Vec<&str> = norm.split_whitespace().collect();
    for pair in toks.windows(2) {
        let key = pair[0].to_ascii_lowercase();
        if let Ok(v) = pair[1].parse::<usize>() {
            match key.as_str() {
                "num_cols" | "width" => *w = Some(v),
                "num_rows" | "height" => *h = Some(v),
                _ => {}
            }
        }
    }
}

struct Header {
    enc: Enc,
    elements: Vec<Element>,
    grid: (Option<usize>, Option<usize>),
    body: usize,
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header> {
    let mut pos = 0;
    let mut lineno = 0;
    let mut enc = None;
    let mut elements: Vec<Element> = Vec::new();
    let (mut gw, mut gh) = (None, None);
    loop {
        let rest = &bytes[pos.min(bytes.len())..];
        let Some(nl) = rest.iter().position(|&b| b == b'\n') else {
            return Err(parse_err(path, "header", "file ends before `end_header`"));
        };
        lineno += 1;
        let raw = &rest[..nl];
        pos += nl + 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| parse_err(path, format!("header line {lineno}"), "not ASCII text"))?
            .trim();
        let at = |k: &str| format!("header line {lineno} ({k})");
        if lineno == 1 {
            if line != "ply" {
                return Err(parse_err(
                    path,
                    at("magic"),
                    "file does not start with `ply`",
                ));
            }
            continue;
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks.first().copied() {
            None => {}
            Some("format") => {
                enc = Some(match toks.get(1).copied() {
                    Some("ascii") => Enc::Ascii,
                    Some("binary_little_endian") => Enc::Little,
                    Some("binary_big_endian") => Enc::Big,
                    other => {
                        return Err(parse_err(
                            path,
                            at("format"),
                            format!("unknown format {other:?}"),
                        ));
                    }
                })
            }
            Some("comment") | Some("obj_info") => grid_hint(line, &mut gw, &mut gh),
            Some("element") => {
                let (Some(name), Some(count)) = (
                    toks.get(1),
                    toks.get(2).and_then(|c| c.parse::<usize>().ok()),
                ) else {
                    return Err(parse_err(
                        path,
                        at("element"),
                        "expected `element <name> <count>`",
                    ));
                };
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(parse_err(
                        path,
                        at("property"),
                        "property before any element",
                    ));
                };
                let prop = match toks.as_slice() {
                    [_, "list", c, i, _name] => match (ply_type(c), ply_type(i)) {
                        (Some(count), Some(item))
                            if !matches!(count, Scalar::F32 | Scalar::F64) =>
                        {
                            Prop::List { count, item }
                        }
                        _ => return Err(parse_err(path, at("property"), "bad list types")),
                    },
                    [_, t, name] => Prop::Scalar {
                        name: name.to_string(),
                        ty: ply_type(t).ok_or_else(|| {
                            parse_err(path, at("property"), format!("unknown type `{t}`"))
                        })?,
                    },
                    _ => {
                        return Err(parse_err(
                            path,
                            at("property"),
                            "expected `property <type> <name>`",
                        ));
                    }
                };
                el.props.push(prop);
            }
            Some("end_header") => {
                let enc = enc.ok_or_else(|| parse_err(path, "format", "missing format line"))?;
                return Ok(Header {
                    enc,
                    elements,
                    grid: (gw, gh),
                    body: pos,
                });
            }
            Some(other) => return Err(parse_err(path, at(other), "unknown header keyword")),
        }
    }
}

/// Bounds-checked reader over the binary body.
struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    little: bool,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.b.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }
    fn value(&mut self, ty: Scalar) -> Option<f64> {
        let little = self.little;
        self.take(ty.size()).map(|s| ty.decode(s, little))
    }
}

struct VertexLayout {
    xyz: [usize; 3],
    rgb: Option<[usize; 3]>,
    /// Colours stored as floats in [0, 1].
    rgb_float: bool,
}

fn vertex_layout(path: &Path, el: &Element) -> Result<VertexLayout> {
    let find = |n: &str| {
        el.props
            .iter()
            .position(|p| matches!(p, Prop::Scalar { name, .. } if name == n))
    };
    let mut xyz = [0; 3];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        xyz[k] = find(axis)
            .ok_or_else(|| parse_err(path, "element vertex", format!("no property `{axis}`")))?;
    }
    let rgb = match (find("red"), find("green"), find("blue")) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => None,
    };
    let rgb_float = rgb.is_some_and(|r| {
        matches!(
            &el.props[r[0]],
            Prop::Scalar {
                ty: Scalar::F32 | Scalar::F64,
                ..
            }
        )
    });
    Ok(VertexLayout {
        xyz,
        rgb,
        rgb_float,
    })
}

fn to_u8(v: f64, float: bool) -> u8 {
    let v = if float { v * 255.0 } else { v };
    v.round().clamp(0.0, 255.0) as u8
}

pub(crate) fn read_ply_bytes(path: &Path, bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud> {
    let h = parse_header(path, bytes)?;
    let vi = h
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| parse_err(path, "element vertex", "missing"))?;
    let vert = &h.elements[vi];
    let lay = vertex_layout(path, vert)?;
    let n = vert.count;
    let organized = match h.grid {
        (Some(w), Some(hh)) => {
            if w.checked_mul(hh) != Some(n) {
                return Err(parse_err(
                    path,
                    "obj_info num_cols/num_rows",
                    format!("grid {w} x {hh} does not match {n} vertices"),
                ));
            }
            let w32 =
                u32::try_from(w).map_err(|_| parse_err(path, "obj_info num_cols", "too large"))?;
            let h32 =
                u32::try_from(hh).map_err(|_| parse_err(path, "obj_info num_rows", "too large"))?;
            (hh > 1).then_some((w32, h32))
        }
        _ => None,
    };
    let body = &bytes[h.body.min(bytes.len())..];
    let cap = n.min(body.len() / 3 + 1);
    let mut xyz = Vec::with_capacity(cap);
    let mut rgb = lay.rgb.map(|_| Vec::with_capacity(cap));
    let mut vals = Vec::new();
    match h.enc {
        Enc::Ascii => {
            let text = std::str::from_utf8(body)
                .map_err(|_| parse_err(path, "data", "ascii data is not text"))?;
            let mut lines = text.lines().filter(|l| !l.trim().is_empty());
            for (ei, el) in h.elements.iter().enumerate().take(vi + 1) {
                for i in 0..el.count {
                    let at = || format!("element {} {i}", el.name);
                    let line = lines
                        .next()
                        .ok_or_else(|| parse_err(path, at(), "data ends early"))?;
                    if ei < vi {
                        continue;
                    }
                    let toks: Vec<&str> = line.split_whitespace().collect();
                    vals.clear();
                    let mut t = 0;
                    for p in &el.props {
                        match p {
                            Prop::Scalar { ty, name } => {
                                let tok = toks.get(t).ok_or_else(|| {
                                    parse_err(path, at(), format!("missing `{name}`"))
                                })?;
                                let v = ty.parse(tok).ok_or_else(|| {
                                    parse_err(
                                        path,
                                        at(),
                                        format!("`{tok}` is not a valid `{name}`"),
                                    )
                                })?;
                                vals.push(v);
                                t += 1;
                            }
                            Prop::List { .. } => {
                                let c = toks
                                    .get(t)
                                    .and_then(|c| c.parse::<usize>().ok())
                                    .ok_or_else(|| parse_err(path, at(), "bad list count"))?;
                                t += 1 + c;
                                vals.push(0.0);
                            }
                        }
                    }
                    if t != toks.len() {
                        return Err(parse_err(
                            path,
                            at(),
                            format!("{} values, properties need {t}", toks.len()),
                        ));
                    }
                    push_vertex(&vals, &lay, &mut xyz, &mut rgb);
                }
            }
        }
        Enc::Little | Enc::Big => {
            let mut cur = Cursor {
                b: body,
                pos: 0,
                little: h.enc == Enc::Little,
            };
            for (ei, el) in h.elements.iter().enumerate().take(vi + 1) {
                let fixed: Option<usize> = el.props.iter().try_fold(0usize, |acc, p| match p {
                    Prop::Scalar { ty, .. } => Some(acc + ty.size()),
                    Prop::List { .. } => None,
                });
                if let Some(stride) = fixed {
                    let need = stride.checked_mul(el.count);
                    if need.is_none_or(|need| need > body.len() - cur.pos) {
                        return Err(parse_err(
                            path,
                            format!("element {}", el.name),
                            format!("binary data too short for {} entries", el.count),
                        ));
                    }
                    if ei < vi {
                        cur.pos += stride * el.count;
                        continue;
                    }
                }
                for i in 0..el.count {
                    vals.clear();
                    for p in &el.props {
                        let short = || {
                            parse_err(
                                path,
                                format!("element {} {i}", el.name),
                                "binary data ends early",
                            )
                        };
                        match p {
                            Prop::Scalar { ty, .. } => vals.push(cur.value(*ty).ok_or_else(short)?),
                            Prop::List { count, item } => {
                                let c = cur.value(*count).ok_or_else(short)?;
                                if !(c >= 0.0) {
                                    return Err(parse_err(
                                        path,
                                        format!("element {} {i}", el.name),
                                        "negative list count",
                                    ));
                                }
                                cur.take((c as usize).saturating_mul(item.size()))
                                    .ok_or_else(short)?;
                                vals.push(0.0);
                            }
                        }
                    }
                    if ei == vi {
                        push_vertex(&vals, &lay, &mut xyz, &mut rgb);
                    }
                }
            }
        }
    }
    Ok(assemble(xyz, rgb, organized, opts))
}

fn push_vertex(
    vals: &[f64],
    lay: &VertexLayout,
    xyz: &mut Vec<[f64; 3]>,
    rgb: &mut Option<Vec<[u8; 3]>>,
) {
    xyz.push([vals[lay.xyz[0]], vals[lay.xyz[1]], vals[lay.xyz[2]]]);
    if let (Some(c), Some(r)) = (rgb.as_mut(), lay.rgb) {
        c.push([
            to_u8(vals[r[0]], lay.rgb_float),
            to_u8(vals[r[1]], lay.rgb_float),
            to_u8(vals[r[2]], lay.rgb_float),
        ]);
    }
}
