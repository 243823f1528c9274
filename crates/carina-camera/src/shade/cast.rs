//! The primary rays of a chunk: [`RenderScene::cast_masked`] for every lane, found primitive by
//! primitive over all the lanes. A box's slab test runs over every lane at once
//! ([`crate::primitives::BoxSlab::enter_lanes`]); the other shapes, and the volumes of the
//! rays whose image rectangle holds one, ray by ray. The hits are written straight into the
//! chunk's lanes.

use super::{CHUNK, Chunk, Lanes};
use crate::render::Ctx;
use crate::world::{ObjectMask, RenderScene, tested};
use nalgebra::Vector3;

impl Chunk {
    /// Casts the chunk's `n ≤ CHUNK` rays from the camera along `(d[0][j], d[1][j], d[2][j])`,
    /// with object masks `prim_masks[j]`, `vol_masks[j]`, over `(t_min, t_max)`; `pixel0` is
    /// the image index of lane 0.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn cast(
        &mut self,
        ctx: &Ctx<'_>,
        pixel0: u64,
        d: &[Lanes; 3],
        n: usize,
        t_min: f32,
        t_max: f32,
        prim_masks: &[ObjectMask],
        vol_masks: &[ObjectMask],
    ) {
        const NON_BOX: u32 = u32::MAX;
        let scene: &RenderScene = ctx.scene;
        let o = &ctx.o;
        let n = n.min(CHUNK).min(prim_masks.len()).min(vol_masks.len());
        self.len = n;
        self.hit = [false; CHUNK];
        self.d = *d;
        for (j, p) in self.pixel.iter_mut().enumerate() {
            *p = pixel0 + j as u64;
        }
        let dir = |j: usize| Vector3::new(d[0][j], d[1][j], d[2][j]);
        let mut best_t = [t_max; CHUNK];
        let mut prim = [u32::MAX; CHUNK];
        let mut face = [0u32; CHUNK];
        let mut other_n = [[0.0f32; 3]; CHUNK];
        let mut test = [false; CHUNK];
        for (i, p) in scene.compiled().iter().enumerate() {
            for (j, t) in test.iter_mut().enumerate().take(n) {
                *t = tested(prim_masks[j], i);
            }
            match ctx.slabs.get(i).copied().flatten() {
                Some(slab) => {
                    slab.enter_lanes(i as u32, &test, d, t_min, &mut best_t, &mut prim, &mut face)
                }
                None => {
                    for j in (0..n).filter(|&j| test[j]) {
                        if let Some((t, nrm)) = p.intersect(o, &dir(j), t_min, best_t[j]) {
                            best_t[j] = t;
                            prim[j] = i as u32;
                            face[j] = NON_BOX;
                            other_n[j] = [nrm.x, nrm.y, nrm.z];
                        }
                    }
                }
            }
        }
        // The hit records of the primitive hits, primitive by primitive over all the lanes
        // (branch-free: each lane keeps what it had unless the primitive is its own).
        let pal = &ctx.palette;
        self.t = best_t;
        for (i, p) in scene.compiled().iter().enumerate() {
            let id = i as u32;
            let s = p.surface;
            let c = super::code(s);
            let (albedo, amplitude) = (pal.albedo[c], pal.texture_amplitude[c]);
            let (wet, tissue, label) = (pal.wet[c], pal.tissue[c], pal.label[c]);
            let (frame, normals) = (p.frame(), p.box_normals());
            // Analytic objects: 10 µm (`Hit::shadow_bias_m` without a voxel size).
            let bias = crate::world::PRIMITIVE_SHADOW_BIAS_M;
            for j in 0..CHUNK {
                let mine = prim[j] == id;
                let t = best_t[j];
                let hit_m = [o.x + d[0][j] * t, o.y + d[1][j] * t, o.z + d[2][j] * t];
                let tex_m = frame.local_point(hit_m);
                let box_n = normals[face[j] as usize % 6];
                let other = other_n[j];
                for a in 0..3 {
                    let nrm = if face[j] == NON_BOX {
                        other[a]
                    } else {
                        box_n[a]
                    };
                    self.tex_m[a][j] = if mine { tex_m[a] } else { self.tex_m[a][j] };
                    self.n[a][j] = if mine { nrm } else { self.n[a][j] };
                    self.albedo[a][j] = if mine { albedo[a] } else { self.albedo[a][j] };
                }
                self.hit[j] |= mine;
                self.surface[j] = if mine { s } else { self.surface[j] };
                self.amplitude[j] = if mine { amplitude } else { self.amplitude[j] };
                self.wet[j] = if mine { wet } else { self.wet[j] };
                self.tissue[j] = if mine { tissue } else { self.tissue[j] };
                self.label[j] = if mine { label } else { self.label[j] };
                self.primitive[j] = if mine { i } else { self.primitive[j] };
                self.bias[j] = if mine { bias } else { self.bias[j] };
            }
        }
        // The few rays whose image rectangle holds a volume: the volumes, ray by ray.
        for j in 0..n {
            if scene.tests_a_volume(vol_masks[j]) {
                let hit = (prim[j] != u32::MAX).then(|| {
                    let i = prim[j] as usize;
                    (i, self.n_at(j))
                });
                let h = scene.finish_cast(o, &dir(j), t_min, best_t[j], hit, vol_masks[j]);
                self.set_hit(pal, j, h);
            }
        }
    }
}
