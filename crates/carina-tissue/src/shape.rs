//! The tumor shape: a lobed ellipsoid with seeded smooth noise on its radius.
//!
//! In normalized coordinates `q = ((x − cx)/a, (y − cy)/b, (z − cz)/c)` a point is inside when
//! `|q| ≤ R(q̂)`, with the radial profile
//!
//! `R(d) = 1 + A_lobe · sin²θ · cos(n·φ + φ₀) + A_noise · N(d)`
//!
//! where `θ` is the polar angle of `d` from +z, `φ` its azimuth, `n` the number of lobes, and
//! `N(d) ∈ [−1, 1]` a seeded smooth field on the unit sphere (a normalized sum of eight
//! low-frequency plane waves `cos(f_k·(d·v_k) + ψ_k)`). With no lobes and no noise this is the
//! exact ellipsoid of semi-axes `a, b, c`.

use carina_core::scene::TumorConfig;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const NOISE_WAVES: usize = 8;

/// A lobed, noisy ellipsoid (m).
#[derive(Debug, Clone, PartialEq)]
pub struct TumorShape {
    /// Centre (m).
    pub center_m: Point3<f64>,
    /// Semi-axes `a, b, c` (m) before the radial profile.
    pub semi_axes_m: Vector3<f64>,
    /// Number of lobes.
    pub lobes: u32,
    /// Lobe amplitude (relative).
    pub lobe_amplitude: f64,
    /// Lobe phase (rad).
    pub lobe_phase_rad: f64,
    /// Noise amplitude (relative).
    pub noise_amplitude: f64,
    waves: [(Vector3<f64>, f64, f64, f64); NOISE_WAVES],
}

impl TumorShape {
    /// An exact ellipsoid (no lobes, no noise).
    pub fn ellipsoid(center_m: Point3<f64>, semi_axes_m: Vector3<f64>) -> Self {
        Self {
            center_m,
            semi_axes_m,
            lobes: 0,
            lobe_amplitude: 0.0,
            lobe_phase_rad: 0.0,
            noise_amplitude: 0.0,
            waves: [(Vector3::z(), 0.0, 0.0, 0.0); NOISE_WAVES],
        }
    }

    /// The shape a [`TumorConfig`] describes, rooted at `floor_m` (the lumen floor on the
    /// airway axis): footprint semi-axes `d/2` along x and `d/2·√(1−e²)` along y, and the
    /// vertical semi-axis scaled so the top (θ = 0) is exactly `height_m` above `floor_m`.
    /// `seed` drives the lobe phase and the noise field.
    pub fn from_config(cfg: &TumorConfig, floor_m: Point3<f64>, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a = cfg.diameter_m / 2.0;
        let b = a
            * (1.0f64 - cfg.eccentricity * cfg.eccentricity)
                .max(0.0)
                .sqrt();
        let lobe_phase_rad = rng.random_range(0.0..std::f64::consts::TAU);
        let mut waves = [(Vector3::z(), 0.0, 0.0, 0.0); NOISE_WAVES];
        for w in &mut waves {
            let v = loop {
                let v = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let n = v.norm();
                if n > 0.1 && n <= 1.0 {
                    break v / n;
                }
            };
            let freq = rng.random_range(1.5..4.0);
            let phase = rng.random_range(0.0..std::f64::consts::TAU);
            let weight = rng.random_range(0.5..1.0);
            *w = (v, freq, phase, weight);
        }
        let mut shape = Self {
            center_m: floor_m,
            semi_axes_m: Vector3::new(a, b, 1.0),
            lobes: cfg.lobes,
            lobe_amplitude: cfg.lobe_amplitude,
            lobe_phase_rad,
            noise_amplitude: cfg.noise_amplitude,
            waves,
        };
        let top = shape.radial_profile(&Vector3::z());
        shape.semi_axes_m.z = cfg.height_m / top.max(1e-6);
        shape
    }

    /// `R(d)` for a unit direction `d` in normalized coordinates.
    pub fn radial_profile(&self, d: &Vector3<f64>) -> f64 {
        let mut r = 1.0;
        if self.lobes > 0 && self.lobe_amplitude != 0.0 {
            let sin2 = (d.x * d.x + d.y * d.y).min(1.0);
            let phi = d.y.atan2(d.x);
            r += self.lobe_amplitude * sin2 * (self.lobes as f64 * phi + self.lobe_phase_rad).cos();
        }
        if self.noise_amplitude != 0.0 {
            let (mut sum, mut wsum) = (0.0, 0.0);
            for (v, f, p, w) in &self.waves {
                sum += w * (f * d.dot(v) + p).cos();
                wsum += w;
            }
            r += self.noise_amplitude * sum / wsum;
        }
        r
    }

    /// The largest `R` can reach: bounds the shape by the box `centre ± R_max·semi_axes`.
    pub fn max_profile(&self) -> f64 {
        1.0 + self.lobe_amplitude.abs() + self.noise_amplitude.abs()
    }

    /// True when `p` lies inside the shape.
    #[inline]
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        let d = p - self.center_m;
        let q = Vector3::new(
            d.x / self.semi_axes_m.x,
            d.y / self.semi_axes_m.y,
            d.z / self.semi_axes_m.z,
        );
        let n2 = q.norm_squared();
        if n2 <= 1e-24 {
            return true;
        }
        let lo = 1.0 - self.lobe_amplitude.abs() - self.noise_amplitude.abs();
        if lo > 0.0 && n2 <= lo * lo {
            return true;
        }
        let hi = self.max_profile();
        if n2 > hi * hi {
            return false;
        }
        let n = n2.sqrt();
        n <= self.radial_profile(&(q / n))
    }

    /// Analytic volume of the plain ellipsoid `4/3·π·a·b·c` (m³), exact without lobes/noise.
    pub fn ellipsoid_volume_m3(&self) -> f64 {
        4.0 / 3.0
            * std::f64::consts::PI
            * self.semi_axes_m.x
            * self.semi_axes_m.y
            * self.semi_axes_m.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> TumorConfig {
        TumorConfig {
            diameter_m: 0.02,
            height_m: 0.008,
            eccentricity: 0.4,
            lobes: 3,
            lobe_amplitude: 0.2,
            noise_amplitude: 0.1,
            shape_seed: 7,
            offset_y_m: 0.0,
        }
    }

    #[test]
    fn top_is_at_the_configured_height() {
        let s = TumorShape::from_config(&cfg(), Point3::new(0.0, 0.0, -0.01), 3);
        let top = Point3::new(0.0, 0.0, -0.01 + 0.008);
        assert!(s.contains(&(top - Vector3::z() * 1e-7)));
        assert!(!s.contains(&(top + Vector3::z() * 1e-7)));
    }

    #[test]
    fn profile_stays_within_its_bound_and_seed_matters() {
        let a = TumorShape::from_config(&cfg(), Point3::origin(), 1);
        let b = TumorShape::from_config(&cfg(), Point3::origin(), 2);
        let mut differ = false;
        for i in 0..500 {
            let t = i as f64 * 0.37;
            let d = Vector3::new(
                t.cos() * (0.3 * t).sin(),
                t.sin() * (0.3 * t).sin(),
                (0.3 * t).cos(),
            );
            let d = d.normalize();
            let r = a.radial_profile(&d);
            assert!(r <= a.max_profile() + 1e-12 && r >= 2.0 - a.max_profile() - 1e-12);
            differ |= (r - b.radial_profile(&d)).abs() > 1e-6;
        }
        assert!(differ);
    }
}
