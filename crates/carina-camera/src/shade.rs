//! Shading of one chunk of a row's hits, stage by stage over the chunk's pixels:
//!
//! 1. **Geometry** of every hit (surface point, normal turned toward the camera, projector
//!    direction, shadow-ray origin, projector pixel, view direction, the two cosines): plain
//!    arithmetic over arrays, in a loop of fixed length that the compiler vectorizes.
//! 2. **Shadow rays**, **texture** and the **pixel streams**, each in a loop of its own: short,
//!    independent iterations that the processor overlaps, where one long chain per pixel made
//!    every step wait on the one before.
//! 3. **Colour and dropouts**, one pixel at a time, and the uniform draw behind the depth noise.
//! 4. **Depth noise** of the measured points (the inverse normal CDF), vectorized again; the
//!    4.8 % of draws in the tails take the scalar path.
//!
//! Every value is computed by the same operations in the same order as a shader that takes one
//! pixel from start to end, so frames are the same bits; only the order of the work differs.

use crate::hash::{
    PixelRng, grain3, in_central_region, inverse_normal_cdf, inverse_normal_cdf_central,
    value_noise3,
};
use crate::material::Surface;
use crate::render::{Ctx, Px, RenderStats, mask_at};
use crate::sensor::Dropout;
use crate::world::{Hit, ObjectMask};
use nalgebra::Vector3;

/// Pixels shaded together.
pub(crate) const CHUNK: usize = 64;
/// Texture seed: textures are fixed to the objects (their own frame), not to the capture.
const TEXTURE_SEED: u64 = 0x7e47_c0de;

type Lanes = [f32; CHUNK];

/// One chunk of consecutive pixels of a row: the primary hits, then the stages' results.
pub(crate) struct Chunk {
    len: usize,
    hit: [bool; CHUNK],
    surface: [Surface; CHUNK],
    primitive: [usize; CHUNK],
    tex_m: [[f32; 3]; CHUNK],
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
    lit: [bool; CHUNK],
    tex: Lanes,
    rng: [PixelRng; CHUNK],
    grain: Lanes,
    noise_p: [f64; CHUNK],
    measured: [bool; CHUNK],
}

impl Chunk {
    /// An empty chunk (on the heap: it is a few tens of kilobytes).
    pub(crate) fn new() -> Box<Self> {
        let z = [0.0f32; CHUNK];
        Box::new(Self {
            len: 0,
            hit: [false; CHUNK],
            surface: [Surface::None; CHUNK],
            primitive: [usize::MAX; CHUNK],
            tex_m: [[0.0; 3]; CHUNK],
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
            lit: [false; CHUNK],
            tex: z,
            rng: [PixelRng::new(0, 0); CHUNK],
            grain: z,
            noise_p: [0.5; CHUNK],
            measured: [false; CHUNK],
        })
    }

    /// Starts a new chunk.
    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }

    /// Adds the next pixel: its ray direction `d`, its primary hit and its index in the image.
    pub(crate) fn push(&mut self, d: &Vector3<f32>, hit: Option<Hit>, pixel: u64) {
        let j = self.len;
        debug_assert!(j < CHUNK, "chunk full");
        for a in 0..3 {
            self.d[a][j] = d[a];
        }
        self.hit[j] = hit.is_some();
        if let Some(h) = &hit {
            self.surface[j] = h.surface;
            self.primitive[j] = h.primitive;
            self.tex_m[j] = h.tex_m;
            self.t[j] = h.t;
            for a in 0..3 {
                self.n[a][j] = h.normal[a];
            }
            self.bias[j] = h.shadow_bias_m();
        } else {
            self.surface[j] = Surface::None;
        }
        self.pixel[j] = pixel;
        self.len += 1;
    }

    /// Shades the chunk into `px` from index `i0` (the chunk's first pixel in the band).
    pub(crate) fn shade(
        &mut self,
        ctx: &Ctx<'_>,
        px: &mut Px<'_>,
        i0: usize,
        st: &mut RenderStats,
    ) {
        self.geometry(ctx);
        self.shadows(ctx, st);
        for j in 0..self.len {
            self.tex[j] = texture(self.surface[j], self.tex_m[j]);
        }
        for j in 0..self.len {
            let mut rng = PixelRng::new(ctx.seed, self.pixel[j]);
            self.grain[j] = (rng.uniform() - 0.5) * 0.012;
            self.rng[j] = rng;
        }
        for j in 0..self.len {
            self.decide(ctx, j, px, i0 + j, st);
        }
        if ctx.sensor.enabled {
            self.depth_noise(ctx, px, i0);
        }
    }

    /// Stage 1 (vectorized): the geometry of every lane (misses compute unused values).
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

    /// Stage 2: whether the projector lights each hit (its shadow ray).
    fn shadows(&mut self, ctx: &Ctx<'_>, st: &mut RenderStats) {
        for j in 0..self.len {
            if !self.hit[j] {
                continue;
            }
            st.rays += 1;
            self.lit[j] = lit_by_projector(
                ctx,
                &lane3(&self.so, j),
                self.qz[j],
                self.pu[j],
                self.pv[j],
                self.primitive[j],
            );
        }
    }

    /// Stage 3: colour, dropout and (for a measured point) the noise draw of lane `j`, written
    /// to pixel `i` of `px`.
    fn decide(&mut self, ctx: &Ctx<'_>, j: usize, px: &mut Px<'_>, i: usize, st: &mut RenderStats) {
        self.measured[j] = false;
        if !self.hit[j] {
            px.miss(i);
            return;
        }
        st.hit_pixels += 1;
        let sf = Surfel {
            surface: self.surface[j],
            lit: self.lit[j],
            n: lane3(&self.n, j),
            l: lane3(&self.l, j),
            view: lane3(&self.view, j),
            cos_v: self.cos_v[j],
            cos_l: self.cos_l[j],
            tex: self.tex[j],
            grain: self.grain[j],
        };
        let t = self.t[j];
        px.exact[i] = t;
        px.label[i] = sf.surface.label() as u8;
        px.color[i] = sf.colour(&ctx.srgb);
        if !ctx.sensor.enabled {
            px.depth[i] = t;
            st.valid_points += 1;
            return;
        }
        px.depth[i] = f32::NAN;
        let mut rng = self.rng[j];
        let dropout = sf.dropout(ctx, &mut rng);
        if dropout.is_none() {
            self.noise_p[j] = rng.normal_p();
            self.measured[j] = true;
        }
        st.count(dropout);
    }

    /// Stage 4: `z' = z + σ(z)·ε` for the measured lanes (`ε` from each lane's noise draw).
    fn depth_noise(&mut self, ctx: &Ctx<'_>, px: &mut Px<'_>, i0: usize) {
        let mut eps = [0.0f64; CHUNK];
        for (e, &p) in eps.iter_mut().zip(&self.noise_p) {
            *e = inverse_normal_cdf_central(p);
        }
        for (j, &central) in eps.iter().enumerate().take(self.len) {
            if !self.measured[j] {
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

/// Whether the projector lights the hit whose shadow ray starts at `so` (world) and meets
/// the projector's image plane at `(pu, pv)` (`qz`: its depth in the projector's frame), the
/// hit lying on primitive `primitive` (`usize::MAX`: a voxel).
///
/// The shadow ray passes through the projector centre: it maps to one projector pixel, so only
/// objects whose projector-space rectangle holds that pixel can block it. A ray leaving a
/// convex primitive's surface cannot re-enter it.
#[inline]
pub(crate) fn lit_by_projector(
    ctx: &Ctx<'_>,
    so: &Vector3<f32>,
    qz: f32,
    pu: f32,
    pv: f32,
    primitive: usize,
) -> bool {
    let (pm, vm) = if qz > 1e-3 {
        (
            mask_at(&ctx.proj_prims, pu, pv),
            mask_at(&ctx.proj_vols, pu, pv),
        )
    } else {
        (ObjectMask::MAX, ObjectMask::MAX)
    };
    let pm = if primitive < 64 {
        pm & !(1 << primitive)
    } else {
        pm
    };
    (pm == 0 && vm == 0)
        || !ctx
            .scene
            .occluded_masked(so, &(ctx.projector - so), 0.0, 1.0, pm, vm)
}

fn lane3(a: &[Lanes; 3], j: usize) -> Vector3<f32> {
    Vector3::new(a[0][j], a[1][j], a[2][j])
}

/// A hit as the colour and the sensor model see it.
pub(crate) struct Surfel {
    pub(crate) surface: Surface,
    /// The projector lights it (its shadow ray is free).
    pub(crate) lit: bool,
    /// Unit normal turned toward the camera.
    pub(crate) n: Vector3<f32>,
    /// Unit direction to the projector.
    pub(crate) l: Vector3<f32>,
    /// Unit direction to the camera.
    pub(crate) view: Vector3<f32>,
    pub(crate) cos_v: f32,
    pub(crate) cos_l: f32,
    /// Texture brightness factor ([`texture`]).
    pub(crate) tex: f32,
    /// Colour grain (the pixel stream's first draw).
    pub(crate) grain: f32,
}

impl Surfel {
    /// Colour: textured albedo, Lambert from the projector, Blinn-Phong on wet tissue.
    #[inline]
    pub(crate) fn colour(&self, srgb: &[u8]) -> [u8; 3] {
        let s = self.surface;
        let diffuse = if self.lit { self.cos_l.max(0.0) } else { 0.0 };
        let light = 0.22 + 0.78 * diffuse;
        let mut spec = 0.0;
        if self.lit && s.is_wet() {
            let hv = (self.l + self.view).normalize();
            let mut c = self.n.dot(&hv).max(0.0);
            for _ in 0..6 {
                c *= c;
            }
            spec = 0.35 * c;
        }
        let alb = s.albedo();
        let mut rgb = [0u8; 3];
        for c in 0..3 {
            let lin = (alb[c] * self.tex * light + spec + self.grain).clamp(0.0, 1.0);
            rgb[c] = srgb[(lin * 4095.0) as usize];
        }
        rgb
    }

    /// Why the sensor measures no point here, if it does not (the sensor model's steps 1–4);
    /// draws from `rng` only where the model needs a random decision.
    #[inline]
    pub(crate) fn dropout(&self, ctx: &Ctx<'_>, rng: &mut PixelRng) -> Option<Dropout> {
        let pr = &ctx.sensor.params;
        let s = self.surface;
        if !self.lit {
            Some(Dropout::Shadow)
        } else if f64::from(self.cos_v) < pr.grazing_min_cos
            || f64::from(self.cos_l) < pr.grazing_min_cos
        {
            Some(Dropout::Grazing)
        } else if s.is_wet()
            && (self.n * (2.0 * self.cos_l) - self.l).dot(&self.view) > ctx.cos_spec
            && f64::from(rng.uniform()) < pr.specular_dropout_prob
        {
            Some(Dropout::Specular)
        } else if s.is_wet() && f64::from(rng.uniform()) < pr.speckle_dropout_prob {
            Some(Dropout::Speckle)
        } else {
            None
        }
    }
}

/// Brightness factor of a surface's texture at `tex_m` (object frame, m).
#[inline]
pub(crate) fn texture(s: Surface, tex_m: [f32; 3]) -> f32 {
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
