//! The renderer: one primary ray per pixel (exact depth, colour, label), one projector ray per
//! hit (shadow for colour and depth), then the sensor model; row bands over threads.

use crate::hash::mix64;
use crate::primitives::BoxSlab;
use crate::sensor::{Outcome, SensorModel};
use crate::shade::Palette;
use crate::simd::Simd;

mod rows;
use crate::world::{ObjectMask, RenderScene};
use crate::{CameraError, Result};
use carina_core::{CameraIntrinsics, Pose, RgbdFrame};
use nalgebra::{Matrix3, Vector3};
use rows::render_rows;
use std::sync::Mutex;

/// Nearest depth the camera measures (m).
pub const MIN_DEPTH_M: f32 = 0.05;
/// Farthest depth the camera measures (m).
pub const MAX_DEPTH_M: f32 = 3.0;
/// Colour of pixels whose ray hits nothing.
pub const BACKGROUND_RGB: [u8; 3] = [8, 8, 10];
const ROWS_PER_JOB: usize = 16;

/// Where the camera is and how it images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraView {
    /// Pinhole intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// `world_from_camera` (optical frame: +z forward, +x right, +y down).
    pub world_from_camera: Pose,
}

/// Render settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderOptions {
    /// Worker threads (≥ 1).
    pub threads: usize,
    /// Capture seed (sensor noise and texture grain).
    pub seed: u64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            seed: 0,
        }
    }
}

/// Counters of one render.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct RenderStats {
    /// Rays cast (primary + projector).
    pub rays: u64,
    /// Pixels whose ray hit something.
    pub hit_pixels: u64,
    /// Pixels with a measured point.
    pub valid_points: u64,
    /// Hits dropped by projector shadow.
    pub dropped_shadow: u64,
    /// Hits dropped for grazing incidence.
    pub dropped_grazing: u64,
    /// Hits dropped by specular saturation.
    pub dropped_specular: u64,
    /// Hits dropped by speckle.
    pub dropped_speckle: u64,
    /// Depth-to-colour shift applied `(dx, dy)` (px).
    pub misregistration_px: [i32; 2],
}

impl RenderStats {
    /// Counts one hit's sensor outcome: a measured point, or why there is none.
    #[inline]
    pub(crate) fn count(&mut self, outcome: Outcome) {
        *self.counter(outcome) += 1;
    }

    /// Counts `counts[k]` hits of the outcome `Outcome::ALL[k]`, for each `k`.
    #[inline]
    pub(crate) fn count_all(&mut self, counts: &[u64; Outcome::ALL.len()]) {
        for (&o, &c) in Outcome::ALL.iter().zip(counts) {
            *self.counter(o) += c;
        }
    }

    /// The counter of one sensor outcome.
    #[inline]
    fn counter(&mut self, outcome: Outcome) -> &mut u64 {
        match outcome {
            Outcome::Measured => &mut self.valid_points,
            Outcome::Shadow => &mut self.dropped_shadow,
            Outcome::Grazing => &mut self.dropped_grazing,
            Outcome::Specular => &mut self.dropped_specular,
            Outcome::Speckle => &mut self.dropped_speckle,
        }
    }

    fn add(&mut self, o: &RenderStats) {
        self.rays += o.rays;
        self.hit_pixels += o.hit_pixels;
        self.valid_points += o.valid_points;
        self.dropped_shadow += o.dropped_shadow;
        self.dropped_grazing += o.dropped_grazing;
        self.dropped_specular += o.dropped_specular;
        self.dropped_speckle += o.dropped_speckle;
    }
}

/// One synthetic capture: measured depth, exact depth, colour and the exact label image.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticFrame {
    /// Intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// True `world_from_camera`.
    pub world_from_camera: Pose,
    /// Row-major RGB8 colour.
    pub color: Vec<[u8; 3]>,
    /// Measured depth (m), NaN where no point (sensor model applied).
    pub depth_m: Vec<f32>,
    /// Exact depth of the first surface (m), NaN where the ray hits nothing.
    pub exact_depth_m: Vec<f32>,
    /// Label ids (see [`crate::material`]), aligned with `color`.
    pub label: Vec<u8>,
    /// Counters.
    pub stats: RenderStats,
}

impl SyntheticFrame {
    /// True when the frame holds no measured point (the camera sees nothing).
    pub fn is_empty(&self) -> bool {
        self.stats.valid_points == 0
    }

    /// The frame as the workflow sees it (`world_from_camera` as given).
    pub fn to_rgbd(&self, world_from_camera_estimate: Pose, timestamp_s: f64) -> Result<RgbdFrame> {
        Ok(RgbdFrame::new(
            self.color.clone(),
            self.depth_m.clone(),
            self.intrinsics,
            world_from_camera_estimate,
            timestamp_s,
        )?)
    }

    /// Pixel mask of one label id.
    pub fn label_mask(&self, label: u8) -> carina_core::Mask {
        carina_core::Mask {
            width_px: self.intrinsics.width_px,
            height_px: self.intrinsics.height_px,
            data: self.label.iter().map(|&l| l == label).collect(),
        }
    }
}

/// A conservative image-space rectangle of an object (px, inclusive, with margin).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rect {
    u0: f32,
    u1: f32,
    v0: f32,
    v1: f32,
}

/// The rectangle `corners` project to from an eye at `world_from_eye` with intrinsics `k`;
/// `None` (always test the object) when a corner is not in front of the eye.
fn project_rect(
    corners: &[nalgebra::Point3<f64>; 8],
    world_from_eye: &Pose,
    k: &CameraIntrinsics,
) -> Option<Rect> {
    let eye_from_world = world_from_eye.inverse();
    let mut r = Rect {
        u0: f32::INFINITY,
        u1: f32::NEG_INFINITY,
        v0: f32::INFINITY,
        v1: f32::NEG_INFINITY,
    };
    for c in corners {
        let q = eye_from_world * c;
        if !(q.z > 1e-3) {
            return None;
        }
        let u = (k.fx_px * q.x / q.z + k.cx_px) as f32;
        let v = (k.fy_px * q.y / q.z + k.cy_px) as f32;
        r.u0 = r.u0.min(u - 2.0);
        r.u1 = r.u1.max(u + 2.0);
        r.v0 = r.v0.min(v - 2.0);
        r.v1 = r.v1.max(v + 2.0);
    }
    Some(r)
}

/// Bit mask of the objects whose rectangle contains `(u, v)` (objects without one: always).
#[inline]
pub(crate) fn mask_at(rects: &[Option<Rect>], u: f32, v: f32) -> ObjectMask {
    let mut m = [0];
    masks_at(rects, &[u], &[v], &mut m);
    m[0]
}

/// [`mask_at`] of each point `(u[j], v[j])`, rectangle by rectangle over all the points.
#[inline(always)]
pub(crate) fn masks_at<const N: usize>(
    rects: &[Option<Rect>],
    u: &[f32; N],
    v: &[f32; N],
    out: &mut [ObjectMask; N],
) {
    let beyond = if rects.len() > 64 {
        ObjectMask::MAX << 63
    } else {
        0
    };
    *out = [beyond; N];
    for (i, r) in rects.iter().enumerate().take(64) {
        match r {
            None => out.iter_mut().for_each(|m| *m |= 1 << i),
            Some(r) => {
                for j in 0..N {
                    let inside = (u[j] >= r.u0) & (u[j] <= r.u1) & (v[j] >= r.v0) & (v[j] <= r.v1);
                    out[j] |= ObjectMask::from(inside) << i;
                }
            }
        }
    }
}

/// What every pixel of one render shares.
pub(crate) struct Ctx<'a> {
    pub(crate) scene: &'a RenderScene,
    pub(crate) cam_prims: Vec<Option<Rect>>,
    pub(crate) cam_vols: Vec<Option<Rect>>,
    pub(crate) proj_prims: Vec<Option<Rect>>,
    pub(crate) proj_vols: Vec<Option<Rect>>,
    /// `projector_from_world` rotation (same axes as the camera).
    pub(crate) proj_rot_t: Matrix3<f32>,
    pub(crate) o: Vector3<f32>,
    pub(crate) rot: Matrix3<f32>,
    pub(crate) projector: Vector3<f32>,
    pub(crate) k: CameraIntrinsics,
    pub(crate) sensor: SensorModel,
    pub(crate) cos_spec: f32,
    pub(crate) seed: u64,
    pub(crate) palette: &'static Palette,
    /// Each primitive's slab test for the primary rays ([`RenderScene::box_slabs`]).
    pub(crate) slabs: Vec<Option<BoxSlab>>,
}

/// The output pixels of one band of rows.
pub(crate) struct Px<'a> {
    pub(crate) depth: &'a mut [f32],
    pub(crate) exact: &'a mut [f32],
    pub(crate) color: &'a mut [[u8; 3]],
    pub(crate) label: &'a mut [u8],
}

impl Px<'_> {
    /// Pixel `i`'s ray hit nothing: no depth, background colour, label 0.
    #[inline]
    pub(crate) fn miss(&mut self, i: usize) {
        self.exact[i] = f32::NAN;
        self.depth[i] = f32::NAN;
        self.color[i] = BACKGROUND_RGB;
        self.label[i] = 0;
    }
}

/// Renders one frame of `scene` seen from `view` with sensor model `sensor`.
///
/// Never panics on input: bad intrinsics, poses or sensor parameters are errors; a camera
/// that sees nothing returns a frame with no valid point ([`SyntheticFrame::is_empty`]).
pub fn render(
    scene: &RenderScene,
    view: &CameraView,
    sensor: &SensorModel,
    opts: &RenderOptions,
) -> Result<SyntheticFrame> {
    render_with(scene, view, sensor, opts, Shader::Staged(Simd::detect()))
}

/// [`render`] with the reference shader, which takes one pixel from its primary ray to its
/// noise before the next: the same frame, bit for bit, more slowly. The check and the
/// baseline of the staged shader [`render`] uses (its test and `benches/render.rs`).
pub fn render_per_pixel(
    scene: &RenderScene,
    view: &CameraView,
    sensor: &SensorModel,
    opts: &RenderOptions,
) -> Result<SyntheticFrame> {
    render_with(scene, view, sensor, opts, Shader::PerPixel)
}

/// [`render`] with the staged shader compiled for `simd` ([`render`] takes the widest this
/// CPU runs, [`Simd::detect`]): the same frame, bit for bit, for each of them. The check and
/// the baseline of the vectorized copies (`tests/shader.rs`, `benches/render.rs`); an error
/// when this CPU cannot run `simd`.
pub fn render_staged(
    scene: &RenderScene,
    view: &CameraView,
    sensor: &SensorModel,
    opts: &RenderOptions,
    simd: Simd,
) -> Result<SyntheticFrame> {
    if !simd.is_available() {
        return Err(CameraError::invalid(
            "render",
            "simd",
            format!("this CPU cannot run the {} shader", simd.name()),
        ));
    }
    render_with(scene, view, sensor, opts, Shader::Staged(simd))
}

/// How the pixels of a band are shaded.
#[derive(Debug, Clone, Copy)]
enum Shader {
    /// Stage by stage over chunks of a row ([`crate::shade`]), compiled for this
    /// instruction set.
    Staged(Simd),
    /// One pixel at a time ([`crate::shade_reference`]).
    PerPixel,
}

fn render_with(
    scene: &RenderScene,
    view: &CameraView,
    sensor: &SensorModel,
    opts: &RenderOptions,
    shader: Shader,
) -> Result<SyntheticFrame> {
    let k = view.intrinsics;
    k.validate()?;
    sensor.validate("sensor model")?;
    let t = view.world_from_camera.translation.vector;
    let q = view.world_from_camera.rotation.quaternion();
    if !(t.iter().all(|v| v.is_finite()) && q.coords.iter().all(|v| v.is_finite())) {
        return Err(CameraError::invalid(
            "camera",
            "world_from_camera",
            "pose must be finite",
        ));
    }
    if k.pixel_count() > 64 << 20 {
        return Err(CameraError::invalid(
            "camera",
            "intrinsics",
            "image larger than 64 Mpx",
        ));
    }
    let rot: Matrix3<f64> = *view
        .world_from_camera
        .rotation
        .to_rotation_matrix()
        .matrix();
    let projector = view.world_from_camera
        * nalgebra::Point3::new(sensor.params.projector_baseline_m, 0.0, 0.0);
    let world_from_projector =
        Pose::from_parts(projector.coords.into(), view.world_from_camera.rotation);
    let (prim_corners, vol_corners) = scene.object_corners();
    let rects = |corners: &[[nalgebra::Point3<f64>; 8]], eye: &Pose| -> Vec<Option<Rect>> {
        corners.iter().map(|c| project_rect(c, eye, &k)).collect()
    };
    let ctx = Ctx {
        scene,
        cam_prims: rects(&prim_corners, &view.world_from_camera),
        cam_vols: rects(&vol_corners, &view.world_from_camera),
        proj_prims: rects(&prim_corners, &world_from_projector),
        proj_vols: rects(&vol_corners, &world_from_projector),
        proj_rot_t: rot.transpose().cast(),
        o: t.cast(),
        rot: rot.cast(),
        projector: projector.coords.cast(),
        k,
        sensor: *sensor,
        cos_spec: sensor.params.specular_cone_rad.cos() as f32,
        seed: opts.seed,
        palette: Palette::get(),
        slabs: scene.box_slabs(&t.cast()),
    };
    let (w, h) = (k.width_px as usize, k.height_px as usize);
    let n = w * h;
    // Zeroed buffers come from the allocator as untouched pages; the workers write every
    // pixel, so the pages are first touched (and faulted in) in parallel, with no serial fill
    // before the render.
    let mut depth = vec![0f32; n];
    let mut exact = vec![0f32; n];
    let mut color = vec![[0u8; 3]; n];
    let mut label = vec![0u8; n];
    let chunk = ROWS_PER_JOB * w;
    let jobs: Vec<(usize, Px<'_>)> = depth
        .chunks_mut(chunk)
        .zip(exact.chunks_mut(chunk))
        .zip(color.chunks_mut(chunk))
        .zip(label.chunks_mut(chunk))
        .enumerate()
        .map(|(i, (((d, e), c), l))| {
            (
                i * ROWS_PER_JOB,
                Px {
                    depth: d,
                    exact: e,
                    color: c,
                    label: l,
                },
            )
        })
        .collect();
    let queue = Mutex::new(jobs.into_iter());
    let threads = opts.threads.clamp(1, 64);
    let mut stats = RenderStats::default();
    let partial: Vec<RenderStats> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut st = RenderStats::default();
                    loop {
                        let job = match queue.lock() {
                            Ok(mut q) => q.next(),
                            Err(_) => None,
                        };
                        let Some((row0, mut px)) = job else { break };
                        match shader {
                            Shader::Staged(simd) => render_rows(&ctx, row0, &mut px, &mut st, simd),
                            Shader::PerPixel => {
                                crate::shade_reference::render_rows(&ctx, row0, &mut px, &mut st)
                            }
                        }
                    }
                    st
                })
            })
            .collect();
        handles.into_iter().filter_map(|h| h.join().ok()).collect()
    });
    if partial.len() != threads {
        return Err(CameraError::invalid(
            "render",
            "threads",
            "a render thread failed",
        ));
    }
    for p in &partial {
        stats.add(p);
    }
    if sensor.enabled && sensor.params.misregistration_max_px > 0 {
        let m = sensor.params.misregistration_max_px as i64;
        let span = (2 * m + 1) as u64;
        let dx = (mix64(opts.seed ^ 0x6d69_7372_6567) % span) as i64 - m;
        let dy = (mix64(opts.seed ^ 0x6d69_7372_6568) % span) as i64 - m;
        depth = shift_image(&depth, w, h, dx, dy);
        stats.misregistration_px = [dx as i32, dy as i32];
        stats.valid_points = depth.iter().filter(|d| d.is_finite()).count() as u64;
    }
    Ok(SyntheticFrame {
        intrinsics: k,
        world_from_camera: view.world_from_camera,
        color,
        depth_m: depth,
        exact_depth_m: exact,
        label,
        stats,
    })
}

fn shift_image(src: &[f32], w: usize, h: usize, dx: i64, dy: i64) -> Vec<f32> {
    let mut out = vec![f32::NAN; src.len()];
    for v in 0..h as i64 {
        let sv = v - dy;
        if sv < 0 || sv >= h as i64 {
            continue;
        }
        for u in 0..w as i64 {
            let su = u - dx;
            if su >= 0 && su < w as i64 {
                out[(v as usize) * w + u as usize] = src[(sv as usize) * w + su as usize];
            }
        }
    }
    out
}

/// Primary ray directions (world, not unit): `d(u, v) = c0·x_u + (c1·y_v + c2)`, with
/// `(x_u, y_v)` the pixel's normalized image coordinates and `c_i` the camera's axes.
pub(crate) struct PrimaryRays {
    c0: Vector3<f32>,
    c1: Vector3<f32>,
    c2: Vector3<f32>,
    xs: Vec<f32>,
    fy: f64,
    cy: f64,
}

impl PrimaryRays {
    pub(crate) fn new(ctx: &Ctx<'_>) -> Self {
        let k = &ctx.k;
        Self {
            c0: ctx.rot.column(0).into_owned(),
            c1: ctx.rot.column(1).into_owned(),
            c2: ctx.rot.column(2).into_owned(),
            xs: (0..k.width_px)
                .map(|u| ((f64::from(u) - k.cx_px) / k.fx_px) as f32)
                .collect(),
            fy: k.fy_px,
            cy: k.cy_px,
        }
    }

    /// `c1·y_v + c2`, shared by row `v`'s rays.
    pub(crate) fn row_base(&self, v: usize) -> Vector3<f32> {
        let y = ((v as f64 - self.cy) / self.fy) as f32;
        self.c1 * y + self.c2
    }

    /// The ray of pixel `u` in the row whose [`PrimaryRays::row_base`] is `base`.
    #[inline]
    pub(crate) fn dir(&self, u: usize, base: &Vector3<f32>) -> Vector3<f32> {
        self.c0 * self.xs[u] + base
    }
}
