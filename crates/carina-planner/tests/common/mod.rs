//! Shared helpers of the planner's integration tests: a seeded generator and synthetic clouds.
#![allow(dead_code)]

use carina_core::nalgebra::Point3;
use std::path::PathBuf;

/// The repository root (the URDFs and scenes live there).
pub fn repo_root() -> PathBuf {
    carina_core::fixtures::workspace_root()
}

/// splitmix64: a small deterministic generator (tests only).
pub struct Rng(u64);

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.unit().max(1e-300);
        let v = self.unit();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The inner floor of a half-pipe of radius `r` about the x axis: `z = −√(r² − y²)`.
pub fn halfpipe_z(r: f64, y: f64) -> Option<f64> {
    (y.abs() <= r).then(|| -(r * r - y * y).sqrt())
}

/// A camera-like sample of the half-pipe floor: a regular (x, y) grid of `step` over
/// `|x| ≤ half_length`, `|y| ≤ y_max`, without the points in the disk of `hole_radius` about the
/// origin (where the tumor hides the trachea), with Gaussian z noise `sigma`.
pub fn halfpipe_cloud(
    r: f64,
    half_length: f64,
    y_max: f64,
    step: f64,
    hole_radius: f64,
    sigma: f64,
    rng: &mut Rng,
) -> Vec<Point3<f64>> {
    let nx = (2.0 * half_length / step).round() as i64;
    let ny = (2.0 * y_max / step).round() as i64;
    let mut out = Vec::new();
    for i in 0..=nx {
        for j in 0..=ny {
            let (x, y) = (-half_length + i as f64 * step, -y_max + j as f64 * step);
            if x * x + y * y < hole_radius * hole_radius {
                continue;
            }
            if let Some(z) = halfpipe_z(r, y) {
                out.push(Point3::new(x, y, z + sigma * rng.normal()));
            }
        }
    }
    out
}
