//! The swept volume of one ablation chunk and its rasterization into a grid.

use crate::grid::VoxelGrid;
use crate::material::Material;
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

/// Vaporizes tissue within `kerf_r` of the sweep and chars tissue within `char_r`; returns
/// (removed voxels by origin material, newly charred voxels).
pub(crate) fn sweep_grid(
    grid: &mut VoxelGrid,
    sweep: &Sweep,
    kerf_r: f64,
    char_r: f64,
) -> ([u64; 5], u64) {
    let mut removed = [0u64; 5];
    let mut charred = 0u64;
    let [nx, ny, nz] = grid.dims();
    let corners = sweep.corners();
    let mut lo = [0usize; 3];
    let mut hi = [0usize; 3];
    let origin = grid.origin_m();
    let s = grid.voxel_size_m();
    let dims = [nx, ny, nz];
    for a in 0..3 {
        let mn = corners.iter().map(|c| c[a]).fold(f64::INFINITY, f64::min) - char_r;
        let mx = corners
            .iter()
            .map(|c| c[a])
            .fold(f64::NEG_INFINITY, f64::max)
            + char_r;
        let l = ((mn - origin[a]) / s - 0.5).ceil().max(0.0);
        let h = ((mx - origin[a]) / s - 0.5).floor();
        if !(h >= 0.0 && l < dims[a] as f64 && l <= h) {
            return (removed, charred);
        }
        lo[a] = l as usize;
        hi[a] = (h as usize).min(dims[a] - 1);
    }
    let (kr2, cr2) = (kerf_r * kerf_r, char_r * char_r);
    let data = grid.voxels_mut();
    for k in lo[2]..=hi[2] {
        let z = origin.z + (k as f64 + 0.5) * s;
        for j in lo[1]..=hi[1] {
            let y = origin.y + (j as f64 + 0.5) * s;
            let row = nx * (j + ny * k);
            for i in lo[0]..=hi[0] {
                let v = data[row + i];
                let m = v.material();
                if m == Material::Air {
                    continue;
                }
                let p = Vector3::new(origin.x + (i as f64 + 0.5) * s, y, z);
                let d2 = sweep.dist2(&p);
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
    (removed, charred)
}

#[cfg(test)]
mod tests {
    use super::*;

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
