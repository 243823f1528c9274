//! Fitting a [`SurfaceModel`] to points and evaluating the result.

use crate::basis::{cheb_deriv, to_normalized_monomials, to_raw_monomials};
use crate::lsq::{self, Norm, Plan};
use crate::robust::{Robust, robust_fit};
use crate::{Result, SurfaceError, SurfaceModel};
use carina_core::PointCloud;
use nalgebra::{Point3, Vector3};

/// Fit options.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FitOptions {
    /// `None`: ordinary least squares. `Some`: an outlier-resistant fit (see [`Robust`]).
    pub robust: Option<Robust>,
}

/// A fitted surface `z = P(x, y)` (coordinates in metres, in the frame of the input points).
#[derive(Debug, Clone, PartialEq)]
pub struct FittedSurface {
    pub(crate) model: SurfaceModel,
    pub(crate) norm: Norm,
    pub(crate) mono: Vec<(u8, u8)>,
    pub(crate) cheb: Vec<f64>,
    pub(crate) coefficients: Vec<f64>,
    /// Indices (into the input points, or into `points_m` of a cloud) the robust fit rejected;
    /// empty for a least-squares fit.
    pub outliers: Vec<usize>,
    /// Points used (valid points, outliers included).
    pub n_points: usize,
    /// RMSE of the fit over the points it kept (all points, or the inliers of a robust fit), m.
    /// For least squares it comes from the normal equations (`Σ r² = Σ z'² − cᵀb`, heights
    /// offset by the first point's) when the RMSE is at least 1 % of the height relief (then it
    /// agrees with the residual sum to ~1e-9 relative, 1e-6 worst case), else from the residuals.
    pub fit_rmse_m: f64,
    /// Reweighting iterations run (0 for least squares).
    pub iterations: usize,
    /// Condition estimate of the equilibrated normal equations (largest/smallest Cholesky pivot).
    pub condition_estimate: f64,
}

impl FittedSurface {
    /// The model.
    pub fn model(&self) -> SurfaceModel {
        self.model
    }

    /// Exponent pairs `(i, j)` in the order of [`FittedSurface::coefficients`].
    pub fn monomials(&self) -> &[(u8, u8)] {
        &self.mono
    }

    /// Coefficients `p_ij` of `z = Σ p_ij x^i y^j` in the input coordinates (metres).
    ///
    /// Expanding about the origin is ill-conditioned for high degrees far from it; evaluation
    /// ([`FittedSurface::eval`]) uses the stable internal form and is accurate regardless.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Coefficients of `Σ b_ij u^i v^j` in the normalized coordinates
    /// `u = (x − cx)/sx`, `v = (y − cy)/sy` (see [`FittedSurface::centre`], [`FittedSurface::half_extent`]).
    pub fn normalized_coefficients(&self) -> Vec<f64> {
        to_normalized_monomials(&self.mono, &self.cheb)
    }

    /// Coefficients `c_ij` of `Σ c_ij T_i(u) T_j(v)` (Chebyshev polynomials; the internal form).
    pub fn chebyshev_coefficients(&self) -> &[f64] {
        &self.cheb
    }

    /// `(cx, cy)`: centre of the fitted points' (x, y) bounding box (m).
    pub fn centre(&self) -> [f64; 2] {
        self.norm.c
    }

    /// `(sx, sy)`: half-extent of that box (m).
    pub fn half_extent(&self) -> [f64; 2] {
        self.norm.s
    }

    fn uv(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (x - self.norm.c[0]) / self.norm.s[0],
            (y - self.norm.c[1]) / self.norm.s[1],
        )
    }

    /// `P(x, y)` (m).
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        let (u, v) = self.uv(x, y);
        lsq::eval_cheb(&self.mono, &self.cheb, u, v)
    }

    /// `(∂P/∂x, ∂P/∂y)`.
    pub fn gradient(&self, x: f64, y: f64) -> [f64; 2] {
        let (u, v) = self.uv(x, y);
        let (mut tu, mut du, mut tv, mut dv) = ([0.0; 11], [0.0; 11], [0.0; 11], [0.0; 11]);
        cheb_deriv(u, &mut tu, &mut du);
        cheb_deriv(v, &mut tv, &mut dv);
        let (mut gx, mut gy) = (0.0, 0.0);
        for (&(i, j), &c) in self.mono.iter().zip(&self.cheb) {
            let (i, j) = (i as usize, j as usize);
            gx += c * du[i] * tv[j];
            gy += c * tu[i] * dv[j];
        }
        [gx / self.norm.s[0], gy / self.norm.s[1]]
    }

    /// Unit normal `(−P_x, −P_y, 1)/‖·‖` (pointing to +z).
    pub fn normal(&self, x: f64, y: f64) -> Vector3<f64> {
        let [gx, gy] = self.gradient(x, y);
        Vector3::new(-gx, -gy, 1.0).normalize()
    }

    /// RMSE of `z − P(x, y)` over the finite points of `points` (m); NaN when there are none.
    pub fn rmse_m(&self, points: &[Point3<f64>]) -> f64 {
        let (mut s, mut n) = (0.0, 0usize);
        for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            let r = p.z - self.eval(p.x, p.y);
            s += r * r;
            n += 1;
        }
        if n == 0 {
            f64::NAN
        } else {
            (s / n as f64).sqrt()
        }
    }
}

/// Fits `model` to `points` (all must be finite).
pub fn fit(
    points: &[Point3<f64>],
    model: SurfaceModel,
    opts: &FitOptions,
) -> Result<FittedSurface> {
    fit_in_context(points, model, opts, "points")
}

/// Fits `model` to the valid points of `cloud`.
///
/// In an organized cloud entries with a NaN coordinate are the "no measurement" marker and are
/// skipped; an infinite coordinate, or any non-finite entry of an unorganized cloud, is an error.
/// Outlier indices refer to `cloud.points_m`.
pub fn fit_cloud(
    cloud: &PointCloud,
    model: SurfaceModel,
    opts: &FitOptions,
) -> Result<FittedSurface> {
    let ctx = format!("cloud in frame {}", cloud.frame);
    let mut idx = Vec::with_capacity(cloud.len());
    for (i, p) in cloud.points_m.iter().enumerate() {
        let finite = p.iter().all(|c| c.is_finite());
        let missing = cloud.organized.is_some() && p.iter().any(|c| c.is_nan());
        if finite {
            idx.push(i);
        } else if !missing {
            return Err(non_finite(&ctx, i, p));
        }
    }
    let pts: Vec<Point3<f64>> = idx.iter().map(|&i| cloud.points_m[i]).collect();
    let mut f = fit_in_context(&pts, model, opts, &ctx)?;
    for o in &mut f.outliers {
        *o = idx[*o];
    }
    Ok(f)
}

fn non_finite(ctx: &str, index: usize, p: &Point3<f64>) -> SurfaceError {
    SurfaceError::NonFinite {
        context: ctx.to_string(),
        index,
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// The (x, y) bounding box, or None when a coordinate is not finite. Branch-free, so that it
/// vectorizes: `0 · v` is ±0 for a finite `v` and NaN for ±inf and NaN.
fn bounding_box(points: &[Point3<f64>]) -> Option<([f64; 2], [f64; 2])> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut check = 0.0;
    for p in points {
        check += p.x * 0.0 + p.y * 0.0 + p.z * 0.0;
        lo[0] = if p.x < lo[0] { p.x } else { lo[0] };
        lo[1] = if p.y < lo[1] { p.y } else { lo[1] };
        hi[0] = if p.x > hi[0] { p.x } else { hi[0] };
        hi[1] = if p.y > hi[1] { p.y } else { hi[1] };
    }
    (check == 0.0).then_some((lo, hi))
}

/// Checks the points and returns the normalization box.
pub(crate) fn prepare(points: &[Point3<f64>], model: SurfaceModel, ctx: &str) -> Result<Norm> {
    if points.is_empty() {
        return Err(SurfaceError::EmptyCloud {
            context: ctx.to_string(),
        });
    }
    let (lo, hi) = bounding_box(points).ok_or_else(|| {
        let (i, p) = points
            .iter()
            .enumerate()
            .find(|(_, p)| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
            .unwrap_or((0, &points[0]));
        non_finite(ctx, i, p)
    })?;
    let m = model.n_coefficients();
    if points.len() < m {
        return Err(SurfaceError::TooFewPoints {
            context: ctx.to_string(),
            points: points.len(),
            coefficients: m,
            model: model.name(),
        });
    }
    let mut s = [0.0; 2];
    let degs = [model.x_degree, model.y_degree];
    for a in 0..2 {
        s[a] = 0.5 * (hi[a] - lo[a]);
        let axis = ["x", "y"][a];
        if !(s[a] > 0.0 && s[a].is_finite()) {
            if degs[a] > 0 {
                return Err(SurfaceError::Degenerate {
                    context: ctx.to_string(),
                    model: model.name(),
                    message: format!("all points share {axis} = {}", lo[a]),
                });
            }
            s[a] = 1.0;
        }
    }
    Ok(Norm {
        c: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
        s,
    })
}

/// Least squares (optionally weighted) for prepared input.
pub(crate) fn solve_weighted(
    plan: &Plan,
    points: &[Point3<f64>],
    weights: Option<&[f64]>,
    norm: &Norm,
    model: SurfaceModel,
    ctx: &str,
) -> Result<lsq::Solved> {
    let ne = lsq::normal_equations(plan, points, weights, norm);
    lsq::solve(&ne).map_err(|(k, pivot)| SurfaceError::Degenerate {
        context: ctx.to_string(),
        model: model.name(),
        message: format!(
            "normal equations are rank deficient at coefficient {k} (pivot {pivot:.1e} of the unit-diagonal Gram; \
             collinear points or too few distinct (x, y) positions)"
        ),
    })
}

pub(crate) fn fit_in_context(
    points: &[Point3<f64>],
    model: SurfaceModel,
    opts: &FitOptions,
    ctx: &str,
) -> Result<FittedSurface> {
    let norm = prepare(points, model, ctx)?;
    let mono = model.monomials();
    let plan = Plan::new(
        mono.clone(),
        model.x_degree as usize,
        model.y_degree as usize,
    );
    let (cheb, outliers, iterations, cond, ssr) = match &opts.robust {
        None => {
            let s = solve_weighted(&plan, points, None, &norm, model, ctx)?;
            (s.x, Vec::new(), 0, s.condition_estimate, s.ssr)
        }
        Some(r) => {
            let (c, o, it, cond) = robust_fit(&plan, points, &norm, model, r, ctx)?;
            (c, o, it, cond, None)
        }
    };
    if cheb.iter().any(|c| !c.is_finite()) {
        return Err(SurfaceError::Degenerate {
            context: ctx.to_string(),
            model: model.name(),
            message: "the solve produced non-finite coefficients".into(),
        });
    }
    let coefficients = to_raw_monomials(
        &mono,
        &to_normalized_monomials(&mono, &cheb),
        norm.c,
        norm.s,
    );
    let mut f = FittedSurface {
        model,
        norm,
        mono,
        cheb,
        coefficients,
        outliers,
        n_points: points.len(),
        fit_rmse_m: 0.0,
        iterations,
        condition_estimate: cond,
    };
    if let Some(ssr) = ssr {
        f.fit_rmse_m = (ssr.max(0.0) / points.len() as f64).sqrt();
        return Ok(f);
    }
    let mut r = vec![0.0; points.len()];
    lsq::residuals(&f.mono, &f.cheb, &f.norm, points, &mut r);
    let (mut ss, mut n, mut oi) = (0.0, 0usize, 0usize);
    for (i, ri) in r.iter().enumerate() {
        if f.outliers.get(oi) == Some(&i) {
            oi += 1;
            continue;
        }
        ss += ri * ri;
        n += 1;
    }
    f.fit_rmse_m = if n > 0 {
        (ss / n as f64).sqrt()
    } else {
        f64::NAN
    };
    Ok(f)
}
