//! What a hit looks like: the per-surface look the shader reads ([`Palette`]), the colour
//! and the sensor outcome of one hit ([`Surfel`]) and the surfaces' textures, shared by the
//! staged shader and the reference shader.

use crate::hash::{PIXEL_DRAWS, grain3, normal_p, value_noise3};
use crate::material::Surface;
use crate::render::Ctx;
use crate::sensor::Outcome;
use nalgebra::Vector3;

/// Texture seed: textures are fixed to the objects (their own frame), not to the capture.
const TEXTURE_SEED: u64 = 0x7e47_c0de;
/// Surface codes ([`Surface`] as `u8`).
const SURFACES: usize = 9;

/// What the shader looks up per surface code, and the sRGB encoding.
pub(crate) struct Palette {
    pub(crate) albedo: [[f32; 3]; SURFACES],
    pub(crate) texture_amplitude: [f32; SURFACES],
    pub(crate) wet: [bool; SURFACES],
    pub(crate) tissue: [bool; SURFACES],
    pub(crate) label: [u8; SURFACES],
    /// sRGB 8-bit value of linear intensity `i / 4095`.
    srgb: [u8; 4096],
}

/// The one palette: the looks are fixed, so it is built once, on the first render.
static PALETTE: std::sync::LazyLock<Palette> = std::sync::LazyLock::new(Palette::new);

impl Palette {
    /// The palette every render reads.
    pub(crate) fn get() -> &'static Palette {
        &PALETTE
    }

    fn new() -> Self {
        let all = (0..SURFACES as u8).map(Surface::from_code);
        let mut p = Self {
            albedo: [[0.0; 3]; SURFACES],
            texture_amplitude: [0.0; SURFACES],
            wet: [false; SURFACES],
            tissue: [false; SURFACES],
            label: [0; SURFACES],
            srgb: [0; 4096],
        };
        for (c, s) in all.enumerate() {
            p.albedo[c] = s.albedo();
            p.texture_amplitude[c] = s.texture_amplitude();
            p.wet[c] = s.is_wet();
            p.tissue[c] = s.is_tissue();
            p.label[c] = s.label() as u8;
        }
        for (i, v) in p.srgb.iter_mut().enumerate() {
            *v = ((i as f32 / 4095.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8;
        }
        p
    }

    /// The sRGB 8-bit colour of linear colour `lin` (in `[0, 1]`).
    #[inline(always)]
    pub(crate) fn encode(&self, lin: [f32; 3]) -> [u8; 3] {
        let enc = |v: f32| self.srgb[((v * 4095.0) as usize).min(4095)];
        [enc(lin[0]), enc(lin[1]), enc(lin[2])]
    }
}

#[inline(always)]
pub(crate) fn code(s: Surface) -> usize {
    (s as usize).min(SURFACES - 1)
}

/// A hit as the colour and the sensor model see it.
pub(crate) struct Surfel {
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
    /// Linear colour (in `[0, 1]`): textured `albedo`, Lambert from the projector,
    /// Blinn-Phong on `wet` tissue. Branch-free: the highlight is computed everywhere and kept
    /// where it applies.
    #[inline(always)]
    pub(crate) fn linear_colour(&self, albedo: [f32; 3], wet: bool) -> [f32; 3] {
        let diffuse = if self.lit { self.cos_l.max(0.0) } else { 0.0 };
        let light = 0.22 + 0.78 * diffuse;
        let hv = (self.l + self.view).normalize();
        let mut h = self.n.dot(&hv).max(0.0);
        for _ in 0..6 {
            h *= h;
        }
        let spec = if self.lit & wet { 0.35 * h } else { 0.0 };
        let lin = |a: f32| (a * self.tex * light + spec + self.grain).clamp(0.0, 1.0);
        [lin(albedo[0]), lin(albedo[1]), lin(albedo[2])]
    }

    /// What the sensor makes of the hit (the sensor model's steps 1–4, tested in that order;
    /// `wet`: the surface is wet tissue),
    /// and the probability its depth noise inverts, from the pixel stream's `draws`:
    /// `draws[0]` is the colour grain's; the specular decision (wet tissue in the mirror
    /// cone), the speckle decision (wet tissue) and the noise take the next ones, in that
    /// order, each only where the model needs it.
    #[inline(always)]
    pub(crate) fn sense(
        &self,
        ctx: &Ctx<'_>,
        wet: bool,
        draws: &[f32; PIXEL_DRAWS],
    ) -> (Outcome, f64) {
        let pr = &ctx.sensor.params;
        let grazing = (f64::from(self.cos_v) < pr.grazing_min_cos)
            | (f64::from(self.cos_l) < pr.grazing_min_cos);
        let cone = wet & ((self.n * (2.0 * self.cos_l) - self.l).dot(&self.view) > ctx.cos_spec);
        let specular = cone & (f64::from(draws[1]) < pr.specular_dropout_prob);
        let speckle_draw = if cone { draws[2] } else { draws[1] };
        let speckle = wet & (f64::from(speckle_draw) < pr.speckle_dropout_prob);
        let noise_draw = match (wet, cone) {
            (false, _) => draws[1],
            (true, false) => draws[2],
            (true, true) => draws[3],
        };
        let outcome = if !self.lit {
            Outcome::Shadow
        } else if grazing {
            Outcome::Grazing
        } else if specular {
            Outcome::Specular
        } else if speckle {
            Outcome::Speckle
        } else {
            Outcome::Measured
        };
        (outcome, normal_p(noise_draw))
    }
}

/// The colour grain of a pixel stream's first draw `u`.
#[inline(always)]
pub(crate) fn grain(u: f32) -> f32 {
    (u - 0.5) * 0.012
}

/// Brightness factor of a texture value `t` in `[0, 1)` with amplitude `amplitude`.
#[inline(always)]
pub(crate) fn brightness(amplitude: f32, t: f32) -> f32 {
    1.0 + amplitude * (2.0 * t - 1.0)
}

/// The analytic objects' texture value at `tex_m` (object frame, m): a grain of 1.5 mm cells.
#[inline(always)]
pub(crate) fn object_grain(s: Surface, tex_m: [f32; 3]) -> f32 {
    grain3(
        [tex_m[0] / 0.0015, tex_m[1] / 0.0015, tex_m[2] / 0.0015],
        TEXTURE_SEED ^ s as u64,
    )
}

/// The tissue's texture value at `tex_m` (m): two octaves of value noise, 1.2 and 0.3 mm.
#[inline]
pub(crate) fn tissue_noise(s: Surface, tex_m: [f32; 3]) -> f32 {
    let q = |k: f32| [tex_m[0] * k, tex_m[1] * k, tex_m[2] * k];
    0.65 * value_noise3(q(1.0 / 0.0012), TEXTURE_SEED ^ s as u64)
        + 0.35 * value_noise3(q(1.0 / 0.0003), TEXTURE_SEED ^ 0x55)
}

/// Brightness factor of a surface's texture at `tex_m` (object frame, m).
#[inline]
pub(crate) fn texture(s: Surface, tex_m: [f32; 3]) -> f32 {
    let t = if s.is_tissue() {
        tissue_noise(s, tex_m)
    } else {
        object_grain(s, tex_m)
    };
    brightness(s.texture_amplitude(), t)
}
