//! Analytic trachea-like test clouds (NOT camera renderings).
//!
//! A half-pipe lying lumen-up along x, seen from above: `z = R − √(R² − y²)` across the airway
//! plus a gentle longitudinal sag and ripple, sampled on a jittered grid, with the central hole
//! under the tumor removed and Gaussian sensor noise on z. The surface is not a polynomial, so
//! the fit RMSE falls with degree and then levels off at the noise, as in the paper's study.
//! These clouds exist for tests and benches; clouds rendered by the synthetic camera come from
//! `carina-sim`.

use carina_core::scene::TracheaConfig;
use carina_core::{Frame, PointCloud};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Parameters of an analytic trachea cloud (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticTrachea {
    /// Extent along the airway (x).
    pub length_m: f64,
    /// Lumen radius.
    pub inner_radius_m: f64,
    /// The visible half-width across the airway as a fraction of the radius (< 1).
    pub half_width_fraction: f64,
    /// Radius of the hole at the centre (no points), 0 for none.
    pub hole_radius_m: f64,
    /// Longitudinal sag: z rises by this much at both ends.
    pub sag_m: f64,
    /// Amplitude of a longitudinal ripple (wavelength 30 mm).
    pub ripple_m: f64,
    /// Grid spacing.
    pub spacing_m: f64,
    /// Standard deviation of Gaussian noise on z.
    pub noise_sigma_m: f64,
    /// RNG seed (jitter and noise).
    pub seed: u64,
}

impl Default for SyntheticTrachea {
    fn default() -> Self {
        Self {
            length_m: 0.075,
            inner_radius_m: 0.010,
            half_width_fraction: 0.85,
            hole_radius_m: 0.007,
            sag_m: 0.001,
            ripple_m: 0.0003,
            spacing_m: 0.0004,
            noise_sigma_m: 0.0002,
            seed: 1,
        }
    }
}

impl SyntheticTrachea {
    /// Takes length, radius and hole from a scene's trachea.
    pub fn from_config(t: &TracheaConfig, seed: u64) -> Self {
        Self {
            length_m: t.length_m,
            inner_radius_m: t.inner_radius_m,
            hole_radius_m: t.hole_radius_m,
            seed,
            ..Self::default()
        }
    }

    /// The noise-free surface height at (x, y).
    pub fn height_m(&self, x: f64, y: f64) -> f64 {
        let r = self.inner_radius_m;
        let y = y.clamp(-r, r);
        let across = r - (r * r - y * y).sqrt();
        let t = 2.0 * x / self.length_m;
        let along =
            self.sag_m * t * t + self.ripple_m * (2.0 * std::f64::consts::PI * x / 0.03).sin();
        across + along
    }

    /// Samples the cloud (unorganized, tagged [`Frame::Trachea`]).
    pub fn generate(&self) -> PointCloud {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let noise = Normal::new(0.0, self.noise_sigma_m.max(0.0)).ok();
        let half_w = self.inner_radius_m * self.half_width_fraction;
        let nx = (self.length_m / self.spacing_m).round().max(1.0) as usize;
        let ny = (2.0 * half_w / self.spacing_m).round().max(1.0) as usize;
        let mut pts = Vec::with_capacity(nx * ny);
        for i in 0..nx {
            for j in 0..ny {
                let jx: f64 = rng.random_range(-0.3..0.3);
                let jy: f64 = rng.random_range(-0.3..0.3);
                let x = -0.5 * self.length_m + (i as f64 + 0.5 + jx) * self.spacing_m;
                let y = -half_w + (j as f64 + 0.5 + jy) * self.spacing_m;
                if x * x + y * y < self.hole_radius_m * self.hole_radius_m {
                    continue;
                }
                let n = match (&noise, self.noise_sigma_m > 0.0) {
                    (Some(d), true) => d.sample(&mut rng),
                    _ => 0.0,
                };
                pts.push(Point3::new(x, y, self.height_m(x, y) + n));
            }
        }
        PointCloud::new(Frame::Trachea, pts)
    }
}
