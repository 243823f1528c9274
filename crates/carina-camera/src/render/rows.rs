//! The rows of one band with the staged shader ([`crate::shade`]): each row's object masks,
//! then its chunks of 64 pixels cast and shaded; compiled for each instruction set of
//! [`Simd`] and chosen at run time.

use super::{Ctx, MAX_DEPTH_M, MIN_DEPTH_M, PrimaryRays, Px, Rect, RenderStats};
use crate::shade::{CHUNK, Chunk};
use crate::simd::Simd;
use crate::world::ObjectMask;

/// Renders rows `row0..` of `px` with the staged shader compiled for `simd` (the baseline
/// where this CPU lacks it).
pub(super) fn render_rows(
    ctx: &Ctx<'_>,
    row0: usize,
    px: &mut Px<'_>,
    st: &mut RenderStats,
    simd: Simd,
) {
    #[cfg(target_arch = "x86_64")]
    if simd != Simd::Baseline && simd.is_available() {
        // SAFETY: the one precondition of calling a `#[target_feature]` function is that the
        // CPU has those features, which `is_available` has just checked.
        #[allow(unsafe_code)]
        unsafe {
            match simd {
                Simd::Avx512 => render_rows_avx512(ctx, row0, px, st),
                _ => render_rows_avx2(ctx, row0, px, st),
            }
        }
        return;
    }
    let _ = simd;
    render_rows_body(ctx, row0, px, st)
}

/// [`render_rows_body`] compiled for AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,avx2")]
fn render_rows_avx512(ctx: &Ctx<'_>, row0: usize, px: &mut Px<'_>, st: &mut RenderStats) {
    render_rows_body(ctx, row0, px, st)
}

/// [`render_rows_body`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn render_rows_avx2(ctx: &Ctx<'_>, row0: usize, px: &mut Px<'_>, st: &mut RenderStats) {
    render_rows_body(ctx, row0, px, st)
}

#[inline(always)]
fn render_rows_body(ctx: &Ctx<'_>, row0: usize, px: &mut Px<'_>, st: &mut RenderStats) {
    let w = ctx.k.width_px as usize;
    let rows = px.depth.len() / w;
    let rays = PrimaryRays::new(ctx);
    let (mut pms, mut vms) = (vec![0; w], vec![0; w]);
    let mut chunk = Chunk::new();
    let mut ds = [[0.0f32; CHUNK]; 3];
    for r in 0..rows {
        let v = row0 + r;
        let base = rays.row_base(v);
        row_masks(&ctx.cam_prims, v as f32, &mut pms);
        row_masks(&ctx.cam_vols, v as f32, &mut vms);
        for u0 in (0..w).step_by(CHUNK) {
            let u1 = (u0 + CHUNK).min(w);
            let m = u1 - u0;
            for (j, u) in (u0..u1).enumerate() {
                let d = rays.dir(u, &base);
                (ds[0][j], ds[1][j], ds[2][j]) = (d.x, d.y, d.z);
            }
            st.rays += m as u64;
            chunk.cast(
                ctx,
                (v * w + u0) as u64,
                &ds,
                m,
                MIN_DEPTH_M,
                MAX_DEPTH_M,
                &pms[u0..u1],
                &vms[u0..u1],
            );
            chunk.shade(ctx, px, r * w + u0, st);
        }
    }
}

/// [`mask_at`] for every pixel `u` of row `v` at once (`out[u]`): the same bits, set by
/// filling each rectangle's span of pixels instead of testing every rectangle at every pixel.
fn row_masks(rects: &[Option<Rect>], v: f32, out: &mut [ObjectMask]) {
    let mut always: ObjectMask = if rects.len() > 64 {
        ObjectMask::MAX << 63
    } else {
        0
    };
    for (i, r) in rects.iter().enumerate().take(64) {
        if r.is_none() {
            always |= 1 << i;
        }
    }
    out.fill(always);
    let last = out.len().saturating_sub(1) as f32;
    for (i, r) in rects.iter().enumerate().take(64) {
        let Some(r) = r else { continue };
        // NaN-safe: a rectangle with a NaN bound holds no pixel, as in `mask_at`.
        if !(v >= r.v0 && v <= r.v1 && r.u0 <= r.u1) {
            continue;
        }
        // For integral u: u ≥ u0 ⇔ u ≥ ⌈u0⌉, and u ≤ u1 ⇔ u ≤ ⌊u1⌋.
        let (lo, hi) = (r.u0.ceil().max(0.0), r.u1.floor().min(last));
        if lo <= hi {
            for m in &mut out[lo as usize..=hi as usize] {
                *m |= 1 << i;
            }
        }
    }
}
