//! The structured-light sensor model (Zivid-like), applied per pixel after the exact ray cast.
//!
//! For a pixel whose ray hits a surface at exact depth `z` (m, along the optical axis), with
//! unit shading normal `n`, unit direction to the camera `v` and unit direction to the
//! projector `l` (the projector sits at `camera_from_projector = (b, 0, 0)`, `b` =
//! `projector_baseline_m`):
//!
//! 1. **Projector shadow**: a secondary ray from the surface point (offset 1.5 voxels, or
//!    10 µm for analytic objects, along `n`) toward the projector; anything in between →
//!    missing.
//! 2. **Grazing incidence**: `n·v < c_min` or `n·l < c_min` → missing (`c_min` =
//!    `grazing_min_cos`).
//! 3. **Specular saturation** on wet tissue (base, trachea, tumor): with the mirror direction
//!    `r = 2(n·l)n − l`, when `r·v > cos(specular_cone_rad)` the point is missing with
//!    probability `specular_dropout_prob`.
//! 4. **Speckle** on wet tissue: missing with probability `speckle_dropout_prob`.
//! 5. **Depth noise**: `z' = z + σ(z)·ε`, `ε ~ N(0, 1)`, `σ(z) = σ₁·(z / 1 m)²`
//!    (`σ₁` = `depth_noise_std_at_1m_m`, the triangulation error growing with range squared).
//!    The point stays on its pixel's ray (`p' = p·z'/z`).
//! 6. **Misregistration** (optional): the depth image (and the point cloud) is shifted by an
//!    integer `(dx, dy)` drawn per capture uniformly in `[−m, m]²` (`m` =
//!    `misregistration_max_px`) relative to the colour and label images.
//!
//! Every random draw comes from a per-pixel stream seeded by `(capture seed, pixel index)`, so
//! results do not depend on the thread count. `noise = "none"` skips all of this: exact depth,
//! every hit is a point.

use carina_core::scene::{CameraConfig, CameraNoiseKind, CameraSensorConfig};

/// Sensor-model parameters (see the module docs for the formulas).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// `false`: exact depth, no dropouts.
    pub enabled: bool,
    /// `σ₁`, depth noise std at 1 m (m).
    pub depth_noise_std_at_1m_m: f64,
    /// Dropout and projector parameters.
    pub params: CameraSensorConfig,
}

impl SensorModel {
    /// Exact depth, no dropouts (the projector still lights the colour image).
    pub fn exact() -> Self {
        Self {
            enabled: false,
            depth_noise_std_at_1m_m: 0.0,
            params: CameraSensorConfig::default(),
        }
    }

    /// The model a scene's camera table describes.
    pub fn from_config(c: &CameraConfig) -> Self {
        Self {
            enabled: c.noise == CameraNoiseKind::StructuredLight,
            depth_noise_std_at_1m_m: c.depth_noise_std_at_1m_m,
            params: c.sensor,
        }
    }

    /// Depth noise standard deviation at depth `z_m` (m).
    pub fn depth_std_m(&self, z_m: f64) -> f64 {
        if self.enabled {
            self.depth_noise_std_at_1m_m * z_m * z_m
        } else {
            0.0
        }
    }

    /// Checks the parameters (`context` names the source).
    pub fn validate(&self, context: &str) -> crate::Result<()> {
        if !(self.depth_noise_std_at_1m_m.is_finite() && self.depth_noise_std_at_1m_m >= 0.0) {
            return Err(crate::CameraError::invalid(
                context,
                "camera.depth_noise_std_at_1m_m",
                "must be finite and ≥ 0",
            ));
        }
        self.params.validate(context)?;
        Ok(())
    }
}

/// What the sensor makes of a hit: a measured point, or why there is none (the model's steps
/// 1–4, in the order they are tested).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Outcome {
    Measured = 0,
    Shadow = 1,
    Grazing = 2,
    Specular = 3,
    Speckle = 4,
}

impl Outcome {
    /// Every outcome, in the order of their codes.
    pub(crate) const ALL: [Outcome; 5] = [
        Outcome::Measured,
        Outcome::Shadow,
        Outcome::Grazing,
        Outcome::Specular,
        Outcome::Speckle,
    ];
}
