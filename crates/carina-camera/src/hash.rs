//! Deterministic hashing and value noise (seeded; independent of thread scheduling).

/// SplitMix64 finalizer.
#[inline]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform in `[0, 1)` from 64 random bits.
#[inline]
pub(crate) fn unit_f32(bits: u64) -> f32 {
    (bits >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Draws of one pixel's random stream that the shader uses (colour grain, the specular and
/// speckle decisions, the depth noise: at most four).
pub(crate) const PIXEL_DRAWS: usize = 4;

/// The first [`PIXEL_DRAWS`] uniforms in `[0, 1)` of the random stream of `pixel` in the
/// capture seeded `seed`: a counter-based stream (SplitMix64 over `state₀ + k·γ`, `state₀`
/// hashed from seed and pixel), so every pixel's draws are independent of the others and of
/// the thread that renders it. Branch-free and on plain integers, so a loop over pixels
/// vectorizes.
#[inline(always)]
pub(crate) fn pixel_draws(seed: u64, pixel: u64) -> [f32; PIXEL_DRAWS] {
    const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
    let s0 = mix64(seed ^ mix64(pixel.wrapping_mul(0xD6E8_FEB8_6659_FD93)));
    let mut u = [0.0; PIXEL_DRAWS];
    for (k, u) in u.iter_mut().enumerate() {
        *u = unit_f32(mix64(s0.wrapping_add(GAMMA.wrapping_mul(k as u64 + 1))));
    }
    u
}

/// The probability the depth noise's standard normal inverts ([`inverse_normal_cdf`]): the
/// uniform `u` moved off 0 and 1 by half a step of its 2⁻²⁴ grid.
#[inline(always)]
pub(crate) fn normal_p(u: f32) -> f64 {
    (f64::from(u) + 0.5 / 16_777_216.0).min(1.0 - 0.5 / 16_777_216.0)
}

/// Lower tail bound of Acklam's central region.
const P_LOW: f64 = 0.02425;

/// True when `p` lies in the central region of [`inverse_normal_cdf`] (no logarithm).
#[inline]
pub(crate) fn in_central_region(p: f64) -> bool {
    (P_LOW..=1.0 - P_LOW).contains(&p)
}

/// [`inverse_normal_cdf`] in its central region, `p` in `[P_LOW, 1 − P_LOW]`: a rational
/// function only, the form a vectorized loop evaluates for every lane.
#[allow(clippy::excessive_precision)] // the published coefficients
#[inline(always)]
pub(crate) fn inverse_normal_cdf_central(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    let q = p - 0.5;
    let r = q * q;
    (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
        / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
}

/// Acklam's inverse of the standard normal CDF for `p` in (0, 1).
#[allow(clippy::excessive_precision)] // the published coefficients
#[inline]
pub(crate) fn inverse_normal_cdf(p: f64) -> f64 {
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    if p < P_LOW {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - P_LOW {
        inverse_normal_cdf_central(p)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}

#[inline]
fn lattice(i: i32, j: i32, k: i32, seed: u64) -> f32 {
    let h = (i as u32 as u64)
        ^ ((j as u32 as u64) << 21)
        ^ ((k as u32 as u64) << 42)
        ^ seed.wrapping_mul(0x2545_F491_4F6C_DD1D);
    unit_f32(mix64(h))
}

/// `floor(x)` as an integer without a libm call (baseline x86-64 has no SSE4.1 `roundss`).
#[inline]
pub(crate) fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x { i - 1 } else { i }
}

/// Trilinear value noise in `[0, 1)` at `p` (lattice spacing 1).
#[inline]
pub(crate) fn value_noise3(p: [f32; 3], seed: u64) -> f32 {
    let (i, j, k) = (floor_i32(p[0]), floor_i32(p[1]), floor_i32(p[2]));
    let f = [i as f32, j as f32, k as f32];
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (u, v, w) = (s(p[0] - f[0]), s(p[1] - f[1]), s(p[2] - f[2]));
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = lerp(lattice(i, j, k, seed), lattice(i + 1, j, k, seed), u);
    let x10 = lerp(
        lattice(i, j + 1, k, seed),
        lattice(i + 1, j + 1, k, seed),
        u,
    );
    let x01 = lerp(
        lattice(i, j, k + 1, seed),
        lattice(i + 1, j, k + 1, seed),
        u,
    );
    let x11 = lerp(
        lattice(i, j + 1, k + 1, seed),
        lattice(i + 1, j + 1, k + 1, seed),
        u,
    );
    lerp(lerp(x00, x10, v), lerp(x01, x11, v), w)
}

/// Cheap per-cell grain in `[0, 1)` (no interpolation).
#[inline]
pub(crate) fn grain3(p: [f32; 3], seed: u64) -> f32 {
    lattice(floor_i32(p[0]), floor_i32(p[1]), floor_i32(p[2]), seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_stream_normals_have_unit_variance() {
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let x = inverse_normal_cdf(normal_p(pixel_draws(7, i)[3]));
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.02,
            "{mean} {var}"
        );
        // Inverse CDF against known quantiles.
        assert!((inverse_normal_cdf(0.975) - 1.959963985).abs() < 1e-8);
        assert!((inverse_normal_cdf(0.001) + 3.090232306).abs() < 1e-8);
        for x in [-2.5f32, -2.0, -0.1, 0.0, 0.7, 3.0] {
            assert_eq!(floor_i32(x), x.floor() as i32);
        }
        let a = value_noise3([0.3, 1.7, -2.2], 1);
        assert!((0.0..1.0).contains(&a));
        assert_eq!(a, value_noise3([0.3, 1.7, -2.2], 1));
    }
}
