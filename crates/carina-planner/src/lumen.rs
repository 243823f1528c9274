//! The lumen part of a trachea cloud: the trough between the two rims.
//!
//! Seen from above, a half-pipe shows its lumen (a trough), the flat tops of its walls (the
//! rims) and, past them, the outer wall falling away. All of it is trachea, but only the lumen is
//! the surface z = P(x, y) the cuts follow: across a rim the cloud folds back on itself, which no
//! polynomial in (x, y) can fit, and the fold's ringing reaches into the lumen (on model_1 a
//! poly55 fit to the whole cloud put the planned path 1.9 mm below its goal). The rims are found
//! from the median height in strips across the airway: from the lowest strip outward, the height
//! rises to a maximum on each side; points beyond either maximum are dropped.

use nalgebra::Point3;

/// Width of the strips across the airway (m).
pub const LUMEN_STRIP_M: f64 = 5e-4;
/// Fewest points a strip needs to count.
const MIN_STRIP_POINTS: usize = 5;
/// A drop in median height larger than this ends the climb to a rim (m).
const RIM_DROP_M: f64 = 5e-4;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The points of `trachea_in_trachea` (trachea frame) inside the lumen, between the two rims.
/// Returns all finite points when no trough is found (fewer than three populated strips).
pub fn lumen_points(trachea_in_trachea: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let pts: Vec<Point3<f64>> = trachea_in_trachea
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .copied()
        .collect();
    let Some(y_lo) = pts.iter().map(|p| p.y).reduce(f64::min) else {
        return pts;
    };
    let strip = |y: f64| ((y - y_lo) / LUMEN_STRIP_M).floor() as usize;
    let n = pts.iter().map(|p| strip(p.y)).max().unwrap_or(0) + 1;
    let mut zs: Vec<Vec<f64>> = vec![Vec::new(); n];
    for p in &pts {
        zs[strip(p.y)].push(p.z);
    }
    let med: Vec<Option<f64>> = zs
        .iter_mut()
        .map(|v| (v.len() >= MIN_STRIP_POINTS).then(|| median(v)))
        .collect();
    let populated: Vec<usize> = (0..n).filter(|&i| med[i].is_some()).collect();
    if populated.len() < 3 {
        return pts;
    }
    let Some(bottom) = populated
        .iter()
        .copied()
        .min_by(|&a, &b| med[a].unwrap_or(0.0).total_cmp(&med[b].unwrap_or(0.0)))
    else {
        return pts;
    };
    // Walk outward from the bottom while the median height keeps rising (within RIM_DROP_M);
    // the highest strip before a drop is the rim. No drop on a side: nothing to cut there.
    let climb = |range: &mut dyn Iterator<Item = usize>| -> Option<usize> {
        let mut best = bottom;
        let mut best_z = med[bottom].unwrap_or(f64::NEG_INFINITY);
        for i in range {
            let Some(z) = med[i] else { continue };
            if z < best_z - RIM_DROP_M {
                return Some(best);
            }
            if z > best_z {
                best = i;
                best_z = z;
            }
        }
        None
    };
    let left = climb(&mut (0..bottom).rev());
    let right = climb(&mut (bottom + 1..n));
    pts.into_iter()
        .filter(|p| {
            let s = strip(p.y);
            left.is_none_or(|l| s > l) && right.is_none_or(|r| s < r)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rims_and_outer_walls_are_dropped() {
        let r = 0.010;
        let mut pts = Vec::new();
        for i in 0..200 {
            let x = -0.02 + 0.0002 * i as f64;
            for j in 0..=80 {
                let y = -0.0095 + 0.019 * j as f64 / 80.0;
                pts.push(Point3::new(x, y, -(r * r - y * y).sqrt()));
            }
            // Rim tops at z = 0 for |y| in [10, 11.6] mm, outer wall at z = -5.5 mm beyond.
            for y in [0.0102, 0.0108, 0.0114, -0.0102, -0.0108, -0.0114] {
                pts.push(Point3::new(x, y, 0.0));
            }
            for y in [0.0120, 0.0125, -0.0120, -0.0125] {
                pts.push(Point3::new(x, y, -0.0055));
            }
        }
        let lumen = lumen_points(&pts);
        assert!(lumen.iter().all(|p| p.y.abs() < r), "rims kept");
        // Everything inside the lumen but the strip that holds the rim's start stays.
        let inside = pts.iter().filter(|p| p.y.abs() < 0.0094).count();
        let kept = lumen.iter().filter(|p| p.y.abs() < 0.0094).count();
        assert_eq!(kept, inside);
    }

    #[test]
    fn a_plain_floor_is_kept_whole() {
        let pts: Vec<_> = (0..400)
            .map(|k| Point3::new((k % 20) as f64 * 1e-3, (k / 20) as f64 * 1e-3, 0.0))
            .collect();
        // A flat floor has no rims: nothing is dropped.
        assert_eq!(lumen_points(&pts).len(), pts.len());
    }
}
