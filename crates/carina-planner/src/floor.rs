//! The planned kerf floor: the lowest point the kerfs of a set of cuts reach, column by column.
//!
//! It is what a plan promises: executed exactly, every bit of tumor above it is vaporized or
//! severed from below. `carina-trial` scores the ground-truth tumor above it as the planned
//! removal.

use crate::PlannedPath;
use nalgebra::Point3;

/// The lower envelope of the kerfs (radius `r_k` around each tip segment) of some cuts, as a
/// height map over (x, y) in the trachea frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KerfFloor {
    origin_m: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Floor height per cell (`+∞` = no kerf over the cell).
    z_m: Vec<f64>,
}

impl KerfFloor {
    /// The floor of the tip polylines of `paths` with kerf radius `kerf_radius_m`, sampled on
    /// cells `cell_m` wide. Each segment's kerf is the capsule of radius `r_k` around it: over
    /// a column at horizontal distance `d ≤ r_k` from the segment's closest point (height
    /// `z`), its floor is `z − √(r_k² − d²)`.
    pub fn of_paths(paths: &[PlannedPath], kerf_radius_m: f64, cell_m: f64) -> Self {
        let r = kerf_radius_m.max(0.0);
        let pts = paths.iter().flat_map(|p| p.points_in_trachea.iter());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in pts {
            lo = [lo[0].min(p.x - r), lo[1].min(p.y - r)];
            hi = [hi[0].max(p.x + r), hi[1].max(p.y + r)];
        }
        if !(lo[0] <= hi[0] && cell_m > 0.0 && r > 0.0) {
            return Self {
                origin_m: [0.0; 2],
                cell_m: cell_m.max(f64::MIN_POSITIVE),
                nx: 0,
                ny: 0,
                z_m: Vec::new(),
            };
        }
        let nx = ((hi[0] - lo[0]) / cell_m).ceil() as usize + 1;
        let ny = ((hi[1] - lo[1]) / cell_m).ceil() as usize + 1;
        let mut floor = Self {
            origin_m: lo,
            cell_m,
            nx,
            ny,
            z_m: vec![f64::INFINITY; nx * ny],
        };
        for path in paths {
            let p = &path.points_in_trachea;
            if p.len() == 1 {
                floor.add_segment(p[0], p[0], r);
            }
            for w in p.windows(2) {
                floor.add_segment(w[0], w[1], r);
            }
        }
        floor
    }

    fn add_segment(&mut self, a: Point3<f64>, b: Point3<f64>, r: f64) {
        let c = self.cell_m;
        let i0 = ((a.x.min(b.x) - r - self.origin_m[0]) / c).floor().max(0.0) as usize;
        let j0 = ((a.y.min(b.y) - r - self.origin_m[1]) / c).floor().max(0.0) as usize;
        let i1 = (((a.x.max(b.x) + r - self.origin_m[0]) / c).ceil() as usize).min(self.nx - 1);
        let j1 = (((a.y.max(b.y) + r - self.origin_m[1]) / c).ceil() as usize).min(self.ny - 1);
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let len2 = dx * dx + dy * dy;
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (x, y) = (
                    self.origin_m[0] + i as f64 * c,
                    self.origin_m[1] + j as f64 * c,
                );
                let t = if len2 > 0.0 {
                    (((x - a.x) * dx + (y - a.y) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let q = a + (b - a) * t;
                let d2 = (x - q.x).powi(2) + (y - q.y).powi(2);
                if d2 <= r * r {
                    let z = q.z - (r * r - d2).sqrt();
                    let cell = &mut self.z_m[j * self.nx + i];
                    *cell = cell.min(z);
                }
            }
        }
    }

    /// The floor height over `(x, y)` (nearest cell), `None` where no kerf passes.
    pub fn z_at(&self, x: f64, y: f64) -> Option<f64> {
        let i = ((x - self.origin_m[0]) / self.cell_m).round();
        let j = ((y - self.origin_m[1]) / self.cell_m).round();
        if !(i >= 0.0 && j >= 0.0 && (i as usize) < self.nx && (j as usize) < self.ny) {
            return None;
        }
        let z = self.z_m[j as usize * self.nx + i as usize];
        z.is_finite().then_some(z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_pass_has_a_round_floor_under_it() {
        let path = PlannedPath {
            index: 0,
            x_m: 0.0,
            pass_x_m: vec![0.0],
            points_in_trachea: vec![
                Point3::new(0.0, -0.005, 0.002),
                Point3::new(0.0, 0.005, 0.002),
            ],
        };
        let f = KerfFloor::of_paths(&[path], 0.001, 1e-4);
        // Right under the tip: r below it; 0.6 mm aside: √(1 − 0.36) = 0.8 mm below.
        assert!((f.z_at(0.0, 0.0).unwrap() - 0.001).abs() < 1e-9);
        assert!((f.z_at(0.0006, 0.0).unwrap() - (0.002 - 0.0008)).abs() < 1e-9);
        assert!(f.z_at(0.0015, 0.0).is_none());
        assert!(f.z_at(0.0, 0.0071).is_none());
    }
}
