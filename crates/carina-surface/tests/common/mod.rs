//! Shared helpers of the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use carina_core::nalgebra::Point3;
use carina_surface::SurfaceModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// A degree-5 polynomial on a trachea-sized, off-centre domain where every term contributes
/// millimetres: `a_ij = c_ij · 5 mm / (30 mm)^(i+j)`, `c_ij ∈ ±[0.5, 1.5]`.
pub fn true_poly55(seed: u64) -> (Vec<(u8, u8)>, Vec<f64>) {
    let mono = SurfaceModel::parse("poly55").unwrap().monomials();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = mono
        .iter()
        .map(|&(i, j)| {
            let c: f64 = rng.random_range(0.5..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            c * 0.005 / 0.03f64.powi(i32::from(i) + i32::from(j))
        })
        .collect();
    (mono, a)
}

pub fn eval_raw(mono: &[(u8, u8)], a: &[f64], x: f64, y: f64) -> f64 {
    mono.iter()
        .zip(a)
        .map(|(&(i, j), c)| c * x.powi(i32::from(i)) * y.powi(i32::from(j)))
        .sum()
}

/// `n` points uniformly in x ∈ [0.01, 0.085], y ∈ [−0.02, 0.02] on the polynomial + N(0, σ).
pub fn sample(mono: &[(u8, u8)], a: &[f64], n: usize, sigma: f64, seed: u64) -> Vec<Point3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma.max(1e-300)).unwrap();
    (0..n)
        .map(|_| {
            let x = rng.random_range(0.01..0.085);
            let y = rng.random_range(-0.02..0.02);
            let e = if sigma > 0.0 {
                noise.sample(&mut rng)
            } else {
                0.0
            };
            Point3::new(x, y, eval_raw(mono, a, x, y) + e)
        })
        .collect()
}
