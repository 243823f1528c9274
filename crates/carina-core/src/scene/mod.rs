//! Scene files: one TOML file describes a cell and its tissue model.
//!
//! Every table rejects unknown fields. [`Scene::load`] reports parse errors with the file and
//! the dotted field path (`tissue.tumor.diameter_m`), then [`Scene::validate`] checks ranges.
//! Relative paths inside a scene (URDF files) are resolved against the scene file's folder.
//!
//! **Bounds.** A scene file is read up to [`MAX_SCENE_BYTES`] (a shipped scene is ~2 KB); the
//! TOML parser is fed only that much. Errors name the file and the field, never panic.

mod cell;
mod procedure;
mod tissue;

pub use cell::{
    ArmConfig, CameraConfig, CameraNoiseKind, CameraResolution, CameraSensorConfig, JointModel,
    PoseConfig, RobotsConfig, SimConfig,
};
pub use procedure::{
    CauteryConfig, InjectedErrors, PlannerConfig, PoseError, SupervisorConfig, SupervisorPolicy,
    ToolCheckMode,
};
pub use tissue::{
    BaseBlockConfig, DEFAULT_TENSILE_STRENGTH_PA, TissueConfig, TracheaConfig, TumorConfig,
};

use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest scene file accepted (bytes).
pub const MAX_SCENE_BYTES: u64 = 1 << 20;

/// A cell + tissue-model description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name (used for run folders).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Master seed: every random choice of a trial derives from it.
    pub seed: u64,
    /// Robots and their base poses.
    pub robots: RobotsConfig,
    /// The RGBD camera on the UR5.
    #[serde(default)]
    pub camera: CameraConfig,
    /// The ex-vivo tissue model.
    pub tissue: TissueConfig,
    /// The electrocautery.
    #[serde(default)]
    pub cautery: CauteryConfig,
    /// Cut-path planning.
    #[serde(default)]
    pub planner: PlannerConfig,
    /// Supervisor policy and thresholds.
    #[serde(default)]
    pub supervisor: SupervisorConfig,
    /// Injected errors (all off by default).
    #[serde(default)]
    pub errors: InjectedErrors,
    /// Physics settings.
    #[serde(default)]
    pub sim: SimConfig,
    /// The folder the scene was loaded from (relative paths resolve against it).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The file the scene was loaded from.
    #[serde(skip)]
    pub source: PathBuf,
}

impl Scene {
    /// Reads, parses and validates a scene file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let bytes = crate::io::read_bytes_limited(path, MAX_SCENE_BYTES)?;
        let text = String::from_utf8(bytes).map_err(|e| CoreError::Parse {
            path: path.to_path_buf(),
            field: "<toml syntax>".into(),
            message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        })?;
        let mut scene = Self::parse_str(&text, path)?;
        scene.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        scene.source = path.to_path_buf();
        scene.validate()?;
        Ok(scene)
    }

    /// Parses scene TOML (without validation); `path` is used only in error messages.
    pub fn parse_str(text: &str, path: &Path) -> Result<Scene> {
        let deserializer = toml::Deserializer::parse(text).map_err(|e| CoreError::Parse {
            path: path.to_path_buf(),
            field: "<toml syntax>".into(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let field = e.path().to_string();
            CoreError::Parse {
                path: path.to_path_buf(),
                field: if field == "." { "<root>".into() } else { field },
                message: e.into_inner().message().trim().to_string(),
            }
        })
    }

    /// Checks value ranges; the error names the file and the field.
    pub fn validate(&self) -> Result<()> {
        let ctx = self.source.display().to_string();
        if self.name.trim().is_empty() {
            return Err(CoreError::invalid(&ctx, "name", "must not be empty"));
        }
        self.robots.validate(&ctx)?;
        self.camera.validate(&ctx)?;
        self.tissue.validate(&ctx)?;
        self.cautery.validate(&ctx)?;
        self.planner.validate(&ctx)?;
        self.supervisor.validate(&ctx)?;
        self.errors.validate(&ctx)?;
        self.sim.validate(&ctx)
    }

    /// Resolves a path written in the scene against the scene's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        }
    }

    /// A one-line human summary.
    pub fn summary(&self) -> String {
        let t = &self.tissue;
        format!(
            "{}: seed {}, base {:.0}x{:.0} mm, trachea r {:.1} mm wall {:.1} mm, tumor {:.1} mm x {:.1} mm ({} lobes), voxel {:.2} mm, {} cuts at +{:.1} mm, {:.0} W @ {:.1} mm/s",
            self.name,
            self.seed,
            t.base.length_m * 1e3,
            t.base.width_m * 1e3,
            t.trachea.inner_radius_m * 1e3,
            t.trachea.wall_thickness_m * 1e3,
            t.tumor.diameter_m * 1e3,
            t.tumor.height_m * 1e3,
            t.tumor.lobes,
            t.voxel_size_m * 1e3,
            self.planner.cuts,
            self.planner.offset_m * 1e3,
            self.cautery.power_w,
            self.cautery.speed_m_per_s * 1e3,
        )
    }
}

/// Fails unless `v` is finite and strictly positive.
pub(crate) fn positive(ctx: &str, field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(CoreError::invalid(
            ctx,
            field,
            format!("must be a finite value > 0, got {v}"),
        ))
    }
}

/// Fails unless `v` is finite and ≥ 0.
pub(crate) fn non_negative(ctx: &str, field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(CoreError::invalid(
            ctx,
            field,
            format!("must be a finite value ≥ 0, got {v}"),
        ))
    }
}

/// Fails when `v` is over `max`, saying the bound as `max_text` (with its unit).
pub(crate) fn at_most<T: PartialOrd>(
    ctx: &str,
    field: &str,
    v: T,
    max: T,
    max_text: &str,
) -> Result<()> {
    if v > max {
        Err(CoreError::invalid(
            ctx,
            field,
            format!("must be ≤ {max_text}"),
        ))
    } else {
        Ok(())
    }
}

/// Fails unless every value is finite.
pub(crate) fn finite(ctx: &str, field: &str, vs: &[f64]) -> Result<()> {
    if vs.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(CoreError::invalid(ctx, field, "values must be finite"))
    }
}

#[cfg(test)]
mod tests;
