//! Labeled synthetic datasets: seeded random tissue models at random mid-procedure states
//! (see [`state`]), rendered with the structured-light sensor model, with COCO-style boxes
//! and PNG masks ([`coco`]), plus trachea point clouds for surface fitting ([`clouds`]).
//!
//! Layout of a dataset folder:
//! ```text
//! coco.json                    images / annotations (bbox, area, RLE, mask_file) / categories
//! images/<id>.png              colour
//! depth/<id>_depth.png         16-bit depth, 0.1 mm units, 0 = no point
//! labels/<id>_label.png        8-bit label ids (0 background, 1 trachea, 2 tumor, 3 char, 4 gripper, 5 tool)
//! masks/<id>_<class>.png       8-bit binary masks (255 = object), one per class present
//! meta/<id>.json               intrinsics, world_from_camera, tissue seed, cuts, retraction, gripper/tool
//! ```

pub mod clouds;
pub mod coco;
pub mod state;

use crate::capture::SyntheticCamera;
use crate::material::{CLASS_NAMES, OBJECT_CLASSES};
use crate::mount::{CameraMount, looking_down};
use crate::render::{CameraView, RenderOptions, SyntheticFrame, render};
use crate::sensor::SensorModel;
use crate::{CameraError, Result, zivid};
use carina_core::io::capture::{PoseJson, write_depth_png, write_png};
use carina_core::scene::{CameraResolution, Scene};
use carina_core::{CameraIntrinsics, Pose};
use coco::{Coco, CocoAnnotation, CocoImage, CocoInfo};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use rand::Rng;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetSpec {
    /// Number of snapshots.
    pub scenes: usize,
    /// Master seed.
    pub seed: u64,
    /// Resolution mode.
    pub resolution: CameraResolution,
    /// Output folder.
    pub out: PathBuf,
    /// Render threads.
    pub threads: usize,
    /// Range `[near, far)` of the camera's height above the target point, in metres
    /// ([`DEFAULT_DISTANCE_M`] unless the data should look like a trial's, see
    /// [`TRIAL_DISTANCE_M`]).
    pub distance_m: (f64, f64),
}

/// The generator's first camera distances (the test set `datasets/synthetic_small`).
pub const DEFAULT_DISTANCE_M: (f64, f64) = (0.38, 0.55);
/// Distances around the trial's 0.60 m home capture, #15's trial-like range.
pub const TRIAL_DISTANCE_M: (f64, f64) = (0.45, 0.70);

/// Summary of a generated dataset.
#[derive(Debug, Clone, Default, Serialize)]
pub struct DatasetSummary {
    /// Images written.
    pub images: usize,
    /// Annotations per category id (index = id).
    pub annotations_per_class: [usize; 6],
    /// Samples whose random camera pose was not reachable (home pose used).
    pub ik_fallbacks: usize,
}

#[derive(Serialize)]
struct ImageMeta<'a> {
    intrinsics: CameraIntrinsics,
    world_from_camera: PoseJson,
    state: &'a state::SampleState,
    valid_points: u64,
}

/// One labeled snapshot, in memory (what [`generate`] writes for each image).
#[derive(Debug)]
pub struct LabeledSnapshot {
    /// The rendered frame (colour, depth, labels, intrinsics, where the camera stood).
    pub frame: SyntheticFrame,
    /// The sampled procedure state.
    pub state: state::SampleState,
    /// The random camera pose was out of the UR5's reach, so the home pose was used.
    pub ik_fallback: bool,
}

/// Renders the labeled snapshots of a [`DatasetSpec`] one at a time, without writing files.
pub struct SnapshotGenerator<'a> {
    spec: &'a DatasetSpec,
    template: &'a Scene,
    mount: CameraMount,
    base_cam: SyntheticCamera,
    sensor: SensorModel,
}

impl<'a> SnapshotGenerator<'a> {
    /// Checks the spec and builds the cell of `template` (UR5, mount, cautery, sensor model).
    pub fn new(spec: &'a DatasetSpec, template: &'a Scene) -> Result<Self> {
        let (near, far) = spec.distance_m;
        if !(near.is_finite() && far.is_finite() && 0.0 < near && near < far) {
            return Err(carina_core::error::Invalid::new(
                "DatasetSpec",
                "distance_m",
                format!("must satisfy 0 < near < far, got {near}..{far} m"),
            )
            .into());
        }
        let mut sensor = SensorModel::from_config(&template.camera);
        sensor.enabled = true;
        sensor.validate("dataset template scene")?;
        Ok(Self {
            spec,
            template,
            mount: CameraMount::from_scene(template)?,
            base_cam: SyntheticCamera::from_scene(template, None)?,
            sensor,
        })
    }

    /// Snapshot `i` (0-based) of the spec: a function of the spec's seed and `i` only.
    pub fn snapshot(&self, i: usize) -> Result<LabeledSnapshot> {
        let (spec, template) = (self.spec, self.template);
        let (near, far) = spec.distance_m;
        let k = zivid::intrinsics(spec.resolution);
        let home = template.robots.ur5.home_q_rad;
        let pitch = template.planner.pitch_rad;
        let mut sample = state::random_sample(spec.seed, i as u64, &template.cautery, pitch)?;
        let rng = &mut sample.rng;
        let target = sample.model.world_from_trachea()
            * Point3::new(
                rng.random_range(-0.01..0.01),
                rng.random_range(-0.01..0.01),
                0.0,
            );
        let yaw = std::f64::consts::FRAC_PI_2 + rng.random_range(-0.35..0.35);
        let down = looking_down(target, rng.random_range(near..far), yaw)?;
        let tilt_axis = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            0.0,
        );
        let tilt = nalgebra::Unit::try_new(tilt_axis, 1e-9)
            .map_or(UnitQuaternion::identity(), |a| {
                UnitQuaternion::from_axis_angle(&a, rng.random_range(0.0..0.14))
            });
        // Tilt about the target point, so it stays in view.
        let want: Pose = Pose::from_parts(target.coords.into(), tilt)
            * Pose::from_parts((-target.coords).into(), UnitQuaternion::identity())
            * down;
        let (world_from_camera, ik_fallback) = match self.mount.ik_for_camera(&want, &home) {
            Ok(q) => (self.mount.world_from_camera(&q), false),
            Err(_) => (self.base_cam.view.world_from_camera, true),
        };
        let view = CameraView {
            intrinsics: k,
            world_from_camera,
        };
        let frame = render(
            &sample.world,
            &view,
            &self.sensor,
            &RenderOptions {
                threads: spec.threads,
                seed: spec.seed ^ (i as u64) << 20,
            },
        )?;
        Ok(LabeledSnapshot {
            frame,
            state: sample.state,
            ik_fallback,
        })
    }
}

/// Generates `spec.scenes` labeled snapshots; the cell (UR5, mount, cautery, sensor model)
/// comes from `template`. `progress(done, total)` is called after each image.
pub fn generate(
    spec: &DatasetSpec,
    template: &Scene,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<DatasetSummary> {
    let generator = SnapshotGenerator::new(spec, template)?;
    for sub in ["images", "depth", "labels", "masks", "meta"] {
        let p = spec.out.join(sub);
        std::fs::create_dir_all(&p).map_err(|e| CameraError::io(&p, e))?;
    }
    let k = zivid::intrinsics(spec.resolution);
    let mut coco = Coco {
        info: CocoInfo {
            description:
                "Carina synthetic Zivid 2+ M60 snapshots of random CAO tissue models mid-procedure"
                    .into(),
            seed: spec.seed,
        },
        categories: coco::categories(),
        ..Coco::default()
    };
    let mut summary = DatasetSummary::default();
    for i in 0..spec.scenes {
        let snap = generator.snapshot(i)?;
        summary.ik_fallbacks += usize::from(snap.ik_fallback);
        let (frame, world_from_camera) = (&snap.frame, snap.frame.world_from_camera);
        let id = i as u64 + 1;
        let stem = format!("{id:05}");
        let (w, h) = (k.width_px, k.height_px);
        let rgb: Vec<u8> = frame.color.iter().flatten().copied().collect();
        let rel_img = format!("images/{stem}.png");
        let rel_depth = format!("depth/{stem}_depth.png");
        let rel_label = format!("labels/{stem}_label.png");
        write_png(
            &spec.out.join(&rel_img),
            w,
            h,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &rgb,
        )?;
        write_depth_png(&spec.out.join(&rel_depth), w, h, &frame.depth_m)?;
        write_png(
            &spec.out.join(&rel_label),
            w,
            h,
            png::ColorType::Grayscale,
            png::BitDepth::Eight,
            &frame.label,
        )?;
        coco.images.push(CocoImage {
            id,
            file_name: rel_img,
            width: w,
            height: h,
            depth_file: rel_depth,
            label_file: rel_label,
        });
        for class in OBJECT_CLASSES {
            let cid = class as u8;
            let Some((bbox, area, rle)) = coco::describe(&frame.label, w, h, cid) else {
                continue;
            };
            let rel_mask = format!("masks/{stem}_{}.png", CLASS_NAMES[cid as usize]);
            let mask: Vec<u8> = frame
                .label
                .iter()
                .map(|&l| if l == cid { 255 } else { 0 })
                .collect();
            write_png(
                &spec.out.join(&rel_mask),
                w,
                h,
                png::ColorType::Grayscale,
                png::BitDepth::Eight,
                &mask,
            )?;
            summary.annotations_per_class[cid as usize] += 1;
            coco.annotations.push(CocoAnnotation {
                id: coco.annotations.len() as u64 + 1,
                image_id: id,
                category_id: cid,
                bbox,
                area,
                iscrowd: 0,
                segmentation: rle,
                mask_file: rel_mask,
            });
        }
        let meta = ImageMeta {
            intrinsics: k,
            world_from_camera: PoseJson::from_pose(&world_from_camera),
            state: &snap.state,
            valid_points: frame.stats.valid_points,
        };
        write_json(&spec.out.join(format!("meta/{stem}.json")), &meta)?;
        summary.images += 1;
        progress(i + 1, spec.scenes);
    }
    write_json(&spec.out.join("coco.json"), &coco)?;
    Ok(summary)
}

pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string(value)
        .map_err(|e| CameraError::invalid(path.display().to_string(), "<root>", e.to_string()))?;
    std::fs::write(path, text).map_err(|e| CameraError::io(path, e))
}
