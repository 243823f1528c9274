//! One-pass least squares: Chebyshev moments → normal equations → equilibrated Cholesky with
//! iterative refinement.
//!
//! For the tensor basis `φ_ij = T_i(u) T_j(v)` the product rule `T_a T_b = (T_{a+b} + T_{|a−b|})/2`
//! makes every Gram entry a sum of four moments `C_pq = Σ w T_p(u) T_q(v)`, with `p ≤ 2M`,
//! `q ≤ 2N`, `p + q ≤ 2·max(M, N)` — 66 moments for poly55 instead of 231 Gram products. The pass
//! runs over blocks of 32 points whose Chebyshev tables stay in L1, with LANES partial sums per
//! accumulator kept in registers (vectorizes; no `powf`).
//!
//! Accuracy: the Gram of a Chebyshev basis on the normalized box is well conditioned (its
//! condition estimate is returned and checked), the system is equilibrated to unit diagonal,
//! factored by Cholesky, and refined twice against the unscaled system. Tests compare the result
//! with a Householder QR of the full design matrix at degree 10 (`tests/accuracy.rs`).

use crate::basis::cheb;
use nalgebra::Point3;

/// Independent partial sums per accumulator (vector lanes).
pub(crate) const LANES: usize = 4;
/// Points per block of the accumulation loop (the Chebyshev tables of a block stay in L1).
const BLOCK: usize = 32;

/// `s + x·y`, fused (one rounding) when `FMA` — only instantiated with `FMA = true` inside
/// functions compiled with the `fma` target feature, where it is one instruction.
#[inline(always)]
fn madd<const FMA: bool>(s: f64, x: f64, y: f64) -> f64 {
    if FMA { x.mul_add(y, s) } else { s + x * y }
}

#[inline(always)]
fn add(a: &mut [f64; LANES], d: [f64; LANES]) {
    for l in 0..LANES {
        a[l] += d[l];
    }
}

/// `Σ_k x_k y_k` over a block, as LANES partial sums kept in registers.
#[inline(always)]
fn dot<const FMA: bool>(x: &[f64; BLOCK], y: &[f64; BLOCK]) -> [f64; LANES] {
    let mut s = [0.0; LANES];
    for c in 0..BLOCK / LANES {
        for l in 0..LANES {
            s[l] = madd::<FMA>(s[l], x[c * LANES + l], y[c * LANES + l]);
        }
    }
    s
}

/// `Σ_k y_k` over a block, as LANES partial sums.
#[inline(always)]
fn sum_block(y: &[f64; BLOCK]) -> [f64; LANES] {
    let mut s = [0.0; LANES];
    for c in 0..BLOCK / LANES {
        for l in 0..LANES {
            s[l] += y[c * LANES + l];
        }
    }
    s
}

/// Two dot products sharing `y` (one load of `y` per two multiply-adds).
#[inline(always)]
fn dot2<const FMA: bool>(
    x0: &[f64; BLOCK],
    x1: &[f64; BLOCK],
    y: &[f64; BLOCK],
) -> ([f64; LANES], [f64; LANES]) {
    let mut s0 = [0.0; LANES];
    let mut s1 = [0.0; LANES];
    for c in 0..BLOCK / LANES {
        for l in 0..LANES {
            let yy = y[c * LANES + l];
            s0[l] = madd::<FMA>(s0[l], x0[c * LANES + l], yy);
            s1[l] = madd::<FMA>(s1[l], x1[c * LANES + l], yy);
        }
    }
    (s0, s1)
}
/// Longest Chebyshev table: 2 · MAX_DEGREE + 1.
const TMAX: usize = 21;
/// Smallest admissible Cholesky pivot of the unit-diagonal Gram (a smaller one means the points
/// do not determine the model: collinear points, too few distinct positions).
pub(crate) const PIVOT_TOL: f64 = 1e-12;

/// Centre and half-extent of the (x, y) box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Norm {
    pub c: [f64; 2],
    pub s: [f64; 2],
}

/// The normal equations of one fit.
pub(crate) struct Normal {
    pub gram: Vec<f64>,
    /// `Σ w (z − z0) φ`: the right-hand side for heights relative to `z0`.
    pub rhs: Vec<f64>,
    pub m: usize,
    /// Height offset subtracted before accumulating (the first point's z), so that
    /// `Σ w (z − z0)²` stays small and the residual identity below keeps its digits.
    pub z0: f64,
    /// `Σ w (z − z0)²`.
    pub zz: f64,
}

/// Moment index tables for a model.
pub(crate) struct Plan {
    pub mono: Vec<(u8, u8)>,
    pub pmax: usize,
    pub qmax: usize,
    /// The (p, q) moments needed.
    pub moments: Vec<(u8, u8)>,
}

impl Plan {
    pub(crate) fn new(mono: Vec<(u8, u8)>, mdeg: usize, ndeg: usize) -> Self {
        let d = mdeg.max(ndeg);
        let (pmax, qmax) = (2 * mdeg, 2 * ndeg);
        let mut moments = Vec::new();
        for q in 0..=qmax {
            for p in 0..=pmax {
                if p + q <= 2 * d {
                    moments.push((p as u8, q as u8));
                }
            }
        }
        Self {
            mono,
            pmax,
            qmax,
            moments,
        }
    }
}

/// Accumulates the normal equations over `points` (optionally weighted) in one pass.
///
/// On x86-64 CPUs with AVX2 and FMA (detected at run time) the pass runs in a copy compiled for
/// them: 4-wide fused multiply-adds. Elsewhere it runs the portable copy (SSE2 on x86-64).
/// The two differ only in rounding (fused vs separate multiply-add), far below the accuracy
/// check of [`solve`]; on one machine a fit is always bit-for-bit repeatable.
pub(crate) fn normal_equations(
    plan: &Plan,
    points: &[Point3<f64>],
    weights: Option<&[f64]>,
    norm: &Norm,
) -> Normal {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the only precondition of calling a `#[target_feature]` function is that the
        // CPU has those features, which was just checked.
        #[allow(unsafe_code)]
        return unsafe { normal_equations_avx2_fma(plan, points, weights, norm) };
    }
    normal_equations_body::<false>(plan, points, weights, norm)
}

/// [`normal_equations_body`] compiled for AVX2 + FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn normal_equations_avx2_fma(
    plan: &Plan,
    points: &[Point3<f64>],
    weights: Option<&[f64]>,
    norm: &Norm,
) -> Normal {
    normal_equations_body::<true>(plan, points, weights, norm)
}

#[inline(always)]
fn normal_equations_body<const FMA: bool>(
    plan: &Plan,
    points: &[Point3<f64>],
    weights: Option<&[f64]>,
    norm: &Norm,
) -> Normal {
    let nm = plan.moments.len();
    let m = plan.mono.len();
    let mut acc = vec![[0.0f64; LANES]; nm];
    let mut accb = vec![[0.0f64; LANES]; m];
    let mut tu = [[0.0f64; BLOCK]; TMAX];
    let mut tv = [[0.0f64; BLOCK]; TMAX];
    let mut tz = [[0.0f64; BLOCK]; TMAX];
    let isx = 1.0 / norm.s[0];
    let isy = 1.0 / norm.s[1];
    let (pmax, qmax) = (plan.pmax, plan.qmax);
    let ymax = plan
        .mono
        .iter()
        .map(|&(_, j)| j as usize)
        .max()
        .unwrap_or(0);
    // Moments grouped by q (the order of `plan.moments`), right-hand sides grouped by j.
    let mut by_q: Vec<(usize, usize)> = Vec::new(); // (q, number of p values)
    for &(_, q) in &plan.moments {
        match by_q.last_mut() {
            Some((lq, n)) if *lq == q as usize => *n += 1,
            _ => by_q.push((q as usize, 1)),
        }
    }
    let mut rhs_order: Vec<usize> = (0..m).collect();
    rhs_order.sort_by_key(|&r| (plan.mono[r].1, plan.mono[r].0));
    let z0 = points.first().map_or(0.0, |p| p.z);
    let mut zz = [0.0f64; LANES];
    for (b, chunk) in points.chunks(BLOCK).enumerate() {
        let mut u = [0.0; BLOCK];
        let mut v = [0.0; BLOCK];
        let mut w = [0.0; BLOCK];
        let mut z = [0.0; BLOCK];
        for (k, p) in chunk.iter().enumerate() {
            u[k] = (p.x - norm.c[0]) * isx;
            v[k] = (p.y - norm.c[1]) * isy;
            z[k] = p.z - z0;
        }
        let n = chunk.len();
        match weights {
            Some(ws) => w[..n].copy_from_slice(&ws[b * BLOCK..b * BLOCK + n]),
            None => w[..n].fill(1.0),
        }
        let u2 = u.map(|x| 2.0 * x);
        let v2 = v.map(|x| 2.0 * x);
        tu[0] = [1.0; BLOCK];
        tu[1] = u;
        for p in 2..=pmax {
            for k in 0..BLOCK {
                tu[p][k] = u2[k] * tu[p - 1][k] - tu[p - 2][k];
            }
        }
        // Weighted T_q(v): the recurrence is linear, so start it from w and w·v.
        tv[0] = w;
        for k in 0..BLOCK {
            tv[1][k] = w[k] * v[k];
        }
        for q in 2..=qmax {
            for k in 0..BLOCK {
                tv[q][k] = v2[k] * tv[q - 1][k] - tv[q - 2][k];
            }
        }
        for q in 0..=ymax {
            for k in 0..BLOCK {
                tz[q][k] = z[k] * tv[q][k];
            }
        }
        add(&mut zz, dot::<FMA>(&z, &tz[0]));
        let mut s = 0;
        for &(q, np) in &by_q {
            let y = &tv[q];
            // T_0 = 1: the p = 0 moment is a plain sum.
            add(&mut acc[s], sum_block(y));
            s += 1;
            let mut p = 1;
            while p + 1 < np {
                let (d0, d1) = dot2::<FMA>(&tu[p], &tu[p + 1], y);
                add(&mut acc[s], d0);
                add(&mut acc[s + 1], d1);
                s += 2;
                p += 2;
            }
            if p < np {
                add(&mut acc[s], dot::<FMA>(&tu[p], y));
                s += 1;
            }
        }
        let mut k = 0;
        while k < rhs_order.len() {
            let r0 = rhs_order[k];
            let (i0, j0) = (plan.mono[r0].0 as usize, plan.mono[r0].1 as usize);
            let y = &tz[j0];
            match rhs_order.get(k + 1) {
                Some(&r1) if plan.mono[r1].1 as usize == j0 && i0 != 0 => {
                    let (d0, d1) = dot2::<FMA>(&tu[i0], &tu[plan.mono[r1].0 as usize], y);
                    add(&mut accb[r0], d0);
                    add(&mut accb[r1], d1);
                    k += 2;
                }
                _ => {
                    let d = if i0 == 0 {
                        sum_block(y)
                    } else {
                        dot::<FMA>(&tu[i0], y)
                    };
                    add(&mut accb[r0], d);
                    k += 1;
                }
            }
        }
    }
    let sum = |a: &[f64; LANES]| a.iter().sum::<f64>();
    let w = qmax + 1;
    let mut mom = vec![0.0; (pmax + 1) * w];
    for (a, &(p, q)) in acc.iter().zip(&plan.moments) {
        mom[p as usize * w + q as usize] = sum(a);
    }
    let c = |p: usize, q: usize| mom[p * w + q];
    let mut gram = vec![0.0; m * m];
    for a in 0..m {
        let (i, j) = (plan.mono[a].0 as usize, plan.mono[a].1 as usize);
        for bb in a..m {
            let (k, l) = (plan.mono[bb].0 as usize, plan.mono[bb].1 as usize);
            let (sp, dp) = (i + k, i.abs_diff(k));
            let (sq, dq) = (j + l, j.abs_diff(l));
            let g = 0.25 * (c(sp, sq) + c(sp, dq) + c(dp, sq) + c(dp, dq));
            gram[a * m + bb] = g;
            gram[bb * m + a] = g;
        }
    }
    Normal {
        gram,
        rhs: accb.iter().map(sum).collect(),
        m,
        z0,
        zz: sum(&zz),
    }
}

/// Solution of the normal equations with diagnostics.
pub(crate) struct Solved {
    /// Coefficients (for z itself: `z0` is added back to the constant term).
    pub x: Vec<f64>,
    /// Weighted residual sum of squares from the identity `Σ w r² = Σ w z'² − xᵀb` (z' = z − z0),
    /// when the cancellation is mild (`Σ w r² ≥ 1e-4 Σ w z'²`, i.e. RMSE ≥ 1 % of the height
    /// relief): it then agrees with the residual sum to ~1e-9 typically (rounding of sums of
    /// n terms grows like √n ε) and 1e-6 in the worst case at 10⁵ points. Otherwise None and
    /// the caller sums the residuals.
    pub ssr: Option<f64>,
    /// 2-norm condition number of the equilibrated (unit-diagonal) Gram, estimated by 30 power
    /// and 30 inverse-power iterations.
    pub condition_estimate: f64,
}

/// Solves `G x = b`; `Err((index, pivot))` when a pivot falls below [`PIVOT_TOL`].
pub(crate) fn solve(ne: &Normal) -> Result<Solved, (usize, f64)> {
    let m = ne.m;
    let g = &ne.gram;
    let d: Vec<f64> = (0..m)
        .map(|a| {
            let v = g[a * m + a];
            if v > 0.0 { 1.0 / v.sqrt() } else { 0.0 }
        })
        .collect();
    // Cholesky of D G D (lower triangle, row-major).
    let mut l = vec![0.0; m * m];
    for a in 0..m {
        for b in 0..=a {
            let mut s = g[a * m + b] * d[a] * d[b];
            for k in 0..b {
                s -= l[a * m + k] * l[b * m + k];
            }
            if a == b {
                if s.is_nan() || s <= PIVOT_TOL {
                    return Err((a, s));
                }
                l[a * m + a] = s.sqrt();
            } else {
                l[a * m + b] = s / l[b * m + b];
            }
        }
    }
    let chol_solve = |rhs: &[f64]| -> Vec<f64> {
        let mut y: Vec<f64> = (0..m).map(|a| rhs[a] * d[a]).collect();
        for a in 0..m {
            let mut s = y[a];
            for k in 0..a {
                s -= l[a * m + k] * y[k];
            }
            y[a] = s / l[a * m + a];
        }
        for a in (0..m).rev() {
            let mut s = y[a];
            for k in a + 1..m {
                s -= l[k * m + a] * y[k];
            }
            y[a] = s / l[a * m + a];
        }
        (0..m).map(|a| y[a] * d[a]).collect()
    };
    let mut x = chol_solve(&ne.rhs);
    for _ in 0..2 {
        let r: Vec<f64> = (0..m)
            .map(|a| ne.rhs[a] - (0..m).map(|b| g[a * m + b] * x[b]).sum::<f64>())
            .collect();
        let dx = chol_solve(&r);
        for (xi, di) in x.iter_mut().zip(dx) {
            *xi += di;
        }
    }
    let ssr = ne.zz - x.iter().zip(&ne.rhs).map(|(a, b)| a * b).sum::<f64>();
    let ssr = (ssr >= 1e-4 * ne.zz && ssr.is_finite()).then_some(ssr);
    // The constant basis function is T_0 T_0 = 1 (always the first monomial).
    if let Some(c0) = x.first_mut() {
        *c0 += ne.z0;
    }
    // Condition estimate of A = D G D: λmax by power iteration, λmin by inverse iteration.
    let a_mul = |x: &[f64]| -> Vec<f64> {
        (0..m)
            .map(|r| (0..m).map(|c| g[r * m + c] * d[r] * d[c] * x[c]).sum())
            .collect()
    };
    let l_solve = |rhs: &[f64]| -> Vec<f64> {
        let mut y = rhs.to_vec();
        for a in 0..m {
            let mut s = y[a];
            for k in 0..a {
                s -= l[a * m + k] * y[k];
            }
            y[a] = s / l[a * m + a];
        }
        for a in (0..m).rev() {
            let mut s = y[a];
            for k in a + 1..m {
                s -= l[k * m + a] * y[k];
            }
            y[a] = s / l[a * m + a];
        }
        y
    };
    let power = |op: &dyn Fn(&[f64]) -> Vec<f64>| -> f64 {
        let mut v: Vec<f64> = (0..m).map(|k| 1.0 + 0.1 * (k as f64).sin()).collect();
        let mut lambda = 0.0;
        for _ in 0..30 {
            let w = op(&v);
            let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm == 0.0 || !norm.is_finite() {
                break;
            }
            let vn = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            lambda = norm / vn;
            v = w.into_iter().map(|x| x / norm).collect();
        }
        lambda
    };
    let lmax = power(&a_mul);
    let inv_lmin = power(&l_solve);
    Ok(Solved {
        x,
        ssr,
        condition_estimate: lmax * inv_lmin,
    })
}

/// Evaluates `Σ c_ij T_i(u) T_j(v)` at normalized coordinates.
#[inline]
pub(crate) fn eval_cheb(mono: &[(u8, u8)], coef: &[f64], u: f64, v: f64) -> f64 {
    let mut tu = [0.0; 11];
    let mut tv = [0.0; 11];
    cheb(u, &mut tu);
    cheb(v, &mut tv);
    mono.iter()
        .zip(coef)
        .map(|(&(i, j), &c)| c * tu[i as usize] * tv[j as usize])
        .sum()
}

/// Residuals `z − Σ c_ij T_i(u) T_j(v)` of all points into `out` (blocked, vectorizes).
pub(crate) fn residuals(
    mono: &[(u8, u8)],
    coef: &[f64],
    norm: &Norm,
    points: &[Point3<f64>],
    out: &mut [f64],
) {
    let mdeg = mono.iter().map(|&(i, _)| i as usize).max().unwrap_or(0);
    let ndeg = mono.iter().map(|&(_, j)| j as usize).max().unwrap_or(0);
    let mut tu = [[0.0f64; BLOCK]; TMAX];
    let mut tv = [[0.0f64; BLOCK]; TMAX];
    let isx = 1.0 / norm.s[0];
    let isy = 1.0 / norm.s[1];
    for (chunk, res) in points.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
        let mut u = [0.0; BLOCK];
        let mut v = [0.0; BLOCK];
        for (k, p) in chunk.iter().enumerate() {
            u[k] = (p.x - norm.c[0]) * isx;
            v[k] = (p.y - norm.c[1]) * isy;
        }
        tu[0] = [1.0; BLOCK];
        tu[1] = u;
        tv[0] = [1.0; BLOCK];
        tv[1] = v;
        for p in 2..=mdeg {
            for k in 0..BLOCK {
                tu[p][k] = 2.0 * u[k] * tu[p - 1][k] - tu[p - 2][k];
            }
        }
        for q in 2..=ndeg {
            for k in 0..BLOCK {
                tv[q][k] = 2.0 * v[k] * tv[q - 1][k] - tv[q - 2][k];
            }
        }
        let mut acc = [0.0; BLOCK];
        for (&(i, j), &c) in mono.iter().zip(coef) {
            let (x, y) = (&tu[i as usize], &tv[j as usize]);
            for k in 0..BLOCK {
                acc[k] += c * x[k] * y[k];
            }
        }
        for (k, (r, p)) in res.iter_mut().zip(chunk).enumerate() {
            *r = p.z - acc[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SurfaceModel;
    use crate::synthetic::SyntheticTrachea;

    /// The dispatched pass (AVX2/FMA where the CPU has it) and the portable pass give the same
    /// normal equations up to rounding, weighted and unweighted, for a tail block too.
    #[test]
    fn dispatched_and_portable_passes_agree() {
        let pts: Vec<Point3<f64>> = SyntheticTrachea::default()
            .generate()
            .points_m
            .into_iter()
            .take(10_007)
            .collect();
        let w: Vec<f64> = (0..pts.len())
            .map(|i| 0.25 + (i % 7) as f64 * 0.1)
            .collect();
        for name in ["poly55", "poly1010", "poly31"] {
            let model = SurfaceModel::parse(name).expect("model name");
            let plan = Plan::new(
                model.monomials(),
                model.x_degree as usize,
                model.y_degree as usize,
            );
            let norm = Norm {
                c: [0.001, -0.002],
                s: [0.04, 0.02],
            };
            for weights in [None, Some(&w[..])] {
                let a = normal_equations(&plan, &pts, weights, &norm);
                let b = normal_equations_body::<false>(&plan, &pts, weights, &norm);
                let scale = b.gram.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (x, y) in a.gram.iter().zip(&b.gram) {
                    assert!((x - y).abs() <= 1e-12 * scale, "{name}: gram {x} vs {y}");
                }
                let rscale = b.rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (x, y) in a.rhs.iter().zip(&b.rhs) {
                    assert!((x - y).abs() <= 1e-12 * rscale, "{name}: rhs {x} vs {y}");
                }
                assert!((a.zz - b.zz).abs() <= 1e-12 * b.zz);
            }
        }
    }
}
