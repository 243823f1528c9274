//! Checks of an ONNX model file before it is handed to ONNX Runtime.
//!
//! A model file is outside data (copied between machines, possibly truncated or crafted) and
//! ONNX Runtime is native code, so the file is first read here: at most [`MAX_MODEL_BYTES`],
//! walked as protobuf (`ModelProto` → `graph` → `input`/`output` → tensor shape, and
//! `metadata_props`) with every length checked against the bytes present, no recursion beyond
//! the fixed depth of that schema, and the interface the project needs checked: one input
//! `input` of shape `[1, 5, H, W]` with fixed `H, W`, an output `probs`, and the metadata
//! `carina.height_ref_m`, `carina.height_scale_m` (> 0) and `carina.height_clip` (> 0) as finite
//! numbers. A box-prompted segmenter ([`check_segmenter_bytes`]) instead has one input `crop`
//! `[1, 6, S, S]`, outputs `mask_prob` and `iou`, and `carina.kind = prompt_segmenter`,
//! `carina.crop_size` (= S), `carina.crop_context`, `carina.min_box_px` and `carina.classes`
//! beside the height normalisation. Errors are [`PerceptionError::Model`] naming the file and the field
//! (`graph.input[0].type.tensor_type.shape`, `metadata_props[carina.height_clip]`).

use crate::{PerceptionError, Result};
use std::path::Path;

/// Largest model file accepted (bytes): 256 MiB (the shipped CNN is 28 KB).
pub const MAX_MODEL_BYTES: u64 = 256 << 20;
/// Most entries (inputs, outputs, dims, metadata) kept from one file.
const MAX_ENTRIES: usize = 4096;

/// What the file says about its interface.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFileInfo {
    /// `ir_version`.
    pub ir_version: u64,
    /// Input `(width, height)` in pixels.
    pub input_size: (usize, usize),
    /// `carina.height_ref_m`, `carina.height_scale_m`, `carina.height_clip`.
    pub height_norm: [f64; 3],
}

/// Reads `path` (within [`MAX_MODEL_BYTES`]) and checks it with [`check_model_bytes`].
pub fn check_model_file(path: &Path) -> Result<ModelFileInfo> {
    check_model_bytes(path, &read_bounded(path)?)
}

pub(crate) fn model_err(path: &Path, field: &str, reason: String) -> PerceptionError {
    PerceptionError::Model {
        path: path.to_path_buf(),
        field: field.to_string(),
        reason,
    }
}

/// One protobuf field: number and value.
enum Value<'a> {
    Varint(u64),
    Bytes(&'a [u8]),
    Fixed,
}

/// A bounds-checked reader of one protobuf message.
struct Msg<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Msg<'a> {
    fn new(b: &'a [u8]) -> Self {
        Self { b, pos: 0 }
    }

    fn varint(&mut self) -> std::result::Result<u64, String> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let &byte = self.b.get(self.pos).ok_or("truncated varint")?;
            self.pos += 1;
            v |= u64::from(byte & 0x7f) << shift;
            if byte & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err("varint longer than 10 bytes".into())
    }

    /// The next field, or `None` at the end of the message.
    fn next(&mut self) -> std::result::Result<Option<(u64, Value<'a>)>, String> {
        if self.pos >= self.b.len() {
            return Ok(None);
        }
        let key = self.varint()?;
        let (field, wire) = (key >> 3, key & 7);
        let value = match wire {
            0 => Value::Varint(self.varint()?),
            1 | 5 => {
                let n = if wire == 1 { 8 } else { 4 };
                if self.b.len() - self.pos < n {
                    return Err(format!("field {field}: truncated fixed-size value"));
                }
                self.pos += n;
                Value::Fixed
            }
            2 => {
                let len = self.varint()?;
                let left = (self.b.len() - self.pos) as u64;
                if len > left {
                    return Err(format!(
                        "field {field}: length {len} but only {left} bytes left"
                    ));
                }
                let s = &self.b[self.pos..self.pos + len as usize];
                self.pos += len as usize;
                Value::Bytes(s)
            }
            w => return Err(format!("field {field}: unsupported wire type {w}")),
        };
        Ok(Some((field, value)))
    }
}

type R<T> = std::result::Result<T, (String, String)>;

fn at<T>(field: &str, r: std::result::Result<T, String>) -> R<T> {
    r.map_err(|m| (field.to_string(), m))
}

fn text(field: &str, b: &[u8]) -> R<String> {
    std::str::from_utf8(b)
        .map(str::to_owned)
        .map_err(|_| (field.to_string(), "not UTF-8".to_string()))
}

/// `ValueInfoProto`: name and, for tensors, the dims (`None` = symbolic or unknown).
fn value_info(field: &str, b: &[u8]) -> R<(String, Vec<Option<i64>>)> {
    let (mut name, mut dims) = (String::new(), Vec::new());
    let mut m = Msg::new(b);
    while let Some((f, v)) = at(field, m.next())? {
        match (f, v) {
            (1, Value::Bytes(s)) => name = text(&format!("{field}.name"), s)?,
            (2, Value::Bytes(t)) => dims = tensor_dims(&format!("{field}.type"), t)?,
            _ => {}
        }
    }
    Ok((name, dims))
}

/// `TypeProto` → `tensor_type` → `shape` → `dim[]`.
fn tensor_dims(field: &str, b: &[u8]) -> R<Vec<Option<i64>>> {
    let mut dims = Vec::new();
    let mut ty = Msg::new(b);
    while let Some((f, v)) = at(field, ty.next())? {
        let (1, Value::Bytes(tensor)) = (f, v) else {
            continue;
        };
        let tf = format!("{field}.tensor_type");
        let mut t = Msg::new(tensor);
        while let Some((f, v)) = at(&tf, t.next())? {
            let (2, Value::Bytes(shape)) = (f, v) else {
                continue;
            };
            let sf = format!("{tf}.shape");
            let mut s = Msg::new(shape);
            while let Some((f, v)) = at(&sf, s.next())? {
                let (1, Value::Bytes(dim)) = (f, v) else {
                    continue;
                };
                if dims.len() >= MAX_ENTRIES {
                    return Err((sf, format!("more than {MAX_ENTRIES} dims")));
                }
                let mut value = None;
                let mut d = Msg::new(dim);
                while let Some((f, v)) = at(&sf, d.next())? {
                    if let (1, Value::Varint(x)) = (f, v) {
                        value = Some(x as i64);
                    }
                }
                dims.push(value);
            }
        }
    }
    Ok(dims)
}

struct Parsed {
    ir_version: Option<u64>,
    inputs: Vec<(String, Vec<Option<i64>>)>,
    outputs: Vec<(String, Vec<Option<i64>>)>,
    metadata: Vec<(String, String)>,
}

fn parse(b: &[u8]) -> R<Parsed> {
    let mut p = Parsed {
        ir_version: None,
        inputs: Vec::new(),
        outputs: Vec::new(),
        metadata: Vec::new(),
    };
    let mut graph_seen = false;
    let mut m = Msg::new(b);
    while let Some((f, v)) = at("<protobuf>", m.next())? {
        match (f, v) {
            (1, Value::Varint(x)) => p.ir_version = Some(x),
            (7, Value::Bytes(g)) => {
                graph_seen = true;
                let mut gm = Msg::new(g);
                while let Some((f, v)) = at("graph", gm.next())? {
                    match (f, v) {
                        (11, Value::Bytes(vi)) => {
                            let field = format!("graph.input[{}]", p.inputs.len());
                            if p.inputs.len() >= MAX_ENTRIES {
                                return Err((field, "too many inputs".into()));
                            }
                            p.inputs.push(value_info(&field, vi)?);
                        }
                        (12, Value::Bytes(vi)) => {
                            let field = format!("graph.output[{}]", p.outputs.len());
                            if p.outputs.len() >= MAX_ENTRIES {
                                return Err((field, "too many outputs".into()));
                            }
                            p.outputs.push(value_info(&field, vi)?);
                        }
                        _ => {}
                    }
                }
            }
            (14, Value::Bytes(e)) => {
                let field = format!("metadata_props[{}]", p.metadata.len());
                if p.metadata.len() >= MAX_ENTRIES {
                    return Err((field, "too many entries".into()));
                }
                let (mut k, mut val) = (String::new(), String::new());
                let mut em = Msg::new(e);
                while let Some((f, v)) = at(&field, em.next())? {
                    match (f, v) {
                        (1, Value::Bytes(s)) => k = text(&format!("{field}.key"), s)?,
                        (2, Value::Bytes(s)) => val = text(&format!("{field}.value"), s)?,
                        _ => {}
                    }
                }
                p.metadata.push((k, val));
            }
            _ => {}
        }
    }
    if !graph_seen {
        return Err(("graph".into(), "missing (not an ONNX model?)".into()));
    }
    Ok(p)
}

/// Checks the bytes of a model file (`path` is used in errors only); see the module docs.
pub fn check_model_bytes(path: &Path, bytes: &[u8]) -> Result<ModelFileInfo> {
    let err = |field: &str, reason: String| model_err(path, field, reason);
    let (p, ir_version) = parse_bounded(path, bytes)?;
    let dims = single_input(path, &p, "input")?;
    let input_size = match dims[..] {
        [Some(1), Some(5), Some(h), Some(w)] if h > 0 && w > 0 => (w as usize, h as usize),
        _ => {
            return Err(err(
                "graph.input[0].type.tensor_type.shape",
                format!("expected [1, 5, H, W] with fixed H, W > 0, got {dims:?}"),
            ));
        }
    };
    require_output(path, &p, "probs")?;
    Ok(ModelFileInfo {
        ir_version,
        input_size,
        height_norm: height_norm(path, &p)?,
    })
}

/// What a box-prompted segmenter's file says about its interface.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmenterFileInfo {
    /// `ir_version`.
    pub ir_version: u64,
    /// Side of the square crop input (`crop` `[1, 6, S, S]`), equal to `carina.crop_size`.
    pub crop_size: usize,
    /// `carina.crop_context`: crop side over box side.
    pub crop_context: f64,
    /// `carina.min_box_px`: least box side used to size the crop.
    pub min_box_px: f64,
    /// `carina.classes`: the prompt classes, in output-channel order.
    pub classes: Vec<String>,
    /// `carina.height_ref_m`, `carina.height_scale_m`, `carina.height_clip`.
    pub height_norm: [f64; 3],
}

/// Reads `path` (within [`MAX_MODEL_BYTES`]) and checks it with [`check_segmenter_bytes`].
pub fn check_segmenter_file(path: &Path) -> Result<SegmenterFileInfo> {
    check_segmenter_bytes(path, &read_bounded(path)?)
}

/// Checks a box-prompted segmenter (`training/segmenter.py`): input `crop` `[1, 6, S, S]`,
/// outputs `mask_prob` and `iou`, `carina.kind = prompt_segmenter` and its crop metadata.
pub fn check_segmenter_bytes(path: &Path, bytes: &[u8]) -> Result<SegmenterFileInfo> {
    let err = |field: &str, reason: String| model_err(path, field, reason);
    let (p, ir_version) = parse_bounded(path, bytes)?;
    match metadata(path, &p, "carina.kind")? {
        "prompt_segmenter" => {}
        other => {
            return Err(err(
                "metadata_props[carina.kind]",
                format!("expected `prompt_segmenter`, got `{other}`"),
            ));
        }
    }
    let dims = single_input(path, &p, "crop")?;
    let crop_size = match dims[..] {
        [Some(1), Some(6), Some(h), Some(w)] if h > 1 && h == w => w as usize,
        _ => {
            return Err(err(
                "graph.input[0].type.tensor_type.shape",
                format!("expected [1, 6, S, S] with a fixed S > 1, got {dims:?}"),
            ));
        }
    };
    let declared = number(path, &p, "carina.crop_size")?;
    if declared != crop_size as f64 {
        return Err(err(
            "metadata_props[carina.crop_size]",
            format!("{declared} disagrees with the input's {crop_size} px"),
        ));
    }
    let crop_context = positive(path, &p, "carina.crop_context")?;
    let min_box_px = positive(path, &p, "carina.min_box_px")?;
    let classes: Vec<String> = metadata(path, &p, "carina.classes")?
        .split(',')
        .map(|c| c.trim().to_string())
        .collect();
    if classes.iter().any(String::is_empty) {
        return Err(err(
            "metadata_props[carina.classes]",
            format!("an empty class name in {classes:?}"),
        ));
    }
    let k = classes.len() as i64;
    let s = crop_size as i64;
    for (name, want) in [
        ("mask_prob", vec![Some(1), Some(k), Some(s), Some(s)]),
        ("iou", vec![Some(1), Some(k)]),
    ] {
        let (i, (_, dims)) = p
            .outputs
            .iter()
            .enumerate()
            .find(|(_, (o, _))| o == name)
            .ok_or_else(|| err("graph.output", format!("no output named `{name}`")))?;
        if *dims != want {
            return Err(err(
                &format!("graph.output[{i}].type.tensor_type.shape"),
                format!(
                    "`{name}` has shape {dims:?}, expected {want:?} for the {k} classes of carina.classes"
                ),
            ));
        }
    }
    Ok(SegmenterFileInfo {
        ir_version,
        crop_size,
        crop_context,
        min_box_px,
        classes,
        height_norm: height_norm(path, &p)?,
    })
}

/// The file's bytes, at most [`MAX_MODEL_BYTES`] + 1 of them.
fn read_bounded(path: &Path) -> Result<Vec<u8>> {
    use std::io::Read;
    let err = |reason: String| model_err(path, "file", reason);
    let file = std::fs::File::open(path).map_err(|e| err(format!("cannot read: {e}")))?;
    let mut bytes = Vec::new();
    file.take(MAX_MODEL_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| err(format!("cannot read: {e}")))?;
    Ok(bytes)
}

/// Size limits, the protobuf structure and `ir_version`.
fn parse_bounded(path: &Path, bytes: &[u8]) -> Result<(Parsed, u64)> {
    let err = |field: &str, reason: String| model_err(path, field, reason);
    if bytes.len() as u64 > MAX_MODEL_BYTES {
        return Err(err(
            "file",
            format!("larger than {MAX_MODEL_BYTES} bytes (limit MAX_MODEL_BYTES)"),
        ));
    }
    if bytes.is_empty() {
        return Err(err("file", "empty".into()));
    }
    let p = parse(bytes).map_err(|(f, m)| err(&f, m))?;
    let ir_version = p
        .ir_version
        .ok_or_else(|| err("ir_version", "missing".into()))?;
    Ok((p, ir_version))
}

/// The dims of the graph's one input, which must be called `name`.
fn single_input<'p>(path: &Path, p: &'p Parsed, name: &str) -> Result<&'p [Option<i64>]> {
    let [(found, dims)] = &p.inputs[..] else {
        return Err(model_err(
            path,
            "graph.input",
            format!("expected one input, got {}", p.inputs.len()),
        ));
    };
    if found != name {
        return Err(model_err(
            path,
            "graph.input[0].name",
            format!("expected `{name}`, got `{found}`"),
        ));
    }
    Ok(dims)
}

fn require_output(path: &Path, p: &Parsed, name: &str) -> Result<()> {
    if p.outputs.iter().any(|(o, _)| o == name) {
        Ok(())
    } else {
        Err(model_err(
            path,
            "graph.output",
            format!("no output named `{name}`"),
        ))
    }
}

fn metadata<'p>(path: &Path, p: &'p Parsed, key: &str) -> Result<&'p str> {
    p.metadata
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .ok_or_else(|| {
            model_err(
                path,
                &format!("metadata_props[{key}]"),
                "missing metadata property".into(),
            )
        })
}

fn number(path: &Path, p: &Parsed, key: &str) -> Result<f64> {
    let v = metadata(path, p, key)?;
    v.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| {
            model_err(
                path,
                &format!("metadata_props[{key}]"),
                format!("not a finite number: {v:?}"),
            )
        })
}

fn positive(path: &Path, p: &Parsed, key: &str) -> Result<f64> {
    let v = number(path, p, key)?;
    if v <= 0.0 {
        return Err(model_err(
            path,
            &format!("metadata_props[{key}]"),
            format!("must be > 0, got {v}"),
        ));
    }
    Ok(v)
}

fn height_norm(path: &Path, p: &Parsed) -> Result<[f64; 3]> {
    Ok([
        number(path, p, "carina.height_ref_m")?,
        positive(path, p, "carina.height_scale_m")?,
        positive(path, p, "carina.height_clip")?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> (std::path::PathBuf, Vec<u8>) {
        let p = carina_core::fixtures::workspace_root().join("models/carina_seg_cnn.onnx");
        let b = std::fs::read(&p).unwrap();
        (p, b)
    }

    #[test]
    fn the_shipped_model_passes_and_truncations_are_named() {
        let (p, b) = shipped();
        let info = check_model_bytes(&p, &b).unwrap();
        assert!(
            info.input_size.0 > 0 && info.height_norm[1] > 0.0,
            "{info:?}"
        );
        for cut in [1, 7, b.len() / 3, b.len() - 1] {
            let e = check_model_bytes(&p, &b[..cut]).unwrap_err().to_string();
            assert!(e.contains("carina_seg_cnn.onnx"), "{e}");
        }
        let e = check_model_bytes(&p, b"not a model at all").unwrap_err();
        assert!(matches!(e, PerceptionError::Model { .. }), "{e}");
    }
}
