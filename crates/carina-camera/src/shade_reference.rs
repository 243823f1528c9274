//! The reference shader: each pixel from its primary ray to its depth noise before the next,
//! testing every object's image rectangle at every pixel. [`crate::shade`] must give the same
//! frames bit for bit (tested); [`crate::render::render_per_pixel`] runs this one.

use crate::hash::{inverse_normal_cdf, pixel_draws};
use crate::render::{Ctx, MAX_DEPTH_M, MIN_DEPTH_M, PrimaryRays, Px, RenderStats, mask_at};
use crate::sensor::Outcome;
use crate::shade::{Surfel, grain, lit_by_projector, texture};
use crate::world::Hit;
use nalgebra::Vector3;

/// Renders rows `row0..` of `px`, one pixel at a time.
pub(crate) fn render_rows(ctx: &Ctx<'_>, row0: usize, px: &mut Px<'_>, st: &mut RenderStats) {
    let w = ctx.k.width_px as usize;
    let rows = px.depth.len() / w;
    let rays = PrimaryRays::new(ctx);
    for r in 0..rows {
        let v = row0 + r;
        let base = rays.row_base(v);
        for u in 0..w {
            let d = rays.dir(u, &base);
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
                px.miss(i);
                continue;
            };
            px.depth[i] = f32::NAN;
            st.hit_pixels += 1;
            let (rgb, outcome, z) = shade(ctx, &d, &hit, pixel, st);
            px.exact[i] = hit.t;
            px.label[i] = hit.surface.label() as u8;
            px.color[i] = rgb;
            if outcome == Outcome::Measured {
                px.depth[i] = z;
            }
            st.count(outcome);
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
) -> ([u8; 3], Outcome, f32) {
    let p = ctx.o + d * hit.t;
    let mut n = hit.normal;
    if n.dot(d) > 0.0 {
        n = -n;
    }
    let to_proj = ctx.projector - p;
    let dist = to_proj.norm();
    let l = to_proj / dist;
    let so = p + n * hit.shadow_bias_m();
    st.rays += 1;
    let q = ctx.proj_rot_t * (so - ctx.projector);
    let pu = ctx.k.fx_px as f32 * q.x / q.z + ctx.k.cx_px as f32;
    let pv = ctx.k.fy_px as f32 * q.y / q.z + ctx.k.cy_px as f32;
    let lit = lit_by_projector(ctx, &so, q.z, pu, pv, hit.primitive);
    let view = -d / d.norm();
    let draws = pixel_draws(ctx.seed, pixel);
    let sf = Surfel {
        lit,
        n,
        l,
        view,
        cos_v: n.dot(&view),
        cos_l: n.dot(&l),
        tex: texture(hit.surface, hit.tex_m),
        grain: grain(draws[0]),
    };
    let (s, wet) = (hit.surface, hit.surface.is_wet());
    let rgb = ctx.palette.encode(sf.linear_colour(s.albedo(), wet));
    if !ctx.sensor.enabled {
        return (rgb, Outcome::Measured, hit.t);
    }
    let (outcome, p) = sf.sense(ctx, wet, &draws);
    let z = f64::from(hit.t);
    let noisy = z + ctx.sensor.depth_std_m(z) * inverse_normal_cdf(p);
    (rgb, outcome, noisy as f32)
}
