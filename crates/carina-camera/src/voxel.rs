//! Ray casting through voxel volumes: a two-level DDA (Amanatides & Woo).
//!
//! The fine grid holds one surface code per voxel. A coarse grid of 8 × 8 × 8-voxel bricks
//! stores whether a brick holds any tissue; the ray walks bricks first and runs the exact voxel
//! DDA only inside occupied bricks, after clipping to the volume's box. Parameters `t` are
//! shared with the caller's ray (`o + t·d`, `d` not normalized), so hit depths stay exact.
//! Cell boundaries are recomputed from the cell index at every step (no accumulated drift).

use crate::hash::floor_i32;
use crate::material::Surface;
use carina_core::Pose;
use nalgebra::{Matrix3, Point3, Vector3};

/// Edge of a coarse brick (voxels).
pub const BRICK: i32 = 8;
/// Half-width (voxels) of the box whose occupancy gradient gives the shading normal.
pub const NORMAL_RADIUS: i32 = 4;

/// Summed-volume table: entry `(x, y, z)` counts occupied voxels in `[0, x) × [0, y) × [0, z)`.
///
/// Built separably (prefix sums along x, then y, then z): the same integers as the 3-D
/// inclusion–exclusion recurrence, in three streaming passes the compiler vectorizes.
fn summed_volume(dims: &[i32; 3], data: &[u8]) -> Vec<u32> {
    let (nx, ny, nz) = (dims[0] as usize, dims[1] as usize, dims[2] as usize);
    let (sx, sy) = (nx + 1, ny + 1);
    let slice = sx * sy;
    let mut sat = vec![0u32; slice * (nz + 1)];
    // Rows: prefix along x of each voxel row, stored at (y + 1, z + 1).
    for z in 0..nz {
        for y in 0..ny {
            let src = &data[(z * ny + y) * nx..][..nx];
            let dst = &mut sat[(z + 1) * slice + (y + 1) * sx..][..sx];
            let mut acc = 0u32;
            dst[0] = 0;
            for (d, &v) in dst[1..].iter_mut().zip(src) {
                acc += u32::from(v != 0);
                *d = acc;
            }
        }
    }
    // Along y within each slice, then along z across slices.
    for z in 1..=nz {
        let s = &mut sat[z * slice..][..slice];
        for y in 1..sy {
            let (prev, cur) = s.split_at_mut(y * sx);
            for (c, p) in cur[..sx].iter_mut().zip(&prev[(y - 1) * sx..]) {
                *c += *p;
            }
        }
    }
    for z in 1..=nz {
        let (prev, cur) = sat.split_at_mut(z * slice);
        for (c, p) in cur[..slice].iter_mut().zip(&prev[(z - 1) * slice..]) {
            *c += *p;
        }
    }
    sat
}

/// The inclusion–exclusion recurrence the table was first built with (the reference).
#[cfg(test)]
fn summed_volume_reference(dims: &[i32; 3], data: &[u8]) -> Vec<u32> {
    let (nx, ny, nz) = (dims[0] as usize, dims[1] as usize, dims[2] as usize);
    let (sx, sy) = (nx + 1, ny + 1);
    let mut sat = vec![0u32; sx * sy * (nz + 1)];
    let at = |x: usize, y: usize, z: usize| (z * sy + y) * sx + x;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let v = i64::from(data[(z * ny + y) * nx + x] != 0);
                let s = v
                    + i64::from(sat[at(x, y + 1, z + 1)])
                    + i64::from(sat[at(x + 1, y, z + 1)])
                    + i64::from(sat[at(x + 1, y + 1, z)])
                    - i64::from(sat[at(x, y, z + 1)])
                    - i64::from(sat[at(x, y + 1, z)])
                    - i64::from(sat[at(x + 1, y, z)])
                    + i64::from(sat[at(x, y, z)]);
                sat[at(x + 1, y + 1, z + 1)] = s as u32;
            }
        }
    }
    sat
}

/// A voxel volume the camera can ray-cast (implemented for `carina_tissue::VoxelGrid`).
pub trait VoxelVolume {
    /// `[nx, ny, nz]`.
    fn dims(&self) -> [usize; 3];
    /// Minimum corner of voxel `(0, 0, 0)` in the volume's frame (m).
    fn origin_m(&self) -> Point3<f64>;
    /// Voxel edge (m).
    fn voxel_size_m(&self) -> f64;
    /// Surface shown by voxel `(i, j, k)` (`Surface::None` for air).
    fn surface_at(&self, i: usize, j: usize, k: usize) -> Surface;
    /// The surface codes (`Surface as u8`) of all voxels in storage order
    /// `i + nx·(j + ny·k)`. The default asks [`VoxelVolume::surface_at`] voxel by voxel;
    /// implementations with a dense buffer override it with a bulk conversion.
    fn surface_codes(&self) -> Vec<u8> {
        let d = self.dims();
        let mut data = Vec::with_capacity(d[0] * d[1] * d[2]);
        for k in 0..d[2] {
            for j in 0..d[1] {
                for i in 0..d[0] {
                    data.push(self.surface_at(i, j, k) as u8);
                }
            }
        }
        data
    }
}

/// Surface code of every voxel byte (material bits → `Surface`).
const VOXEL_BYTE_TO_SURFACE: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut b = 0;
    while b < 256 {
        // Material codes 1..=4 (base, trachea, tumor, char) are the same numbers as the
        // matching surfaces; 0 and the unused codes 5..=7 are air.
        let m = (b & 7) as u8;
        t[b] = if m <= 4 { m } else { 0 };
        b += 1;
    }
    t
};

impl VoxelVolume for carina_tissue::VoxelGrid {
    fn dims(&self) -> [usize; 3] {
        carina_tissue::VoxelGrid::dims(self)
    }
    fn origin_m(&self) -> Point3<f64> {
        carina_tissue::VoxelGrid::origin_m(self)
    }
    fn voxel_size_m(&self) -> f64 {
        carina_tissue::VoxelGrid::voxel_size_m(self)
    }
    fn surface_at(&self, i: usize, j: usize, k: usize) -> Surface {
        Surface::from_material(self.material_at_index(i, j, k))
    }
    fn surface_codes(&self) -> Vec<u8> {
        self.voxels()
            .iter()
            .map(|v| VOXEL_BYTE_TO_SURFACE[v.0 as usize])
            .collect()
    }
}

/// A voxel hit: entry parameter, surface, voxel index and the entered face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct VoxelHit {
    pub(crate) t: f32,
    pub(crate) surface: Surface,
    pub(crate) ijk: [i32; 3],
    /// Outward normal of the entered face, world frame.
    pub(crate) face_normal: Vector3<f32>,
}

/// A voxel volume prepared for ray casting, placed in the world by `world_from_volume`.
#[derive(Debug, Clone)]
pub struct VoxelAccel {
    dims: [i32; 3],
    data: Vec<u8>,
    bdims: [i32; 3],
    bricks: Vec<u8>,
    /// Summed-volume table of occupancy, `(nx+1)·(ny+1)·(nz+1)` entries (for smooth normals).
    sat: Vec<u32>,
    /// Voxel coordinates from world: `v = A·p_world + b`.
    vox_from_world_rot: Matrix3<f32>,
    vox_from_world_t: Vector3<f32>,
    world_from_vol_rot: Matrix3<f32>,
    voxel_size_m: f64,
    origin_m: Point3<f64>,
    world_from_volume: Pose,
}

impl VoxelAccel {
    /// Copies `volume` (placed by `world_from_volume`) and builds the brick occupancy.
    pub fn new(volume: &dyn VoxelVolume, world_from_volume: &Pose) -> crate::Result<Self> {
        let d = volume.dims();
        let s = volume.voxel_size_m();
        if !(s.is_finite() && s > 0.0) || d.iter().any(|&n| n == 0 || n > 1 << 20) {
            return Err(crate::CameraError::invalid(
                "voxel volume",
                "dims/voxel_size_m",
                format!("bad grid {d:?} at {s} m"),
            ));
        }
        let data = volume.surface_codes();
        if data.len() != d[0] * d[1] * d[2] {
            return Err(crate::CameraError::invalid(
                "voxel volume",
                "surface_codes",
                format!("{} codes for a {d:?} grid", data.len()),
            ));
        }
        Ok(Self::from_codes(
            d,
            volume.origin_m(),
            s,
            data,
            world_from_volume,
        ))
    }

    /// Builds from a raw code buffer in storage order `i + nx·(j + ny·k)`.
    pub(crate) fn from_codes(
        d: [usize; 3],
        origin_m: Point3<f64>,
        s: f64,
        data: Vec<u8>,
        world_from_volume: &Pose,
    ) -> Self {
        let dims = [d[0] as i32, d[1] as i32, d[2] as i32];
        let bdims = [
            (dims[0] + BRICK - 1) / BRICK,
            (dims[1] + BRICK - 1) / BRICK,
            (dims[2] + BRICK - 1) / BRICK,
        ];
        let mut bricks = vec![0u8; (bdims[0] * bdims[1] * bdims[2]) as usize];
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                let row = ((k * dims[1] + j) * dims[0]) as usize;
                let b0 = ((k / BRICK) * bdims[1] + j / BRICK) * bdims[0];
                for (bi, run) in data[row..row + dims[0] as usize]
                    .chunks(BRICK as usize)
                    .enumerate()
                {
                    if run.iter().any(|&c| c != 0) {
                        bricks[b0 as usize + bi] = 1;
                    }
                }
            }
        }
        let sat = summed_volume(&dims, &data);
        let vol_from_world = world_from_volume.inverse();
        let rot: Matrix3<f64> = *vol_from_world.rotation.to_rotation_matrix().matrix();
        let a = rot / s;
        let b = (vol_from_world.translation.vector - origin_m.coords) / s;
        Self {
            dims,
            data,
            bdims,
            bricks,
            sat,
            vox_from_world_rot: a.cast(),
            vox_from_world_t: b.cast(),
            world_from_vol_rot: rot.transpose().cast(),
            voxel_size_m: s,
            origin_m,
            world_from_volume: *world_from_volume,
        }
    }

    /// Voxel coordinates of a world point.
    #[inline]
    pub(crate) fn to_voxel_coords(&self, p: &Vector3<f32>) -> Vector3<f32> {
        self.vox_from_world_rot * p + self.vox_from_world_t
    }

    /// Voxel edge (m).
    pub fn voxel_size_m(&self) -> f64 {
        self.voxel_size_m
    }

    /// `world_from_volume`.
    pub fn world_from_volume(&self) -> &Pose {
        &self.world_from_volume
    }

    /// Number of occupied (non-air) voxels.
    pub fn occupied_count(&self) -> usize {
        self.data.iter().filter(|c| **c != 0).count()
    }

    /// The 8 world-frame corners of the volume's box.
    pub fn world_corners(&self) -> [Point3<f64>; 8] {
        let s = self.voxel_size_m;
        let size = Vector3::new(
            self.dims[0] as f64 * s,
            self.dims[1] as f64 * s,
            self.dims[2] as f64 * s,
        );
        let mut out = [Point3::origin(); 8];
        for (c, o) in out.iter_mut().enumerate() {
            let p = self.origin_m
                + Vector3::new(
                    if c & 1 != 0 { size.x } else { 0.0 },
                    if c & 2 != 0 { size.y } else { 0.0 },
                    if c & 4 != 0 { size.z } else { 0.0 },
                );
            *o = self.world_from_volume * p;
        }
        out
    }

    #[inline]
    fn code(&self, i: i32, j: i32, k: i32) -> u8 {
        if i < 0 || j < 0 || k < 0 || i >= self.dims[0] || j >= self.dims[1] || k >= self.dims[2] {
            0
        } else {
            self.data[((k * self.dims[1] + j) * self.dims[0] + i) as usize]
        }
    }

    /// Surface at voxel `(i, j, k)` (`None` outside).
    pub fn surface_at(&self, i: i32, j: i32, k: i32) -> Surface {
        Surface::from_code(self.code(i, j, k))
    }

    /// Occupied voxels in `[lo, hi)` (clamped to the grid; outside counts as air).
    #[inline]
    fn box_count(&self, lo: [i32; 3], hi: [i32; 3]) -> i64 {
        let c = |a: usize, v: i32| v.clamp(0, self.dims[a]) as usize;
        let (x0, y0, z0, x1, y1, z1) = (
            c(0, lo[0]),
            c(1, lo[1]),
            c(2, lo[2]),
            c(0, hi[0]),
            c(1, hi[1]),
            c(2, hi[2]),
        );
        if x0 >= x1 || y0 >= y1 || z0 >= z1 {
            return 0;
        }
        let (sx, sy) = (self.dims[0] as usize + 1, self.dims[1] as usize + 1);
        let at = |x: usize, y: usize, z: usize| i64::from(self.sat[(z * sy + y) * sx + x]);
        at(x1, y1, z1) - at(x0, y1, z1) - at(x1, y0, z1) - at(x1, y1, z0)
            + at(x0, y0, z1)
            + at(x0, y1, z0)
            + at(x1, y0, z0)
            - at(x0, y0, z0)
    }

    /// Smoothed outward normal at a hit voxel (world frame): minus the occupancy gradient over
    /// a (2R+1)³ box (R = [`NORMAL_RADIUS`]) from the summed-volume table — wide enough to
    /// span the terraces of a voxelized curved surface, so shading and the specular test see
    /// a smooth normal. The entered face's normal where that is degenerate.
    pub(crate) fn smooth_normal(&self, hit: &VoxelHit) -> Vector3<f32> {
        const R: i32 = NORMAL_RADIUS;
        let c = hit.ijk;
        let mut g = Vector3::<f32>::zeros();
        for a in 0..3 {
            let mut lo = [c[0] - R, c[1] - R, c[2] - R];
            let mut hi = [c[0] + R + 1, c[1] + R + 1, c[2] + R + 1];
            let (plo, phi) = (c[a] + 1, c[a] + R + 1);
            let (nlo, nhi) = (c[a] - R, c[a]);
            lo[a] = plo;
            hi[a] = phi;
            let plus = self.box_count(lo, hi);
            lo[a] = nlo;
            hi[a] = nhi;
            let minus = self.box_count(lo, hi);
            g[a] = (minus - plus) as f32;
        }
        let n = self.world_from_vol_rot * g;
        let len = n.norm();
        if len < 1e-3 || n.dot(&hit.face_normal) <= 0.05 * len {
            hit.face_normal
        } else {
            n / len
        }
    }

    /// Nearest voxel hit of `o + t·d` with `t` in `(t_min, t_max)`.
    #[inline]
    pub(crate) fn cast(
        &self,
        o_w: &Vector3<f32>,
        d_w: &Vector3<f32>,
        t_min: f32,
        t_max: f32,
    ) -> Option<VoxelHit> {
        let o = self.vox_from_world_rot * o_w + self.vox_from_world_t;
        let d = self.vox_from_world_rot * d_w;
        let inv = Vector3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let (mut t0, mut t1, mut axis) = (t_min, t_max, 3usize);
        for a in 0..3 {
            let ta = -o[a] * inv[a];
            let tb = (self.dims[a] as f32 - o[a]) * inv[a];
            let (n, f) = if ta < tb { (ta, tb) } else { (tb, ta) };
            if n > t0 {
                t0 = n;
                axis = a;
            }
            if f < t1 {
                t1 = f;
            }
        }
        if !(t0 <= t1) {
            return None;
        }
        let step = [sgn(d.x), sgn(d.y), sgn(d.z)];
        let p = o + d * t0;
        let mut cb = [0i32; 3];
        for a in 0..3 {
            cb[a] = floor_i32(p[a] / BRICK as f32).clamp(0, self.bdims[a] - 1);
        }
        let mut t_enter = t0;
        loop {
            let (t_exit, exit_axis) = next_boundary(&o, &inv, &step, &cb, BRICK);
            let b = ((cb[2] * self.bdims[1] + cb[1]) * self.bdims[0] + cb[0]) as usize;
            if self.bricks[b] != 0
                && let Some(h) = self.fine(&o, &d, &inv, &step, &cb, t_enter, t_exit.min(t1), axis)
            {
                return Some(h);
            }
            if t_exit >= t1 {
                return None;
            }
            cb[exit_axis] += step[exit_axis];
            if cb[exit_axis] < 0 || cb[exit_axis] >= self.bdims[exit_axis] {
                return None;
            }
            t_enter = t_exit;
            axis = exit_axis;
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn fine(
        &self,
        o: &Vector3<f32>,
        d: &Vector3<f32>,
        inv: &Vector3<f32>,
        step: &[i32; 3],
        cb: &[i32; 3],
        mut t_enter: f32,
        t_end: f32,
        mut axis: usize,
    ) -> Option<VoxelHit> {
        let lo = [cb[0] * BRICK, cb[1] * BRICK, cb[2] * BRICK];
        let hi = [
            (lo[0] + BRICK).min(self.dims[0]) - 1,
            (lo[1] + BRICK).min(self.dims[1]) - 1,
            (lo[2] + BRICK).min(self.dims[2]) - 1,
        ];
        let p = o + d * t_enter;
        let mut c = [0i32; 3];
        for a in 0..3 {
            c[a] = floor_i32(p[a]).clamp(lo[a], hi[a]);
        }
        loop {
            let code = self.data[((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as usize];
            if code != 0 {
                let mut n = Vector3::zeros();
                if axis < 3 {
                    n[axis] = -(step[axis] as f32);
                }
                return Some(VoxelHit {
                    t: t_enter,
                    surface: Surface::from_code(code),
                    ijk: c,
                    face_normal: self.world_from_vol_rot * n,
                });
            }
            let (t_exit, exit_axis) = next_boundary(o, inv, step, &c, 1);
            if t_exit >= t_end {
                return None;
            }
            c[exit_axis] += step[exit_axis];
            if c[exit_axis] < lo[exit_axis] || c[exit_axis] > hi[exit_axis] {
                return None;
            }
            t_enter = t_exit;
            axis = exit_axis;
        }
    }
}

#[inline]
fn sgn(x: f32) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Parameter and axis of the next cell boundary of cell `c` (cells of edge `size`).
#[inline]
fn next_boundary(
    o: &Vector3<f32>,
    inv: &Vector3<f32>,
    step: &[i32; 3],
    c: &[i32; 3],
    size: i32,
) -> (f32, usize) {
    let mut best = (f32::INFINITY, 0usize);
    for a in 0..3 {
        if step[a] != 0 {
            let edge = ((c[a] + i32::from(step[a] > 0)) * size) as f32;
            let t = (edge - o[a]) * inv[a];
            if t < best.0 {
                best = (t, a);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_core::pose::pose_from_xyz_rpy;

    /// Exact reference: the entry of the ray into every occupied voxel's box, minimum taken.
    fn brute_force(
        acc: &VoxelAccel,
        o: &Vector3<f32>,
        d: &Vector3<f32>,
    ) -> Option<(f64, [i32; 3])> {
        let o = acc.vox_from_world_rot.cast::<f64>() * o.cast::<f64>()
            + acc.vox_from_world_t.cast::<f64>();
        let d = acc.vox_from_world_rot.cast::<f64>() * d.cast::<f64>();
        let mut best: Option<(f64, [i32; 3])> = None;
        for k in 0..acc.dims[2] {
            for j in 0..acc.dims[1] {
                for i in 0..acc.dims[0] {
                    if acc.code(i, j, k) == 0 {
                        continue;
                    }
                    let c = [i, j, k];
                    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
                    for a in 0..3 {
                        let inv = 1.0 / d[a];
                        let ta = (c[a] as f64 - o[a]) * inv;
                        let tb = (c[a] as f64 + 1.0 - o[a]) * inv;
                        t0 = t0.max(ta.min(tb));
                        t1 = t1.min(ta.max(tb));
                    }
                    if t0 <= t1 && best.is_none_or(|(bt, _)| t0 < bt) {
                        best = Some((t0, c));
                    }
                }
            }
        }
        best
    }

    #[test]
    fn separable_summed_volume_matches_the_recurrence_and_codes_match_surface_at() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for d in [[1i32, 1, 1], [7, 5, 3], [17, 4, 9]] {
            let n = (d[0] * d[1] * d[2]) as usize;
            let data: Vec<u8> = (0..n).map(|_| rng.random_range(0..3u8)).collect();
            assert_eq!(summed_volume(&d, &data), summed_volume_reference(&d, &data));
        }
        let mut g = carina_tissue::VoxelGrid::new([5, 4, 3], Point3::origin(), 1.0);
        for (n, m) in [
            carina_tissue::Material::Base,
            carina_tissue::Material::Trachea,
            carina_tissue::Material::Tumor,
            carina_tissue::Material::Char,
        ]
        .into_iter()
        .enumerate()
        {
            g.set_voxel(n, n % 4, n % 3, carina_tissue::Voxel::pristine(m));
            g.set_voxel(4 - n, 3, 2, carina_tissue::Voxel::pristine(m).moved_out());
        }
        g.set_voxel(0, 3, 0, carina_tissue::Voxel(0b0101_1010));
        let mut slow = Vec::new();
        for k in 0..3 {
            for j in 0..4 {
                for i in 0..5 {
                    slow.push(VoxelVolume::surface_at(&g, i, j, k) as u8);
                }
            }
        }
        assert_eq!(g.surface_codes(), slow);
    }

    #[test]
    fn summed_volume_counts_boxes_and_normals_point_out() {
        let d = [6usize, 5, 4];
        let mut data = vec![0u8; 120];
        for (n, v) in data.iter_mut().enumerate() {
            *v = u8::from(n % 3 == 0 || n % 7 == 0);
        }
        let acc = VoxelAccel::from_codes(d, Point3::origin(), 1.0, data.clone(), &Pose::identity());
        let brute = |lo: [i32; 3], hi: [i32; 3]| {
            let mut c = 0;
            for k in lo[2].max(0)..hi[2].min(4) {
                for j in lo[1].max(0)..hi[1].min(5) {
                    for i in lo[0].max(0)..hi[0].min(6) {
                        c += i64::from(data[(k * 5 * 6 + j * 6 + i) as usize]);
                    }
                }
            }
            c
        };
        for (lo, hi) in [
            ([0, 0, 0], [6, 5, 4]),
            ([1, 2, 1], [4, 5, 3]),
            ([-3, -1, 2], [2, 9, 9]),
            ([3, 3, 3], [3, 4, 4]),
        ] {
            assert_eq!(acc.box_count(lo, hi), brute(lo, hi), "{lo:?} {hi:?}");
        }
        // A half-space slab: normals of its top face point up.
        let mut slab = vec![0u8; 20 * 20 * 20];
        for k in 0..10 {
            for j in 0..20 {
                for i in 0..20 {
                    slab[k * 400 + j * 20 + i] = 2;
                }
            }
        }
        let acc =
            VoxelAccel::from_codes([20, 20, 20], Point3::origin(), 1.0, slab, &Pose::identity());
        let hit = VoxelHit {
            t: 0.0,
            surface: Surface::Trachea,
            ijk: [10, 10, 9],
            face_normal: Vector3::z(),
        };
        let n = acc.smooth_normal(&hit);
        assert!((n - Vector3::z()).norm() < 1e-6, "{n:?}");
    }

    #[test]
    fn dda_matches_brute_force_on_random_blobs() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let d = [37usize, 29, 21];
        let mut data = vec![0u8; d[0] * d[1] * d[2]];
        for _ in 0..25 {
            let c = [
                rng.random_range(0..37) as f64,
                rng.random_range(0..29) as f64,
                rng.random_range(0..21) as f64,
            ];
            let r: f64 = rng.random_range(1.0..4.0);
            let code = rng.random_range(1..5u8);
            for k in 0..d[2] {
                for j in 0..d[1] {
                    for i in 0..d[0] {
                        let q = [
                            i as f64 + 0.5 - c[0],
                            j as f64 + 0.5 - c[1],
                            k as f64 + 0.5 - c[2],
                        ];
                        if q[0] * q[0] + q[1] * q[1] + q[2] * q[2] < r * r {
                            data[i + d[0] * (j + d[1] * k)] = code;
                        }
                    }
                }
            }
        }
        let pose = pose_from_xyz_rpy([0.01, -0.02, 0.003], [0.2, -0.1, 0.7]);
        let acc =
            VoxelAccel::from_codes(d, Point3::new(-0.004, -0.003, -0.002), 0.00025, data, &pose);
        let centre = pose * Point3::new(0.0, 0.0, 0.0);
        let (mut hits, mut n) = (0, 0);
        while n < 400 {
            let o = centre.coords
                + Vector3::new(
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.2..0.2),
                    rng.random_range(0.2..0.4),
                );
            let target = centre.coords
                + Vector3::new(
                    rng.random_range(-0.006..0.006),
                    rng.random_range(-0.005..0.005),
                    rng.random_range(-0.003..0.003),
                );
            let dir = (target - o) / (target - o).norm();
            let (of, df) = (o.cast::<f32>(), dir.cast::<f32>());
            let got = acc.cast(&of, &df, 0.0, 10.0);
            let want = brute_force(&acc, &of, &df);
            match (got, want) {
                (Some(g), Some((t, ijk))) => {
                    hits += 1;
                    // Grazing corner cases may pick an equally near neighbour.
                    assert!((f64::from(g.t) - t).abs() < 2e-6, "t {} vs {t}", g.t);
                    if g.ijk != ijk {
                        assert!((0..3).all(|a| (g.ijk[a] - ijk[a]).abs() <= 1));
                    }
                }
                (None, None) => {}
                (g, w) => panic!("dda {g:?} vs brute force {w:?}"),
            }
            n += 1;
        }
        assert!(hits > 100, "{hits}");
    }
}
