//! Detections: a class and a scored box in the image.

use crate::Box2;
use serde::{Deserialize, Serialize};

/// Detection classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DetectionClass {
    /// The trachea.
    Trachea,
    /// The tumor.
    Tumor,
}

/// A box with its class and detector score.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabeledBox {
    /// Class.
    pub class: DetectionClass,
    /// Box in pixels.
    pub bbox: Box2,
    /// Detector score in [0, 1] (1 for a box the supervisor drew).
    pub score: f64,
}
