//! Chebyshev tensor basis on the normalized square, and conversion to monomials.
//!
//! A fit works in `u = (x − cx) / sx`, `v = (y − cy) / sy`, where `c` is the centre and `s` the
//! half-extent of the points' bounding box, so `u, v ∈ [−1, 1]`. The surface is
//! `z = Σ c_ij T_i(u) T_j(v)` over the model's exponent set. Chebyshev polynomials keep the
//! least-squares system well conditioned at degree 10, where raw monomials would not; values come
//! from the three-term recurrence (no `powf`).

/// Fills `t[0..len]` with `T_k(u)`.
#[inline]
pub(crate) fn cheb(u: f64, t: &mut [f64]) {
    if t.is_empty() {
        return;
    }
    t[0] = 1.0;
    if t.len() > 1 {
        t[1] = u;
    }
    for k in 2..t.len() {
        t[k] = 2.0 * u * t[k - 1] - t[k - 2];
    }
}

/// Fills `t` with `T_k(u)` and `d` with `T_k'(u)` (same length).
pub(crate) fn cheb_deriv(u: f64, t: &mut [f64], d: &mut [f64]) {
    cheb(u, t);
    if d.is_empty() {
        return;
    }
    d[0] = 0.0;
    if d.len() > 1 {
        d[1] = 1.0;
    }
    for k in 2..d.len() {
        d[k] = 2.0 * t[k - 1] + 2.0 * u * d[k - 1] - d[k - 2];
    }
}

/// Monomial coefficients of `T_0 … T_n`: row `i` holds `T_i(u) = Σ_k rows[i][k] u^k`.
pub(crate) fn cheb_to_power(n: usize) -> Vec<Vec<f64>> {
    let mut rows = vec![vec![0.0; n + 1]; n + 1];
    rows[0][0] = 1.0;
    if n >= 1 {
        rows[1][1] = 1.0;
    }
    for i in 2..=n {
        for k in 0..=n {
            let up = if k > 0 { 2.0 * rows[i - 1][k - 1] } else { 0.0 };
            rows[i][k] = up - rows[i - 2][k];
        }
    }
    rows
}

/// Binomial coefficients `C(k, m)` for `k, m ≤ n`.
fn binomials(n: usize) -> Vec<Vec<f64>> {
    let mut c = vec![vec![0.0; n + 1]; n + 1];
    for k in 0..=n {
        c[k][0] = 1.0;
        for m in 1..=k {
            c[k][m] = c[k - 1][m - 1] + if m < k { c[k - 1][m] } else { 0.0 };
        }
    }
    c
}

/// Converts Chebyshev coefficients over `mono` to monomial coefficients in (u, v).
pub(crate) fn to_normalized_monomials(mono: &[(u8, u8)], cheb_coef: &[f64]) -> Vec<f64> {
    let n = mono
        .iter()
        .map(|&(i, j)| i.max(j) as usize)
        .max()
        .unwrap_or(0);
    let t = cheb_to_power(n);
    let mut grid = vec![vec![0.0; n + 1]; n + 1];
    for (&(i, j), &c) in mono.iter().zip(cheb_coef) {
        let (i, j) = (i as usize, j as usize);
        for k in 0..=i {
            for l in 0..=j {
                grid[k][l] += c * t[i][k] * t[j][l];
            }
        }
    }
    mono.iter()
        .map(|&(k, l)| grid[k as usize][l as usize])
        .collect()
}

/// Expands monomial coefficients in (u, v) to monomial coefficients in (x, y), where
/// `u = (x − cx)/sx`, `v = (y − cy)/sy`.
pub(crate) fn to_raw_monomials(mono: &[(u8, u8)], b: &[f64], c: [f64; 2], s: [f64; 2]) -> Vec<f64> {
    let n = mono
        .iter()
        .map(|&(i, j)| i.max(j) as usize)
        .max()
        .unwrap_or(0);
    let bin = binomials(n);
    // ux[k][m]: coefficient of x^m in u^k.
    let expand = |centre: f64, scale: f64| -> Vec<Vec<f64>> {
        (0..=n)
            .map(|k| {
                (0..=n)
                    .map(|m| {
                        if m > k {
                            0.0
                        } else {
                            bin[k][m] * (-centre).powi((k - m) as i32) / scale.powi(k as i32)
                        }
                    })
                    .collect()
            })
            .collect()
    };
    let ux = expand(c[0], s[0]);
    let vy = expand(c[1], s[1]);
    let mut grid = vec![vec![0.0; n + 1]; n + 1];
    for (&(k, l), &bk) in mono.iter().zip(b) {
        let (k, l) = (k as usize, l as usize);
        for m in 0..=k {
            for q in 0..=l {
                grid[m][q] += bk * ux[k][m] * vy[l][q];
            }
        }
    }
    mono.iter()
        .map(|&(m, q)| grid[m as usize][q as usize])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recurrence_matches_cosine_form_and_derivative() {
        let mut t = [0.0; 11];
        let mut d = [0.0; 11];
        for &u in &[-1.0, -0.7, 0.0, 0.31, 0.99] {
            cheb_deriv(u, &mut t, &mut d);
            let th = f64::acos(u);
            for k in 0..11 {
                assert!((t[k] - (k as f64 * th).cos()).abs() < 1e-12);
                let h = 1e-6;
                let mut tp = [0.0; 11];
                let mut tm = [0.0; 11];
                cheb((u + h).min(1.0), &mut tp);
                cheb((u - h).max(-1.0), &mut tm);
                let fd = (tp[k] - tm[k]) / ((u + h).min(1.0) - (u - h).max(-1.0));
                assert!((d[k] - fd).abs() < 1e-4 * (1.0 + d[k].abs()), "k {k} u {u}");
            }
        }
    }

    #[test]
    fn power_form_matches_recurrence() {
        let rows = cheb_to_power(10);
        let mut t = [0.0; 11];
        cheb(0.37, &mut t);
        for i in 0..=10 {
            let p: f64 = (0..=10).map(|k| rows[i][k] * 0.37f64.powi(k as i32)).sum();
            assert!((p - t[i]).abs() < 1e-13);
        }
    }
}
