//! Outlier-resistant fitting by iteratively reweighted least squares (IRLS).
//!
//! Start from the least-squares fit; each iteration estimates the residual scale
//! `σ = 1.4826 · MAD` (median absolute deviation from the median residual), reweights and
//! refits. [`Loss::Huber`] (`w = min(1, kσ/|r|)`, `k = 1.345`) is convex and always converges
//! to its unique minimum; [`Loss::Tukey`] (`w = (1 − (r/cσ)²)²` inside `cσ`, 0 outside,
//! `c = 4.685`) rejects gross outliers completely and is started from a few Huber iterations
//! so that it lands in the inliers' basin. Points with `|r| > outlier_sigma · σ` at the end are
//! reported as outliers and excluded from `fit_rmse_m`.
//!
//! This is what the planner selects when the segmentation may leak gripper points into the
//! trachea cloud (z outliers above the surface).

use crate::fit::solve_weighted;
use crate::lsq::{Norm, Plan};
use crate::{Result, SurfaceError, SurfaceModel};
use nalgebra::Point3;

/// The robust loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loss {
    /// Huber: quadratic near zero, linear beyond `tuning · σ`.
    Huber,
    /// Tukey biweight: redescending, zero weight beyond `tuning · σ`.
    Tukey,
}

/// Robust-fit settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robust {
    /// The loss.
    pub loss: Loss,
    /// Tuning constant in units of σ (1.345 Huber, 4.685 Tukey: 95 % efficiency on Gaussian noise).
    pub tuning: f64,
    /// Residuals beyond this many σ are reported as outliers.
    pub outlier_sigma: f64,
    /// Maximum reweighting iterations.
    pub max_iterations: usize,
    /// Lower bound on the residual scale σ (m), so that noise-free data (σ at rounding level)
    /// does not turn rounding errors into outliers. 1 nm by default.
    pub sigma_floor_m: f64,
}

impl Robust {
    /// Huber loss with the usual constants.
    pub fn huber() -> Self {
        Self {
            loss: Loss::Huber,
            tuning: 1.345,
            outlier_sigma: 4.685,
            max_iterations: 50,
            sigma_floor_m: 1e-9,
        }
    }

    /// Tukey biweight with the usual constants (the default choice for gross outliers).
    pub fn tukey() -> Self {
        Self {
            loss: Loss::Tukey,
            tuning: 4.685,
            outlier_sigma: 4.685,
            max_iterations: 50,
            sigma_floor_m: 1e-9,
        }
    }
}

impl Default for Robust {
    fn default() -> Self {
        Self::tukey()
    }
}

fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let mid = n / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let hi = *m;
    if n % 2 == 1 {
        hi
    } else {
        let lo = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }
}

/// Robust scale `1.4826 · MAD` of the residuals.
fn mad_sigma(r: &[f64], scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend_from_slice(r);
    let med = median(scratch);
    for (s, &x) in scratch.iter_mut().zip(r) {
        *s = (x - med).abs();
    }
    1.4826 * median(scratch)
}

/// Returns (Chebyshev coefficients, sorted outlier indices, iterations, condition estimate).
pub(crate) fn robust_fit(
    plan: &Plan,
    points: &[Point3<f64>],
    norm: &Norm,
    model: SurfaceModel,
    opts: &Robust,
    ctx: &str,
) -> Result<(Vec<f64>, Vec<usize>, usize, f64)> {
    if !(opts.tuning > 0.0
        && opts.outlier_sigma > 0.0
        && opts.tuning.is_finite()
        && opts.sigma_floor_m > 0.0)
    {
        return Err(SurfaceError::InvalidOption {
            field: "robust.tuning / outlier_sigma / sigma_floor_m".into(),
            message: "must be finite and > 0".into(),
        });
    }
    let first = solve_weighted(plan, points, None, norm, model, ctx)?;
    let mut coef = first.x;
    let mut cond = first.condition_estimate;
    let n = points.len();
    let mut r = vec![0.0; n];
    let mut w = vec![1.0; n];
    let mut scratch = Vec::with_capacity(n);
    let residuals =
        |coef: &[f64], r: &mut [f64]| crate::lsq::residuals(&plan.mono, coef, norm, points, r);
    let huber_warmup = if opts.loss == Loss::Tukey { 5 } else { 0 };
    let mut iterations = 0;
    for it in 0..opts.max_iterations {
        residuals(&coef, &mut r);
        let sigma = mad_sigma(&r, &mut scratch).max(opts.sigma_floor_m);
        let huber = opts.loss == Loss::Huber || it < huber_warmup;
        for (wi, &ri) in w.iter_mut().zip(&r) {
            let a = ri.abs();
            *wi = if huber {
                let k = if opts.loss == Loss::Huber {
                    opts.tuning
                } else {
                    1.345
                };
                if a <= k * sigma { 1.0 } else { k * sigma / a }
            } else {
                let t = a / (opts.tuning * sigma);
                if t < 1.0 { (1.0 - t * t).powi(2) } else { 0.0 }
            };
        }
        let s = solve_weighted(plan, points, Some(&w), norm, model, ctx)?;
        iterations = it + 1;
        let scale = coef
            .iter()
            .fold(0.0f64, |m, c| m.max(c.abs()))
            .max(f64::MIN_POSITIVE);
        let change = coef
            .iter()
            .zip(&s.x)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        coef = s.x;
        cond = s.condition_estimate;
        if change <= 1e-10 * scale && it >= huber_warmup {
            break;
        }
    }
    residuals(&coef, &mut r);
    let sigma = mad_sigma(&r, &mut scratch).max(opts.sigma_floor_m);
    let outliers = (0..n)
        .filter(|&i| r[i].abs() > opts.outlier_sigma * sigma)
        .collect();
    Ok((coef, outliers, iterations, cond))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_mad() {
        let mut v = vec![3.0, 1.0, 2.0];
        assert_eq!(median(&mut v), 2.0);
        let mut v = vec![4.0, 1.0, 3.0, 2.0];
        assert_eq!(median(&mut v), 2.5);
        let mut s = Vec::new();
        let s1 = mad_sigma(&[1.0, 2.0, 3.0, 4.0, 100.0], &mut s);
        assert!((s1 - 1.4826).abs() < 1e-12);
    }
}
