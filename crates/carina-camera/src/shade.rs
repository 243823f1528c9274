//! Shading of one chunk of a row's pixels, stage by stage over the chunk's lanes:
//!
//! 0. **Primary rays** ([`cast`]): the boxes' slab tests for every lane at once, the other
//!    shapes and the volumes ray by ray, and the hit records written into the lanes.
//! 1. **Geometry** of every hit (surface point, normal turned toward the camera, projector
//!    direction, shadow-ray origin, projector pixel, view direction, the two cosines).
//! 2. **Shadow rays**: which objects' projector-space rectangles hold each hit's projector
//!    pixel, for every lane at once; the few hits that some object may shadow cast their ray.
//! 3. **Texture** (the analytic objects' grain for every lane; the tissue's value noise for
//!    the tissue lanes) and the **pixel streams** (four uniforms per pixel).
//! 4. **Colour and sensor outcome** (shadow, grazing, specular, speckle or measured) and the
//!    uniform behind the depth noise.
//! 5. **Depth noise** of the measured points (the inverse normal CDF); the 4.8 % of draws in
//!    the tails take the scalar path.
//!
//! Each stage is a loop of fixed length over the lanes without branches, so the compiler
//! vectorizes it, and [`crate::simd`] compiles the whole a second time for AVX2 and a third
//! for AVX-512; what cannot be written so (the shadow rays that are cast, the tissue's
//! texture, the noise's tails, the sRGB lookups) runs lane by lane after the vector loop.
//! Every value is computed by the same operations in the same order as a shader that takes one
//! pixel from start to end ([`crate::shade_reference`]), so frames are the same bits; only the
//! order of the work differs.

use crate::hash::{
    PIXEL_DRAWS, in_central_region, inverse_normal_cdf, inverse_normal_cdf_central, pixel_draws,
};
use crate::material::Surface;
use crate::render::{BACKGROUND_RGB, Ctx, Px, Rect, RenderStats, masks_at};
use crate::sensor::Outcome;
use crate::world::{Hit, ObjectMask};
use nalgebra::Vector3;

mod cast;
mod look;

pub(crate) use look::{Palette, Surfel, grain, texture};
use look::{brightness, code, object_grain, tissue_noise};

/// Pixels shaded together.
pub(crate) const CHUNK: usize = 64;

type Lanes = [f32; CHUNK];

/// One chunk of consecutive pixels of a row: the primary hits, then the stages' results.
/// Lanes from `len` on hold no pixel: their values are computed and never used.
pub(crate) struct Chunk {
    len: usize,
    hit: [bool; CHUNK],
    surface: [Surface; CHUNK],
    /// The surface's look, per lane ([`Palette`]).
    albedo: [Lanes; 3],
    amplitude: Lanes,
    wet: [bool; CHUNK],
    tissue: [bool; CHUNK],
    label: [u8; CHUNK],
    primitive: [usize; CHUNK],
    tex_m: [Lanes; 3],
    pixel: [u64; CHUNK],
    d: [Lanes; 3],
    t: Lanes,
    n: [Lanes; 3],
    bias: Lanes,
    l: [Lanes; 3],
    so: [Lanes; 3],
    view: [Lanes; 3],
    cos_v: Lanes,
    cos_l: Lanes,
    pu: Lanes,
    pv: Lanes,
    qz: Lanes,
    prim_mask: [ObjectMask; CHUNK],
    vol_mask: [ObjectMask; CHUNK],
    lit: [bool; CHUNK],
    tex: Lanes,
    draws: [[f32; CHUNK]; PIXEL_DRAWS],
    lin: [Lanes; 3],
    outcome: [Outcome; CHUNK],
    noise_p: [f64; CHUNK],
}

impl Chunk {
    /// An empty chunk (on the heap: it is a few tens of kilobytes).
    pub(crate) fn new() -> Box<Self> {
        let z = [0.0f32; CHUNK];
        Box::new(Self {
            len: 0,
            hit: [false; CHUNK],
            surface: [Surface::None; CHUNK],
            albedo: [z; 3],
            amplitude: z,
            wet: [false; CHUNK],
            tissue: [false; CHUNK],
            label: [0; CHUNK],
            primitive: [usize::MAX; CHUNK],
            tex_m: [z; 3],
            pixel: [0; CHUNK],
            d: [z; 3],
            t: z,
            n: [z; 3],
            bias: z,
            l: [z; 3],
            so: [z; 3],
            view: [z; 3],
            cos_v: z,
            cos_l: z,
            pu: z,
            pv: z,
            qz: z,
            prim_mask: [0; CHUNK],
            vol_mask: [0; CHUNK],
            lit: [false; CHUNK],
            tex: z,
            draws: [z; PIXEL_DRAWS],
            lin: [z; 3],
            outcome: [Outcome::Measured; CHUNK],
            noise_p: [0.5; CHUNK],
        })
    }

    /// Records lane `j`'s primary hit (`None`: the ray hits nothing).
    #[inline(always)]
    fn set_hit(&mut self, pal: &Palette, j: usize, hit: Option<Hit>) {
        self.hit[j] = hit.is_some();
        let Some(h) = hit else {
            self.surface[j] = Surface::None;
            return;
        };
        self.set_surface(pal, j, h.surface);
        self.primitive[j] = h.primitive;
        for a in 0..3 {
            self.tex_m[a][j] = h.tex_m[a];
            self.n[a][j] = h.normal[a];
        }
        self.t[j] = h.t;
        self.bias[j] = h.shadow_bias_m();
    }

    /// Lane `j`'s normal.
    #[inline(always)]
    fn n_at(&self, j: usize) -> Vector3<f32> {
        lane3(&self.n, j)
    }

    /// Lane `j`'s surface and its look.
    #[inline(always)]
    fn set_surface(&mut self, pal: &Palette, j: usize, s: Surface) {
        let c = code(s);
        self.surface[j] = s;
        for a in 0..3 {
            self.albedo[a][j] = pal.albedo[c][a];
        }
        self.amplitude[j] = pal.texture_amplitude[c];
        self.wet[j] = pal.wet[c];
        self.tissue[j] = pal.tissue[c];
        self.label[j] = pal.label[c];
    }

    /// Shades the chunk into `px` from index `i0` (the chunk's first pixel in the band).
    #[inline(always)]
    pub(crate) fn shade(
        &mut self,
        ctx: &Ctx<'_>,
        px: &mut Px<'_>,
        i0: usize,
        st: &mut RenderStats,
    ) {
        self.geometry(ctx);
        self.shadows(ctx, st);
        self.texture();
        for j in 0..CHUNK {
            let d = pixel_draws(ctx.seed, self.pixel[j]);
            for (k, u) in d.into_iter().enumerate() {
                self.draws[k][j] = u;
            }
        }
        self.decide(ctx);
        self.write(ctx, px, i0, st);
        if ctx.sensor.enabled {
            self.depth_noise(ctx, px, i0);
        }
    }

    /// Stage 1: the geometry of every lane (misses compute unused values).
    #[inline(always)]
    fn geometry(&mut self, ctx: &Ctx<'_>) {
        let (o, pr, m) = (ctx.o, ctx.projector, ctx.proj_rot_t);
        let (fx, fy) = (ctx.k.fx_px as f32, ctx.k.fy_px as f32);
        let (cx, cy) = (ctx.k.cx_px as f32, ctx.k.cy_px as f32);
        for j in 0..CHUNK {
            let (dx, dy, dz) = (self.d[0][j], self.d[1][j], self.d[2][j]);
            let t = self.t[j];
            let (px, py, pz) = (o.x + dx * t, o.y + dy * t, o.z + dz * t);
            let (mut nx, mut ny, mut nz) = (self.n[0][j], self.n[1][j], self.n[2][j]);
            if nx * dx + ny * dy + nz * dz > 0.0 {
                (nx, ny, nz) = (-nx, -ny, -nz);
            }
            self.n[0][j] = nx;
            self.n[1][j] = ny;
            self.n[2][j] = nz;
            let (tx, ty, tz) = (pr.x - px, pr.y - py, pr.z - pz);
            let dist = (tx * tx + ty * ty + tz * tz).sqrt();
            let (lx, ly, lz) = (tx / dist, ty / dist, tz / dist);
            self.l[0][j] = lx;
            self.l[1][j] = ly;
            self.l[2][j] = lz;
            let b = self.bias[j];
            let (sx, sy, sz) = (px + nx * b, py + ny * b, pz + nz * b);
            self.so[0][j] = sx;
            self.so[1][j] = sy;
            self.so[2][j] = sz;
            // The shadow ray passes through the projector centre: its projector pixel.
            let (rx, ry, rz) = (sx - pr.x, sy - pr.y, sz - pr.z);
            let qx = m[(0, 0)] * rx + m[(0, 1)] * ry + m[(0, 2)] * rz;
            let qy = m[(1, 0)] * rx + m[(1, 1)] * ry + m[(1, 2)] * rz;
            let qz = m[(2, 0)] * rx + m[(2, 1)] * ry + m[(2, 2)] * rz;
            self.qz[j] = qz;
            self.pu[j] = fx * qx / qz + cx;
            self.pv[j] = fy * qy / qz + cy;
            let dn = (dx * dx + dy * dy + dz * dz).sqrt();
            let (vx, vy, vz) = (-dx / dn, -dy / dn, -dz / dn);
            self.view[0][j] = vx;
            self.view[1][j] = vy;
            self.view[2][j] = vz;
            self.cos_v[j] = nx * vx + ny * vy + nz * vz;
            self.cos_l[j] = nx * lx + ny * ly + nz * lz;
        }
    }

    /// Stage 2: whether the projector lights each hit. The objects whose projector-space
    /// rectangle holds the hit's projector pixel are found for every lane at once
    /// ([`projector_masks`]); only hits with some such object cast their shadow ray.
    #[inline(always)]
    fn shadows(&mut self, ctx: &Ctx<'_>, st: &mut RenderStats) {
        projector_masks(
            &ctx.proj_prims,
            &self.pu,
            &self.pv,
            &self.qz,
            &self.primitive,
            &mut self.prim_mask,
        );
        projector_masks(
            &ctx.proj_vols,
            &self.pu,
            &self.pv,
            &self.qz,
            &[usize::MAX; CHUNK],
            &mut self.vol_mask,
        );
        for j in 0..self.len {
            if !self.hit[j] {
                continue;
            }
            st.rays += 1;
            let (pm, vm) = (self.prim_mask[j], self.vol_mask[j]);
            self.lit[j] = (pm == 0 && vm == 0) || !occluded(ctx, &lane3(&self.so, j), pm, vm);
        }
    }

    /// Stage 3a: the texture's brightness factor. The analytic objects' grain is computed for
    /// every lane; the tissue's two octaves of value noise only for the tissue lanes.
    #[inline(always)]
    fn texture(&mut self) {
        for j in 0..CHUNK {
            let s = self.surface[j];
            let p = [self.tex_m[0][j], self.tex_m[1][j], self.tex_m[2][j]];
            self.tex[j] = brightness(self.amplitude[j], object_grain(s, p));
        }
        for j in 0..self.len {
            if self.hit[j] & self.tissue[j] {
                let s = self.surface[j];
                let p = [self.tex_m[0][j], self.tex_m[1][j], self.tex_m[2][j]];
                self.tex[j] = brightness(self.amplitude[j], tissue_noise(s, p));
            }
        }
    }

    /// Stage 4: linear colour, sensor outcome and the depth noise's probability of every lane.
    #[inline(always)]
    fn decide(&mut self, ctx: &Ctx<'_>) {
        for j in 0..CHUNK {
            let sf = Surfel {
                lit: self.lit[j],
                n: lane3(&self.n, j),
                l: lane3(&self.l, j),
                view: lane3(&self.view, j),
                cos_v: self.cos_v[j],
                cos_l: self.cos_l[j],
                tex: self.tex[j],
                grain: grain(self.draws[0][j]),
            };
            let albedo = [self.albedo[0][j], self.albedo[1][j], self.albedo[2][j]];
            let lin = sf.linear_colour(albedo, self.wet[j]);
            for (c, v) in lin.into_iter().enumerate() {
                self.lin[c][j] = v;
            }
            let draws = [
                self.draws[0][j],
                self.draws[1][j],
                self.draws[2][j],
                self.draws[3][j],
            ];
            let (outcome, p) = sf.sense(ctx, self.wet[j], &draws);
            self.outcome[j] = outcome;
            self.noise_p[j] = p;
        }
    }

    /// Writes the chunk's exact depth, labels, colours and (before the noise) depth to `px`
    /// from index `i0`, and counts the outcomes.
    #[inline(always)]
    fn write(&self, ctx: &Ctx<'_>, px: &mut Px<'_>, i0: usize, st: &mut RenderStats) {
        let n = self.len;
        let measured_depth = !ctx.sensor.enabled;
        let (exact, depth) = (&mut px.exact[i0..i0 + n], &mut px.depth[i0..i0 + n]);
        let (label, color) = (&mut px.label[i0..i0 + n], &mut px.color[i0..i0 + n]);
        for j in 0..n {
            let (hit, t) = (self.hit[j], self.t[j]);
            exact[j] = if hit { t } else { f32::NAN };
            depth[j] = if hit & measured_depth { t } else { f32::NAN };
            label[j] = if hit { self.label[j] } else { 0 };
        }
        for (j, c) in color.iter_mut().enumerate() {
            *c = if self.hit[j] {
                ctx.palette
                    .encode([self.lin[0][j], self.lin[1][j], self.lin[2][j]])
            } else {
                BACKGROUND_RGB
            };
        }
        let mut counts = [0u64; Outcome::ALL.len()];
        for j in 0..n {
            for (k, c) in counts.iter_mut().enumerate() {
                *c += u64::from(self.hit[j] & (self.outcome[j] as usize == k));
            }
        }
        let hits: u64 = counts.iter().sum();
        st.hit_pixels += hits;
        if ctx.sensor.enabled {
            st.count_all(&counts);
        } else {
            st.valid_points += hits;
        }
    }

    /// Stage 5: `z' = z + σ(z)·ε` for the measured lanes (`ε` from each lane's noise draw).
    #[inline(always)]
    fn depth_noise(&mut self, ctx: &Ctx<'_>, px: &mut Px<'_>, i0: usize) {
        let mut eps = [0.0f64; CHUNK];
        for (e, &p) in eps.iter_mut().zip(&self.noise_p) {
            *e = inverse_normal_cdf_central(p);
        }
        for (j, &central) in eps.iter().enumerate().take(self.len) {
            if !(self.hit[j] && self.outcome[j] == Outcome::Measured) {
                continue;
            }
            let p = self.noise_p[j];
            let e = if in_central_region(p) {
                central
            } else {
                inverse_normal_cdf(p)
            };
            let z = f64::from(self.t[j]);
            px.depth[i0 + j] = (z + ctx.sensor.depth_std_m(z) * e) as f32;
        }
    }
}

/// The objects that may shadow each lane's hit: those whose projector-space rectangle holds
/// the lane's projector pixel `(pu[j], pv[j])` (every object when the shadow ray does not
/// reach the projector's image plane, `qz[j]`: its depth in the projector's frame), less the
/// primitive the hit lies on (`primitive[j]`; `usize::MAX`: a voxel): a ray leaving a convex
/// primitive's surface cannot re-enter it.
///
/// The shadow ray passes through the projector centre, so it maps to one projector pixel and
/// only those objects can block it.
#[inline(always)]
pub(crate) fn projector_masks<const N: usize>(
    rects: &[Option<Rect>],
    pu: &[f32; N],
    pv: &[f32; N],
    qz: &[f32; N],
    primitive: &[usize; N],
    out: &mut [ObjectMask; N],
) {
    masks_at(rects, pu, pv, out);
    for j in 0..N {
        let m = if qz[j] > 1e-3 {
            out[j]
        } else {
            ObjectMask::MAX
        };
        let own = if primitive[j] < 64 {
            1 << primitive[j]
        } else {
            0
        };
        out[j] = m & !own;
    }
}

/// Whether an object of the masks `pm`, `vm` lies between the hit whose shadow ray starts at
/// `so` and the projector.
#[inline]
fn occluded(ctx: &Ctx<'_>, so: &Vector3<f32>, pm: ObjectMask, vm: ObjectMask) -> bool {
    ctx.scene
        .occluded_masked(so, &(ctx.projector - so), 0.0, 1.0, pm, vm)
}

/// Whether the projector lights the hit whose shadow ray starts at `so` (world) and meets the
/// projector's image plane at `(pu, pv)`, at depth `qz` in the projector's frame, the hit
/// lying on primitive `primitive` (`usize::MAX`: a voxel): one lane of [`projector_masks`],
/// then the shadow ray where some object may block it.
#[inline]
pub(crate) fn lit_by_projector(
    ctx: &Ctx<'_>,
    so: &Vector3<f32>,
    qz: f32,
    pu: f32,
    pv: f32,
    primitive: usize,
) -> bool {
    let (mut pm, mut vm) = ([0], [0]);
    projector_masks(&ctx.proj_prims, &[pu], &[pv], &[qz], &[primitive], &mut pm);
    projector_masks(&ctx.proj_vols, &[pu], &[pv], &[qz], &[usize::MAX], &mut vm);
    (pm[0] == 0 && vm[0] == 0) || !occluded(ctx, so, pm[0], vm[0])
}

fn lane3(a: &[Lanes; 3], j: usize) -> Vector3<f32> {
    Vector3::new(a[0][j], a[1][j], a[2][j])
}
