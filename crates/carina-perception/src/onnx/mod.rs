//! ONNX Runtime implementation of [`Detector`] and [`Segmenter`]: one small per-pixel CNN
//! (`training/`) whose class-probability map serves both (see [`ClassMap`]).
//!
//! ONNX Runtime is loaded at run time from a shared library ([`find_onnxruntime`]); nothing is
//! downloaded. One process holds one ONNX Runtime environment, so every [`OnnxPerception`] of a
//! process must use the same library file.
//!
//! Before a model file reaches ONNX Runtime, [`model_file::check_model_file`] reads it within
//! bounds (size, protobuf lengths) and checks its interface and metadata in Rust.

mod crop;
pub mod model_file;
mod preprocess;
mod segmenter;

pub use crop::{CROP_CHANNELS, CropRect, CropSpec};
pub use model_file::{
    MAX_MODEL_BYTES, ModelFileInfo, SegmenterFileInfo, check_model_bytes, check_model_file,
    check_segmenter_bytes, check_segmenter_file,
};
pub use preprocess::{HeightNorm, features};
pub use segmenter::OnnxPromptSegmenter;

use crate::classmap::{ClassMap, class_id};
use crate::{Detector, PerceptionError, Result, Segmenter};
use carina_core::{Box2, DetectionClass, LabeledBox, Mask, RgbdFrame};
use ort::session::Session;
use ort::value::Tensor;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};

/// Environment variables consulted by [`find_onnxruntime`], in order.
pub const ORT_ENV_VARS: [&str; 2] = ["CARINA_ORT_DYLIB", "ORT_DYLIB_PATH"];

/// Locates `libonnxruntime.so`: the file named by `CARINA_ORT_DYLIB`, else by `ORT_DYLIB_PATH`
/// (a variable naming a missing file is an error, not skipped), else the project-local
/// `.venv/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so*` in `start_dir` or the
/// nearest ancestor that has one. The error names the command that installs it (`make venv`).
pub fn find_onnxruntime(start_dir: &Path) -> Result<PathBuf> {
    find_with_env(start_dir, |var| std::env::var_os(var))
}

fn find_with_env(
    start_dir: &Path,
    env: impl Fn(&str) -> Option<std::ffi::OsString>,
) -> Result<PathBuf> {
    for var in ORT_ENV_VARS {
        if let Some(v) = env(var).filter(|v| !v.is_empty()) {
            let path = PathBuf::from(v);
            return if path.is_file() {
                Ok(path)
            } else {
                Err(PerceptionError::OrtEnvPath { var, path })
            };
        }
    }
    let start = start_dir
        .canonicalize()
        .unwrap_or_else(|_| start_dir.to_path_buf());
    for dir in start.ancestors() {
        if let Some(found) = venv_onnxruntime(&dir.join(".venv")) {
            return Ok(found);
        }
    }
    Err(PerceptionError::OrtNotFound {
        searched: format!(
            "${}, ${}, {}/.venv/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so* and every parent directory's",
            ORT_ENV_VARS[0],
            ORT_ENV_VARS[1],
            start.display()
        ),
    })
}

/// `libonnxruntime.so*` (highest name) inside a virtualenv, if any.
fn venv_onnxruntime(venv: &Path) -> Option<PathBuf> {
    let mut found = Vec::new();
    for py in std::fs::read_dir(venv.join("lib")).ok()?.flatten() {
        if !py.file_name().to_string_lossy().starts_with("python3") {
            continue;
        }
        let capi = py.path().join("site-packages/onnxruntime/capi");
        let Ok(entries) = std::fs::read_dir(&capi) else {
            continue;
        };
        found.extend(
            entries
                .flatten()
                .filter(|e| {
                    e.file_name()
                        .to_string_lossy()
                        .starts_with("libonnxruntime.so")
                })
                .map(|e| e.path())
                .filter(|p| p.is_file()),
        );
    }
    found.sort();
    found.pop()
}

/// The process-wide ONNX Runtime environment and the library it came from.
static ENVIRONMENT: Mutex<Option<(PathBuf, ort::environment::Environment)>> = Mutex::new(None);

fn environment(ort_dylib: &Path) -> Result<ort::environment::Environment> {
    let mut guard = ENVIRONMENT.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((path, env)) = guard.as_ref() {
        return if path == ort_dylib {
            Ok(env.clone())
        } else {
            Err(PerceptionError::OrtLoad {
                path: ort_dylib.to_path_buf(),
                reason: format!(
                    "this process already loaded ONNX Runtime from {}",
                    path.display()
                ),
            })
        };
    }
    let load_err = |reason: String| PerceptionError::OrtLoad {
        path: ort_dylib.to_path_buf(),
        reason,
    };
    if !ort_dylib.is_file() {
        return Err(load_err(
            "no such file (install it with `make venv`)".into(),
        ));
    }
    let env = ort::init_from(ort_dylib)
        .map_err(|e| load_err(e.to_string()))?
        .with_name("carina-perception")
        .build()
        .map_err(|e| load_err(e.to_string()))?;
    *guard = Some((ort_dylib.to_path_buf(), env.clone()));
    Ok(env)
}

/// An error naming the command that regenerates a missing model file.
pub(crate) fn require_file(model_path: &Path, regenerate: &str) -> Result<()> {
    if model_path.is_file() {
        Ok(())
    } else {
        Err(model_file::model_err(
            model_path,
            "file",
            format!("no such file (regenerate with `{regenerate}`)"),
        ))
    }
}

/// A session on one intra-op and one inter-op thread (deterministic) for a model file whose
/// structure has been checked.
pub(crate) fn open_session(model_path: &Path, ort_dylib: &Path) -> Result<Session> {
    let model_err = |field: &str, reason: String| model_file::model_err(model_path, field, reason);
    let env = environment(ort_dylib)?;
    Session::builder(&env)
        .map_err(|e| model_err("session", e.to_string()))?
        .with_intra_threads(1)
        .map_err(|e| model_err("session", e.to_string()))?
        .with_inter_threads(1)
        .map_err(|e| model_err("session", e.to_string()))?
        .commit_from_file(model_path)
        .map_err(|e| model_err("file", e.to_string()))
}

/// The frame's intrinsics are valid and its buffers hold one value per pixel.
pub(crate) fn check_frame(frame: &RgbdFrame) -> Result<()> {
    frame.intrinsics.validate()?;
    let n = frame.intrinsics.pixel_count();
    for (what, len) in [
        ("RgbdFrame.color", frame.color.len()),
        ("RgbdFrame.depth_m", frame.depth_m.len()),
    ] {
        if len != n {
            return Err(carina_core::CoreError::SizeMismatch {
                what,
                expected: n,
                actual: len,
            }
            .into());
        }
    }
    Ok(())
}

/// The last frame seen, compared bit for bit, and its class map.
struct Cached {
    color: Vec<[u8; 3]>,
    depth_bits: Vec<u32>,
    intrinsics: carina_core::CameraIntrinsics,
    world_from_camera: carina_core::Pose,
    map: Arc<ClassMap>,
}

impl Cached {
    fn matches(&self, f: &RgbdFrame) -> bool {
        self.intrinsics == f.intrinsics
            && self.world_from_camera == f.world_from_camera
            && self.color == f.color
            && self.depth_bits.len() == f.depth_m.len()
            && self
                .depth_bits
                .iter()
                .zip(&f.depth_m)
                .all(|(a, b)| *a == b.to_bits())
    }
}

struct Inner {
    session: Session,
    last: Option<Cached>,
}

/// A per-pixel class model (input `input` `[1, 5, H, W]`, output `probs` `[1, 6, H, W]`, see
/// `training/export.py`) serving as both [`Detector`] and [`Segmenter`]. Inference runs on one
/// intra-op thread (deterministic) behind a mutex; the class map of the last frame is cached so
/// that `detect` followed by two `segment` calls on one frame runs the model once.
pub struct OnnxPerception {
    model_path: PathBuf,
    model_w: usize,
    model_h: usize,
    norm: HeightNorm,
    inner: Mutex<Inner>,
}

impl std::fmt::Debug for OnnxPerception {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxPerception")
            .field("model_path", &self.model_path)
            .field("model_w", &self.model_w)
            .field("model_h", &self.model_h)
            .field("norm", &self.norm)
            .finish_non_exhaustive()
    }
}

impl OnnxPerception {
    /// Loads `model_path` with the ONNX Runtime library `ort_dylib` (see [`find_onnxruntime`])
    /// and checks its interface and metadata.
    pub fn load(model_path: &Path, ort_dylib: &Path) -> Result<Self> {
        let model_err =
            |field: &str, reason: String| model_file::model_err(model_path, field, reason);
        require_file(model_path, "make models")?;
        // The file's structure, interface and metadata are checked before native code sees it.
        model_file::check_model_file(model_path)?;
        let session = open_session(model_path, ort_dylib)?;
        let (model_w, model_h) = check_interface(&session).map_err(|(f, r)| model_err(f, r))?;
        let meta = session
            .metadata()
            .map_err(|e| model_err("metadata", e.to_string()))?;
        let number = |key: &str| -> Result<f64> {
            let v = meta
                .custom(key)
                .ok_or_else(|| model_err(key, "missing metadata property".into()))?;
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| model_err(key, format!("not a finite number: {v:?}")))
        };
        let norm = HeightNorm {
            ref_m: number("carina.height_ref_m")?,
            scale_m: number("carina.height_scale_m")?,
            clip: number("carina.height_clip")?,
        };
        if !(norm.scale_m > 0.0 && norm.clip > 0.0) {
            return Err(model_err(
                "carina.height_scale_m",
                format!("must be > 0: {norm:?}"),
            ));
        }
        drop(meta);
        Ok(Self {
            model_path: model_path.to_path_buf(),
            model_w,
            model_h,
            norm,
            inner: Mutex::new(Inner {
                session,
                last: None,
            }),
        })
    }

    /// The model file.
    pub fn model_path(&self) -> &Path {
        &self.model_path
    }

    /// Model input resolution `(width, height)`; frames of any size are resized to it.
    pub fn input_size(&self) -> (usize, usize) {
        (self.model_w, self.model_h)
    }

    /// Runs the model (or reuses the last frame's result) and returns the class map at frame
    /// resolution.
    pub fn class_map(&self, frame: &RgbdFrame) -> Result<Arc<ClassMap>> {
        check_frame(frame)?;
        let mut inner = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(c) = inner.last.as_ref().filter(|c| c.matches(frame)) {
            return Ok(c.map.clone());
        }
        let infer_err = |reason: String| PerceptionError::Inference {
            path: self.model_path.clone(),
            reason,
        };
        let input = features(frame, self.model_w, self.model_h, self.norm);
        let tensor = Tensor::from_array(([1usize, 5, self.model_h, self.model_w], input))
            .map_err(|e| infer_err(e.to_string()))?;
        let outputs = inner
            .session
            .run(ort::inputs!["input" => tensor])
            .map_err(|e| infer_err(e.to_string()))?;
        let (shape, probs) = outputs["probs"]
            .try_extract_tensor::<f32>()
            .map_err(|e| infer_err(e.to_string()))?;
        let expected = [
            1,
            class_id::COUNT as i64,
            self.model_h as i64,
            self.model_w as i64,
        ];
        if **shape != expected {
            return Err(infer_err(format!(
                "output `probs` has shape {shape:?}, expected {expected:?}"
            )));
        }
        let k = &frame.intrinsics;
        let map = Arc::new(ClassMap::from_probs(
            probs,
            self.model_w,
            self.model_h,
            k.width_px,
            k.height_px,
        )?);
        drop(outputs);
        inner.last = Some(Cached {
            color: frame.color.clone(),
            depth_bits: frame.depth_m.iter().map(|d| d.to_bits()).collect(),
            intrinsics: frame.intrinsics,
            world_from_camera: frame.world_from_camera,
            map: map.clone(),
        });
        Ok(map)
    }
}

/// `(width, height)` of the model input, or the offending field and why.
fn check_interface(
    session: &Session,
) -> std::result::Result<(usize, usize), (&'static str, String)> {
    let [input] = session.inputs() else {
        return Err((
            "inputs",
            format!("expected one input, got {}", session.inputs().len()),
        ));
    };
    if input.name() != "input" {
        return Err((
            "inputs",
            format!("expected input `input`, got `{}`", input.name()),
        ));
    }
    let dims: Vec<i64> = input
        .dtype()
        .tensor_shape()
        .map(|s| s.to_vec())
        .unwrap_or_default();
    let (h, w) = match dims[..] {
        [1, 5, h, w] if h > 0 && w > 0 => (h as usize, w as usize),
        _ => {
            return Err((
                "input",
                format!("expected shape [1, 5, H, W] with fixed H, W, got {dims:?}"),
            ));
        }
    };
    if !session.outputs().iter().any(|o| o.name() == "probs") {
        return Err(("outputs", "no output named `probs`".into()));
    }
    Ok((w, h))
}

impl Detector for OnnxPerception {
    fn detect(&self, frame: &RgbdFrame) -> Result<Vec<LabeledBox>> {
        let map = self.class_map(frame)?;
        Ok([DetectionClass::Trachea, DetectionClass::Tumor]
            .into_iter()
            .filter_map(|c| map.detect(c))
            .collect())
    }

    fn gripper_box(&self, frame: &RgbdFrame) -> Result<Option<Box2>> {
        Ok(self
            .class_map(frame)?
            .detect_label(class_id::GRIPPER)
            .map(|(b, _)| b))
    }
}

impl Segmenter for OnnxPerception {
    fn segment(&self, frame: &RgbdFrame, prompt: &LabeledBox) -> Result<Mask> {
        self.class_map(frame)?.segment_in_box(prompt)
    }

    fn segment_gripper(&self, frame: &RgbdFrame, bbox: &Box2) -> Result<Option<Mask>> {
        Ok(Some(
            self.class_map(frame)?
                .label_in_box(class_id::GRIPPER, bbox)?,
        ))
    }
}

#[cfg(test)]
mod tests;
