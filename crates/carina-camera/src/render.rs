//! The renderer: one primary ray per pixel (exact depth, colour, label), one projector ray per
//! hit (shadow for colour and depth), then the sensor model; row bands over threads.

use crate::hash::{PixelRng, grain3, mix64, value_noise3};
use crate::material::Surface;
use crate::sensor::{Dropout, SensorModel};
use crate::world::{Hit, ObjectMask, RenderScene};
use crate::{CameraError, Result};
use carina_core::{CameraIntrinsics, Pose, RgbdFrame};
use nalgebra::{Matrix3, Vector3};
use std::sync::Mutex;

/// Nearest depth the camera measures (m).
pub const MIN_DEPTH_M: f32 = 0.05;
/// Farthest depth the camera measures (m).
pub const MAX_DEPTH_M: f32 = 3.0;
/// Colour of pixels whose ray hits nothing.
pub const BACKGROUND_RGB: [u8; 3] = [8, 8, 10];
const ROWS_PER_JOB: usize = 16;
/// Texture seed: textures are fixed to the objects (their own frame), not to the capture.
const TEXTURE_SEED: u64 = 0x7e47_c0de;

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
    /// Label ids (see [`crate::surface`]), aligned with `color`.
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
struct Rect {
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
fn mask_at(rects: &[Option<Rect>], u: f32, v: f32) -> ObjectMask {
    let mut m: ObjectMask = 0;
    for (i, r) in rects.iter().enumerate().take(64) {
        let hit = match r {
            None => true,
            Some(r) => u >= r.u0 && u <= r.u1 && v >= r.v0 && v <= r.v1,
        };
        m |= ObjectMask::from(hit) << i;
    }
    if rects.len() > 64 {
        m | (ObjectMask::MAX << 63)
    } else {
        m
    }
}

struct Ctx<'a> {
    scene: &'a RenderScene,
    cam_prims: Vec<Option<Rect>>,
    cam_vols: Vec<Option<Rect>>,
    proj_prims: Vec<Option<Rect>>,
    proj_vols: Vec<Option<Rect>>,
    /// `projector_from_world` rotation (same axes as the camera).
    proj_rot_t: Matrix3<f32>,
    o: Vector3<f32>,
    rot: Matrix3<f32>,
    projector: Vector3<f32>,
    k: CameraIntrinsics,
    sensor: SensorModel,
    cos_spec: f32,
    seed: u64,
    srgb: Vec<u8>,
}

struct Px<'a> {
    depth: &'a mut [f32],
    exact: &'a mut [f32],
    color: &'a mut [[u8; 3]],
    label: &'a mut [u8],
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
        srgb: (0..4096)
            .map(|i| ((i as f32 / 4095.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8)
            .collect(),
    };
    let (w, h) = (k.width_px as usize, k.height_px as usize);
    let n = w * h;
    let mut depth = vec![f32::NAN; n];
    let mut exact = vec![f32::NAN; n];
    let mut color = vec![BACKGROUND_RGB; n];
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
                        render_rows(&ctx, row0, &mut px, &mut st);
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

fn render_rows(ctx: &Ctx<'_>, row0: usize, px: &mut Px<'_>, st: &mut RenderStats) {
    let w = ctx.k.width_px as usize;
    let rows = px.depth.len() / w;
    let (c0, c1, c2) = (
        ctx.rot.column(0).into_owned(),
        ctx.rot.column(1).into_owned(),
        ctx.rot.column(2).into_owned(),
    );
    let (fx, fy, cx, cy) = (ctx.k.fx_px, ctx.k.fy_px, ctx.k.cx_px, ctx.k.cy_px);
    let xs: Vec<f32> = (0..w).map(|u| ((u as f64 - cx) / fx) as f32).collect();
    for r in 0..rows {
        let v = row0 + r;
        let y = ((v as f64 - cy) / fy) as f32;
        let base = c1 * y + c2;
        for (u, &x) in xs.iter().enumerate() {
            let d = c0 * x + base;
            let i = r * w + u;
            let pixel = (v * w + u) as u64;
            st.rays += 1;
            let (uf, vf) = (u as f32, v as f32);
            let pm = mask_at(&ctx.cam_prims, uf, vf);
            let vm = mask_at(&ctx.cam_vols, uf, vf);
            let Some(hit) = ctx
                .scene
                .cast_masked(&ctx.o, &d, MIN_DEPTH_M, MAX_DEPTH_M, pm, vm)
            else {
                continue;
            };
            st.hit_pixels += 1;
            let (rgb, dropout, z) = shade(ctx, &d, &hit, pixel, st);
            px.exact[i] = hit.t;
            px.label[i] = hit.surface.label() as u8;
            px.color[i] = rgb;
            match dropout {
                None => {
                    px.depth[i] = z;
                    st.valid_points += 1;
                }
                Some(Dropout::Shadow) => st.dropped_shadow += 1,
                Some(Dropout::Grazing) => st.dropped_grazing += 1,
                Some(Dropout::Specular) => st.dropped_specular += 1,
                Some(Dropout::Speckle) => st.dropped_speckle += 1,
            }
        }
    }
}

/// Colour, dropout and measured depth of one hit.
#[inline]
fn shade(
    ctx: &Ctx<'_>,
    d: &Vector3<f32>,
    hit: &Hit,
    pixel: u64,
    st: &mut RenderStats,
) -> ([u8; 3], Option<Dropout>, f32) {
    let p = ctx.o + d * hit.t;
    let mut n = hit.normal;
    if n.dot(d) > 0.0 {
        n = -n;
    }
    let to_proj = ctx.projector - p;
    let dist = to_proj.norm();
    let l = to_proj / dist;
    let bias = if hit.voxel_size_m > 0.0 {
        1.5 * hit.voxel_size_m
    } else {
        1e-5
    };
    let so = p + n * bias;
    st.rays += 1;
    // The shadow ray passes through the projector centre: it maps to one projector pixel, so
    // only objects whose projector-space rectangle holds that pixel can block it. A ray
    // leaving a convex primitive's surface cannot re-enter it.
    let q = ctx.proj_rot_t * (so - ctx.projector);
    let (pm, vm) = if q.z > 1e-3 {
        let pu = ctx.k.fx_px as f32 * q.x / q.z + ctx.k.cx_px as f32;
        let pv = ctx.k.fy_px as f32 * q.y / q.z + ctx.k.cy_px as f32;
        (
            mask_at(&ctx.proj_prims, pu, pv),
            mask_at(&ctx.proj_vols, pu, pv),
        )
    } else {
        (ObjectMask::MAX, ObjectMask::MAX)
    };
    let pm = if hit.primitive < 64 {
        pm & !(1 << hit.primitive)
    } else {
        pm
    };
    let lit = (pm == 0 && vm == 0)
        || !ctx
            .scene
            .occluded_masked(&so, &(ctx.projector - so), 0.0, 1.0, pm, vm);
    let view = -d / d.norm();
    let cos_v = n.dot(&view);
    let cos_l = n.dot(&l);
    // Colour: textured albedo, Lambert from the projector, Blinn-Phong on wet tissue.
    let s = hit.surface;
    let tex = texture(s, hit.tex_m);
    let diffuse = if lit { cos_l.max(0.0) } else { 0.0 };
    let light = 0.22 + 0.78 * diffuse;
    let mut spec = 0.0;
    if lit && s.is_wet() {
        let hv = (l + view).normalize();
        let mut c = n.dot(&hv).max(0.0);
        for _ in 0..6 {
            c *= c;
        }
        spec = 0.35 * c;
    }
    let alb = s.albedo();
    let mut rng = PixelRng::new(ctx.seed, pixel);
    let grain = (rng.uniform() - 0.5) * 0.012;
    let mut rgb = [0u8; 3];
    for c in 0..3 {
        let lin = (alb[c] * tex * light + spec + grain).clamp(0.0, 1.0);
        rgb[c] = ctx.srgb[(lin * 4095.0) as usize];
    }
    if !ctx.sensor.enabled {
        return (rgb, None, hit.t);
    }
    let pr = &ctx.sensor.params;
    let dropout = if !lit {
        Some(Dropout::Shadow)
    } else if f64::from(cos_v) < pr.grazing_min_cos || f64::from(cos_l) < pr.grazing_min_cos {
        Some(Dropout::Grazing)
    } else if s.is_wet()
        && (n * (2.0 * cos_l) - l).dot(&view) > ctx.cos_spec
        && f64::from(rng.uniform()) < pr.specular_dropout_prob
    {
        Some(Dropout::Specular)
    } else if s.is_wet() && f64::from(rng.uniform()) < pr.speckle_dropout_prob {
        Some(Dropout::Speckle)
    } else {
        None
    };
    let z = f64::from(hit.t);
    let noisy = z + ctx.sensor.depth_std_m(z) * rng.normal();
    (rgb, dropout, noisy as f32)
}

/// Brightness factor of a surface's texture at `tex_m` (object frame, m).
#[inline]
fn texture(s: Surface, tex_m: [f32; 3]) -> f32 {
    let a = s.texture_amplitude();
    let t = if s.is_tissue() {
        let q = |k: f32| [tex_m[0] * k, tex_m[1] * k, tex_m[2] * k];
        0.65 * value_noise3(q(1.0 / 0.0012), TEXTURE_SEED ^ s as u64)
            + 0.35 * value_noise3(q(1.0 / 0.0003), TEXTURE_SEED ^ 0x55)
    } else {
        grain3(
            [tex_m[0] / 0.0015, tex_m[1] / 0.0015, tex_m[2] / 0.0015],
            TEXTURE_SEED ^ s as u64,
        )
    };
    1.0 + a * (2.0 * t - 1.0)
}
