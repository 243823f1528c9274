//! The reference shader: each pixel from its primary ray to its depth noise before the next,
//! testing every object's image rectangle at every pixel. [`crate::shade`] must give the same
//! frames bit for bit (tested); [`crate::render::render_per_pixel`] runs this one.

use crate::hash::PixelRng;
use crate::render::{BACKGROUND_RGB, Ctx, MAX_DEPTH_M, MIN_DEPTH_M, Px, RenderStats, mask_at};
use crate::sensor::Dropout;
use crate::shade::texture;
use crate::world::{Hit, ObjectMask};
use nalgebra::Vector3;

pub(crate) fn render_rows(ctx: &Ctx<'_>, row0: usize, px: &mut Px<'_>, st: &mut RenderStats) {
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
                px.exact[i] = f32::NAN;
                px.depth[i] = f32::NAN;
                px.color[i] = BACKGROUND_RGB;
                px.label[i] = 0;
                continue;
            };
            px.depth[i] = f32::NAN;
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
