//! The swept volume of one ablation chunk and its rasterization into a grid.

use crate::grid::VoxelGrid;
use crate::material::Material;
use crate::tops::ColumnBox;
use nalgebra::Vector3;

/// The volume swept by the energized segment during one step: the parallelogram spanned by
/// the tip motion `e1` and the active electrode `e2` from corner `o`, dilated by a radius.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sweep {
    o: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    n: Vector3<f64>,
    n2: f64,
    g11: f64,
    g12: f64,
    g22: f64,
    det: f64,
}

pub(crate) fn seg_dist2(d: &Vector3<f64>, e: &Vector3<f64>, ee: f64) -> f64 {
    let t = if ee > 0.0 {
        (d.dot(e) / ee).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (d - e * t).norm_squared()
}

impl Sweep {
    pub(crate) fn new(o: Vector3<f64>, e1: Vector3<f64>, e2: Vector3<f64>) -> Self {
        let n = e1.cross(&e2);
        let (g11, g12, g22) = (e1.dot(&e1), e1.dot(&e2), e2.dot(&e2));
        Self {
            o,
            e1,
            e2,
            n,
            n2: n.norm_squared(),
            g11,
            g12,
            g22,
            det: g11 * g22 - g12 * g12,
        }
    }

    pub(crate) fn corners(&self) -> [Vector3<f64>; 4] {
        [
            self.o,
            self.o + self.e1,
            self.o + self.e2,
            self.o + self.e1 + self.e2,
        ]
    }

    /// Squared distance from `p` to the parallelogram.
    #[inline]
    pub(crate) fn dist2(&self, p: &Vector3<f64>) -> f64 {
        let d = p - self.o;
        if self.n2 > 1e-12 * self.g11 * self.g22 && self.det > 0.0 {
            let (b1, b2) = (d.dot(&self.e1), d.dot(&self.e2));
            let u = (self.g22 * b1 - self.g12 * b2) / self.det;
            let v = (self.g11 * b2 - self.g12 * b1) / self.det;
            if (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v) {
                let h = d.dot(&self.n);
                return h * h / self.n2;
            }
        }
        let a = seg_dist2(&d, &self.e1, self.g11);
        let b = seg_dist2(&(d - self.e2), &self.e1, self.g11);
        let c = seg_dist2(&d, &self.e2, self.g22);
        let e = seg_dist2(&(d - self.e1), &self.e2, self.g22);
        a.min(b).min(c).min(e)
    }
}

/// A slab `{p : lo ≤ p·u ≤ hi}` (unit `u`) holding every point within some radius of a
/// sweep.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slab {
    u: Vector3<f64>,
    lo: f64,
    hi: f64,
}

impl Sweep {
    /// Slabs that together hold every point within `r` of the parallelogram: for any unit
    /// `u`, such a point's projection lies within `r` of the corners' projections. Directions:
    /// the electrode, the tip motion, the normal of the parallelogram and the in-plane
    /// perpendicular of the electrode (those that are defined).
    pub(crate) fn slabs(&self, r: f64) -> Vec<Slab> {
        let corners = self.corners();
        let n2 = self.n.cross(&self.e2);
        [self.e2, self.e1, self.n, n2]
            .iter()
            .filter_map(|v| v.try_normalize(1e-30))
            .map(|u| {
                let (lo, hi) = corners
                    .iter()
                    .map(|c| c.dot(&u))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                        (a.min(p), b.max(p))
                    });
                Slab {
                    u,
                    lo: lo - r,
                    hi: hi + r,
                }
            })
            .collect()
    }
}

/// The x interval of the line `(x, y, z)` inside every slab; `None` when empty.
#[inline]
fn row_interval(slabs: &[Slab], y: f64, z: f64) -> Option<(f64, f64)> {
    let (mut x0, mut x1) = (f64::NEG_INFINITY, f64::INFINITY);
    for sl in slabs {
        let rest = y * sl.u.y + z * sl.u.z;
        if sl.u.x.abs() > 1e-9 {
            let a = (sl.lo - rest) / sl.u.x;
            let b = (sl.hi - rest) / sl.u.x;
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            x0 = x0.max(a);
            x1 = x1.min(b);
        } else {
            // Nearly perpendicular to the row: the slab holds the whole row or none of it
            // (the x term is at most 1e-9·|x|, far below the slab's slack).
            let reach = sl.u.x.abs() * 1.0;
            if rest + reach < sl.lo || rest - reach > sl.hi {
                return None;
            }
        }
    }
    (x0 <= x1).then_some((x0, x1))
}

/// What one sweep did to a grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct SweepOutcome {
    /// Voxels vaporized, by origin material.
    pub(crate) removed: [u64; 5],
    /// Voxels newly charred.
    pub(crate) charred: u64,
    /// The grid columns the sweep looked at (any voxel it changed is in them).
    pub(crate) columns: Option<ColumnBox>,
}

/// The voxel index range `lo..=hi` of a row's x interval, with one voxel of slack either side
/// and clamped to `lo_i..=hi_i`; `None` when empty.
#[inline]
fn index_range(
    (x0, x1): (f64, f64),
    origin_x: f64,
    s: f64,
    nx: usize,
    lo_i: usize,
    hi_i: usize,
) -> Option<(usize, usize)> {
    let fi = |x: f64| ((x - origin_x) / s - 0.5).clamp(-2.0, nx as f64 + 2.0);
    let i0 = (fi(x0).floor() - 1.0).max(lo_i as f64) as usize;
    let i1 = (fi(x1).ceil() + 1.0).min(hi_i as f64);
    (i1 >= i0 as f64).then_some((i0, i1 as usize))
}

/// Rasterizes `sweep` into `grid`: tissue within `kerf_r` vaporizes, tissue within `char_r`
/// chars. With `kerf_bottom` (one entry per grid column, `i + nx·j`), also lowers each
/// column's record of the lowest voxel the kerf reached, air included.
pub(crate) fn sweep_grid(
    grid: &mut VoxelGrid,
    sweep: &Sweep,
    kerf_r: f64,
    char_r: f64,
    mut kerf_bottom: Option<&mut [u16]>,
) -> SweepOutcome {
    let mut removed = [0u64; 5];
    let mut charred = 0u64;
    let [nx, ny, nz] = grid.dims();
    let corners = sweep.corners();
    let origin = grid.origin_m();
    let s = grid.voxel_size_m();
    let dims = [nx, ny, nz];
    let (mut mn, mut mx) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for c in &corners {
        mn = mn.inf(c);
        mx = mx.sup(c);
    }
    let pad = Vector3::repeat(char_r);
    let Some((lo, hi)) = grid.center_index_range(&(mn - pad).into(), &(mx + pad).into()) else {
        return SweepOutcome::default();
    };
    let (kr2, cr2) = (kerf_r * kerf_r, char_r * char_r);
    let slack = 1e-3 * s + 1e-12;
    let slabs = sweep.slabs(char_r + slack);
    let kerf_slabs = sweep.slabs(kerf_r + slack);
    let data = grid.voxels_mut();
    for k in lo[2]..=hi[2] {
        let z = origin.z + (k as f64 + 0.5) * s;
        for j in lo[1]..=hi[1] {
            let y = origin.y + (j as f64 + 0.5) * s;
            let row = nx * (j + ny * k);
            // Only the voxels of this row inside every slab can be within `char_r` (one voxel
            // of slack either side); the others would fail both tests below.
            let Some((i0, i1)) = row_interval(&slabs, y, z)
                .and_then(|r| index_range(r, origin.x, s, dims[0], lo[0], hi[0]))
            else {
                continue;
            };
            // Air matters only to the kerf record and char only to the kerf (it chars no
            // further), so both are looked at only inside the kerf's own slabs.
            let in_kerf = row_interval(&kerf_slabs, y, z)
                .and_then(|r| index_range(r, origin.x, s, dims[0], lo[0], hi[0]))
                .map(|(a, b)| a..=b);
            let in_kerf = |i: usize| in_kerf.as_ref().is_some_and(|r| r.contains(&i));
            for i in i0..=i1 {
                let v = data[row + i];
                let m = v.material();
                if m == Material::Air {
                    // The layers run upward, so a column whose record is at or below this
                    // layer cannot be lowered by it.
                    if let Some(b) = kerf_bottom.as_deref_mut() {
                        let c = &mut b[i + nx * j];
                        if in_kerf(i) && usize::from(*c) > k {
                            let p = Vector3::new(origin.x + (i as f64 + 0.5) * s, y, z);
                            if sweep.dist2(&p) <= kr2 {
                                *c = k as u16;
                            }
                        }
                    }
                    continue;
                }
                if m == Material::Char && !in_kerf(i) {
                    continue;
                }
                let p = Vector3::new(origin.x + (i as f64 + 0.5) * s, y, z);
                let d2 = sweep.dist2(&p);
                if let Some(b) = kerf_bottom.as_deref_mut()
                    && d2 <= kr2
                {
                    let c = &mut b[i + nx * j];
                    *c = (*c).min(k as u16);
                }
                if d2 <= kr2 {
                    removed[v.origin() as usize] += 1;
                    data[row + i] = v.with_material(Material::Air);
                } else if d2 <= cr2 && m != Material::Char {
                    charred += 1;
                    data[row + i] = v.with_material(Material::Char);
                }
            }
        }
    }
    SweepOutcome {
        removed,
        charred,
        columns: Some(([lo[0], lo[1]], [hi[0], hi[1]])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Voxel;
    use nalgebra::Point3;

    /// The loop over the whole grid, without culling (the reference): every voxel's distance,
    /// air included for the kerf record.
    fn sweep_grid_reference(
        grid: &mut VoxelGrid,
        sweep: &Sweep,
        kerf_r: f64,
        char_r: f64,
        kerf_bottom: &mut [u16],
    ) -> ([u64; 5], u64) {
        let mut removed = [0u64; 5];
        let mut charred = 0u64;
        let dims = grid.dims();
        let (kr2, cr2) = (kerf_r * kerf_r, char_r * char_r);
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let v = grid.voxel(i, j, k).unwrap();
                    let m = v.material();
                    let p = grid.center_of(i, j, k).coords;
                    let d2 = sweep.dist2(&p);
                    if d2 <= kr2 {
                        let c = &mut kerf_bottom[i + dims[0] * j];
                        *c = (*c).min(k as u16);
                    }
                    if m == Material::Air {
                        continue;
                    }
                    if d2 <= kr2 {
                        removed[v.origin() as usize] += 1;
                        grid.set_voxel(i, j, k, v.with_material(Material::Air));
                    } else if d2 <= cr2 && m != Material::Char {
                        charred += 1;
                        grid.set_voxel(i, j, k, v.with_material(Material::Char));
                    }
                }
            }
        }
        (removed, charred)
    }

    #[test]
    fn slab_culled_sweeps_match_the_full_box() {
        let mut state = 777u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let s = 0.00025;
        let mut a = VoxelGrid::new([48, 40, 36], Point3::new(-0.006, -0.005, -0.0045), s);
        for (n, v) in a.voxels_mut().iter_mut().enumerate() {
            // Some air among the tissue from the start; the sweeps open more.
            if n % 13 != 0 {
                let m = [Material::Base, Material::Trachea, Material::Tumor][n % 7 % 3];
                *v = Voxel::pristine(m);
            }
        }
        let mut b = a.clone();
        let mut ka = vec![u16::MAX; 48 * 40];
        let mut kb = ka.clone();
        let mut total = 0;
        for case in 0..60 {
            let o = Vector3::new(
                (rnd() - 0.5) * 0.01,
                (rnd() - 0.5) * 0.008,
                (rnd() - 0.5) * 0.008,
            );
            // Tip motions from none to a few voxels, electrodes of any direction.
            let e1 = if case % 10 == 0 {
                Vector3::zeros()
            } else {
                Vector3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * (0.0012 * rnd())
            };
            let mut e2 = Vector3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
            if case % 7 == 0 {
                e2 = Vector3::new(0.0, 0.0, 1.0);
            }
            if case % 11 == 0 {
                e2 = Vector3::new(1.0, 0.0, 0.0);
            }
            let e2 = e2.normalize() * 0.005;
            let sw = Sweep::new(o, e1, e2);
            let (kr, cr) = (0.0004 + 0.001 * rnd(), 0.0016 + 0.0005 * rnd());
            // Every third case without the kerf record (as the flap's grid is swept).
            let record = case % 3 != 0;
            let before = a.clone();
            let got = sweep_grid(&mut a, &sw, kr, cr, record.then_some(&mut ka[..]));
            let want = sweep_grid_reference(&mut b, &sw, kr, cr, &mut kb);
            if !record {
                kb.clone_from(&ka);
            }
            assert_eq!((got.removed, got.charred), want, "case {case}");
            assert!(a == b, "case {case}");
            assert_eq!(ka, kb, "case {case}");
            // Changed voxels lie in the reported columns.
            for (n, (x, y)) in before.voxels().iter().zip(a.voxels()).enumerate() {
                if x != y {
                    let (i, j) = (n % 48, (n / 48) % 40);
                    let (lo, hi) = got.columns.unwrap();
                    assert!((lo[0]..=hi[0]).contains(&i) && (lo[1]..=hi[1]).contains(&j));
                }
            }
            total += got.removed.iter().sum::<u64>() + got.charred;
        }
        assert!(total > 10_000, "{total}");
    }

    #[test]
    fn parallelogram_distance_matches_brute_force() {
        let s = Sweep::new(
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(1.0, 0.2, 0.0),
            Vector3::new(0.3, 0.1, 0.8),
        );
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        for _ in 0..200 {
            let p = Vector3::new(rnd(), rnd(), rnd());
            let mut best = f64::INFINITY;
            for a in 0..=200 {
                for b in 0..=200 {
                    let q = s.o + s.e1 * (a as f64 / 200.0) + s.e2 * (b as f64 / 200.0);
                    best = best.min((p - q).norm_squared());
                }
            }
            let d = s.dist2(&p);
            assert!(
                d <= best + 1e-12 && best.sqrt() - d.sqrt() < 6e-3,
                "{d} vs {best}"
            );
        }
    }
}
