//! The error type of `carina-perception`.

use carina_core::{CoreError, DetectionClass};
use std::path::PathBuf;

/// Errors raised by detection, segmentation, projection and the ONNX back end.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    /// The ONNX Runtime shared library was not found anywhere it is looked for.
    #[error(
        "ONNX Runtime shared library (libonnxruntime.so) not found; searched: {searched}. \
         Install it with `make venv` (pip installs onnxruntime into the project's .venv), \
         or point CARINA_ORT_DYLIB at an existing libonnxruntime.so"
    )]
    OrtNotFound {
        /// Everything that was tried, in order.
        searched: String,
    },
    /// An environment variable names a library file that does not exist.
    #[error("environment variable {var}={path}: no such file (unset it or run `make venv`)")]
    OrtEnvPath {
        /// The variable.
        var: &'static str,
        /// Its value.
        path: PathBuf,
    },
    /// The library was found but could not be loaded or initialised.
    #[error("{path}: cannot load ONNX Runtime: {reason}")]
    OrtLoad {
        /// The library file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// A model file is missing or does not have the expected interface.
    #[error("{path}: model `{field}`: {reason}")]
    Model {
        /// The model file.
        path: PathBuf,
        /// The offending element (input/output name or shape).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Running the model failed.
    #[error("{path}: inference failed: {reason}")]
    Inference {
        /// The model file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// `segment_frame` was given no box of a class it needs.
    #[error(
        "no {class:?} box among the {given} boxes given (segment_frame needs one trachea and one tumor box)"
    )]
    MissingClass {
        /// The class without a box.
        class: DetectionClass,
        /// How many boxes were given.
        given: usize,
    },
    /// Two images that must have the same size do not.
    #[error(
        "size mismatch: {what} is {actual_w} x {actual_h} px, expected {expected_w} x {expected_h} px"
    )]
    SizeMismatch {
        /// What was compared.
        what: &'static str,
        /// Expected width (px).
        expected_w: u32,
        /// Expected height (px).
        expected_h: u32,
        /// Actual width (px).
        actual_w: u32,
        /// Actual height (px).
        actual_h: u32,
    },
    /// A prompt box is not usable (non-finite or empty).
    #[error("prompt box field `{field}`: {reason}")]
    InvalidBox {
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// An error from `carina-core` (frame or mask construction).
    #[error(transparent)]
    Core(#[from] CoreError),
}

/// Result alias of `carina-perception`.
pub type Result<T> = std::result::Result<T, PerceptionError>;
