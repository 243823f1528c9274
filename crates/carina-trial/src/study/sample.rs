//! The study's seeded random tissue models.
//!
//! Model `i` of a study with seed `S` has the seed [`model_seed`]`(S, i)`; everything random
//! about it derives from that one number, so any row can be re-run alone. Its tissue starts
//! from [`carina_tissue::random_config`] (base block, tumor diameter 16–24 mm, height 50–100 %
//! of the airway radius, eccentricity 0–0.6, 0–5 lobes, surface noise) and the study widens it
//! ([`StudyRanges`]): airway radius 8–12 mm, wall 1.2–2.5 mm, the tumor (and its hole) off the
//! airway axis by up to ±4 mm, the whole model tilted up to 10° in a random direction and
//! shifted along the airway by up to ±10 mm. The hole radius and the tumor height keep their
//! drawn share of the airway radius; the offset is drawn within what keeps the hole 1 mm inside
//! the lumen's edge (`|offset| + hole radius ≤ airway radius − 1 mm`).
//! The trachea is not a perfect half-pipe: cartilage rings of 3–5 mm period and 0.2–0.5 mm
//! relief (a random phase along the airway), and a gentle bend of the axis, curvature up to
//! 3 /m (a bend radius of 333 mm or more: at most ≈ 2 mm off straight at the pipe's ends) in a
//! random direction across the airway.

use carina_core::scene::{InjectedErrors, TissueConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The study's ranges (SI units) on top of `random_config`'s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StudyRanges {
    /// Airway (inner) radius (m).
    pub inner_radius_m: [f64; 2],
    /// Wall thickness (m).
    pub wall_thickness_m: [f64; 2],
    /// Largest tilt of the whole model from level (rad).
    pub max_tilt_rad: f64,
    /// Largest shift along the airway (m), either way.
    pub max_shift_m: f64,
    /// Largest offset of the tumor from the airway axis (m), either way.
    pub max_offset_y_m: f64,
    /// Cartilage ring period (m).
    pub ring_period_m: [f64; 2],
    /// Ring relief, crest to trough (m).
    pub ring_relief_m: [f64; 2],
    /// Largest curvature of the airway's axis (1/m).
    pub max_bend_per_m: f64,
}

/// The ranges: radius 8–12 mm, wall 1.2–2.5 mm, tilt ≤ 10°, shift ≤ ±10 mm, tumor
/// off the axis by ≤ ±4 mm, rings of 3–5 mm period and 0.2–0.5 mm relief, a bend of curvature
/// ≤ 3 /m.
pub const RANGES: StudyRanges = StudyRanges {
    inner_radius_m: [0.008, 0.012],
    wall_thickness_m: [0.0012, 0.0025],
    max_tilt_rad: 10.0 * std::f64::consts::PI / 180.0,
    max_shift_m: 0.010,
    max_offset_y_m: 0.004,
    ring_period_m: [0.003, 0.005],
    ring_relief_m: [0.0002, 0.0005],
    max_bend_per_m: 3.0,
};

/// The spread of the calibration and tool errors a study injects into each model (standard
/// deviations, SI units; each component drawn independently from a normal distribution). All
/// zero: every model keeps the template's `[errors]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ErrorSpread {
    /// Hand-eye translation, per axis (m).
    pub hand_eye_sigma_m: f64,
    /// Hand-eye rotation, per axis (rad).
    pub hand_eye_rotation_sigma_rad: f64,
    /// UR5↔UR10e registration translation, per axis (m).
    pub registration_sigma_m: f64,
    /// Fixed tool bend at the tip (m).
    pub tool_bend_sigma_m: f64,
}

impl ErrorSpread {
    /// True when nothing is drawn.
    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }
}

/// One standard normal draw (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The errors model `seed` gets under `spread`, on top of `base` (the template's): each
/// component with a spread is replaced by its draw, from a stream of its own so that the tissue
/// draw does not change with the error spread.
pub fn random_errors(seed: u64, spread: &ErrorSpread, base: &InjectedErrors) -> InjectedErrors {
    let mut rng = ChaCha8Rng::seed_from_u64(splitmix(seed ^ 0xE770_4E44_0000_0001));
    let mut out = *base;
    let draw3 = |sigma: f64, v: &mut [f64; 3], rng: &mut ChaCha8Rng| {
        if sigma > 0.0 {
            *v = [0; 3].map(|_| sigma * normal(rng));
        }
    };
    draw3(
        spread.hand_eye_sigma_m,
        &mut out.hand_eye.translation_m,
        &mut rng,
    );
    draw3(
        spread.hand_eye_rotation_sigma_rad,
        &mut out.hand_eye.rotation_rad,
        &mut rng,
    );
    draw3(
        spread.registration_sigma_m,
        &mut out.ur5_from_ur10e.translation_m,
        &mut rng,
    );
    if spread.tool_bend_sigma_m > 0.0 {
        out.tool_bend_m = spread.tool_bend_sigma_m * normal(&mut rng);
    }
    out
}

/// How far inside the lumen's edge an off-axis hole stays (m).
const HOLE_EDGE_MARGIN_M: f64 = 0.001;

/// SplitMix64's finalizer.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of model `index` of the study seeded `study_seed`: the scene's master seed and the
/// seed of its tissue draw.
pub fn model_seed(study_seed: u64, index: usize) -> u64 {
    splitmix(splitmix(study_seed) ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03))
}

/// The tissue of a study model seeded `seed` (see the module docs).
pub fn random_tissue(seed: u64) -> TissueConfig {
    random_tissue_in(seed, &RANGES)
}

/// The tissue of a model seeded `seed` within `ranges`.
pub fn random_tissue_in(seed: u64, ranges: &StudyRanges) -> TissueConfig {
    let mut cfg = carina_tissue::random_config(seed);
    let mut rng = ChaCha8Rng::seed_from_u64(splitmix(seed ^ 0x5757_0d1e_0000_0013));
    let t = &mut cfg.trachea;
    let hole_share = t.hole_radius_m / t.inner_radius_m;
    let height_share = cfg.tumor.height_m / t.inner_radius_m;
    let [r0, r1] = ranges.inner_radius_m;
    let [w0, w1] = ranges.wall_thickness_m;
    t.inner_radius_m = rng.random_range(r0..r1);
    t.wall_thickness_m = rng.random_range(w0..w1);
    t.hole_radius_m = t.inner_radius_m * hole_share;
    cfg.tumor.height_m = t.inner_radius_m * height_share;
    let tilt = rng.random_range(0.0..ranges.max_tilt_rad);
    let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
    let shift = rng.random_range(-ranges.max_shift_m..ranges.max_shift_m);
    // Roll then pitch about the world axes: the trachea's z leans `tilt` from up toward the
    // azimuth (exactly: cos tilt = cos roll · cos pitch; see `Params::tilt_deg`).
    cfg.pose.rpy_rad = [tilt * azimuth.cos(), tilt * azimuth.sin(), 0.0];
    cfg.pose.xyz_m = [shift, 0.0, 0.0];
    let room =
        (cfg.trachea.inner_radius_m - cfg.trachea.hole_radius_m - HOLE_EDGE_MARGIN_M).max(0.0);
    let reach = ranges.max_offset_y_m.min(room);
    cfg.tumor.offset_y_m = if reach > 0.0 {
        rng.random_range(-reach..reach)
    } else {
        0.0
    };
    let t = &mut cfg.trachea;
    t.ring_period_m = rng.random_range(ranges.ring_period_m[0]..ranges.ring_period_m[1]);
    t.ring_relief_m = rng.random_range(ranges.ring_relief_m[0]..ranges.ring_relief_m[1]);
    // A random phase: where along the airway the crests fall, relative to the hole.
    let ring_shift = rng.random_range(0.0..t.ring_period_m);
    let kappa = rng.random_range(0.0..ranges.max_bend_per_m);
    let toward = rng.random_range(0.0..std::f64::consts::TAU);
    t.bend_per_m = [kappa * toward.cos(), kappa * toward.sin()];
    t.ring_phase_m = ring_shift;
    cfg
}

/// The parameters of a tissue model that a study row reports (mm and degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// Tumor footprint diameter along the airway (mm).
    pub tumor_diameter_mm: f64,
    /// Tumor height above the lumen floor (mm).
    pub tumor_height_mm: f64,
    /// Footprint eccentricity.
    pub eccentricity: f64,
    /// Number of lobes.
    pub lobes: u32,
    /// Relative lobe amplitude.
    pub lobe_amplitude: f64,
    /// Relative surface-noise amplitude.
    pub noise_amplitude: f64,
    /// Airway (inner) radius (mm).
    pub inner_radius_mm: f64,
    /// Wall thickness (mm).
    pub wall_thickness_mm: f64,
    /// Radius of the central hole (mm).
    pub hole_radius_mm: f64,
    /// Angle between the trachea's up and the world's up (deg).
    pub tilt_deg: f64,
    /// Roll of the model (deg).
    pub roll_deg: f64,
    /// Pitch of the model (deg).
    pub pitch_deg: f64,
    /// Shift of the model along the world x, the airway (mm).
    pub shift_x_mm: f64,
    /// Offset of the tumor from the airway axis (mm).
    pub tumor_offset_y_mm: f64,
    /// Cartilage ring period (mm; 0 = smooth).
    pub ring_period_mm: f64,
    /// Ring relief, crest to trough (mm).
    pub ring_relief_mm: f64,
    /// Curvature of the airway's axis (1/m).
    pub bend_per_m: f64,
}

impl Params {
    /// The parameters of `cfg`.
    pub fn of(cfg: &TissueConfig) -> Self {
        let [roll, pitch, _] = cfg.pose.rpy_rad;
        let up = cfg.pose.to_pose() * nalgebra::Vector3::z();
        let t = &cfg.trachea;
        let u = &cfg.tumor;
        Self {
            tumor_diameter_mm: u.diameter_m * 1e3,
            tumor_height_mm: u.height_m * 1e3,
            eccentricity: u.eccentricity,
            lobes: u.lobes,
            lobe_amplitude: u.lobe_amplitude,
            noise_amplitude: u.noise_amplitude,
            inner_radius_mm: t.inner_radius_m * 1e3,
            wall_thickness_mm: t.wall_thickness_m * 1e3,
            hole_radius_mm: t.hole_radius_m * 1e3,
            tilt_deg: up.z.clamp(-1.0, 1.0).acos().to_degrees(),
            roll_deg: roll.to_degrees(),
            pitch_deg: pitch.to_degrees(),
            shift_x_mm: cfg.pose.xyz_m[0] * 1e3,
            tumor_offset_y_mm: u.offset_y_m * 1e3,
            ring_period_mm: t.ring_period_m * 1e3,
            ring_relief_mm: t.ring_relief_m * 1e3,
            bend_per_m: t.bend_per_m[0].hypot(t.bend_per_m[1]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_by_index_and_by_study() {
        let a: Vec<u64> = (0..100).map(|i| model_seed(1, i)).collect();
        let mut sorted = a.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), 100);
        assert_ne!(model_seed(1, 0), model_seed(2, 0));
        assert_eq!(model_seed(7, 42), model_seed(7, 42));
    }

    #[test]
    fn models_stay_in_the_ranges_and_validate() {
        let (mut tilts, mut offsets) = (Vec::new(), Vec::new());
        for i in 0..200 {
            let cfg = random_tissue(model_seed(3, i));
            cfg.validate("study model").unwrap();
            let p = Params::of(&cfg);
            assert!((8.0..12.0).contains(&p.inner_radius_mm), "{p:?}");
            assert!((1.2..2.5).contains(&p.wall_thickness_mm), "{p:?}");
            assert!(p.tilt_deg <= 10.0 + 1e-9, "{p:?}");
            assert!(p.shift_x_mm.abs() <= 10.0, "{p:?}");
            assert!(p.hole_radius_mm < p.inner_radius_mm, "{p:?}");
            assert!(p.tumor_offset_y_mm.abs() <= 4.0, "{p:?}");
            assert!(
                p.tumor_offset_y_mm.abs() + p.hole_radius_mm <= p.inner_radius_mm - 1.0 + 1e-9,
                "{p:?}"
            );
            assert!((3.0..5.0).contains(&p.ring_period_mm), "{p:?}");
            assert!((0.2..0.5).contains(&p.ring_relief_mm), "{p:?}");
            assert!(p.bend_per_m <= 3.0, "{p:?}");
            tilts.push(p.tilt_deg);
            offsets.push(p.tumor_offset_y_mm.abs());
        }
        // The draw covers the ranges, not a corner of them.
        let max = tilts.iter().cloned().fold(0.0, f64::max);
        assert!(max > 9.0, "largest tilt {max}°");
        let max = offsets.iter().cloned().fold(0.0, f64::max);
        assert!(max > 3.0, "largest offset {max} mm");
    }

    #[test]
    fn the_tilt_is_the_angle_of_the_trachea_up() {
        let mut cfg = random_tissue(5);
        cfg.pose.rpy_rad = [0.1, 0.0, 0.0];
        assert!((Params::of(&cfg).tilt_deg - 0.1f64.to_degrees()).abs() < 1e-9);
        cfg.pose.rpy_rad = [0.06, 0.08, 0.0];
        let exact = (0.06f64.cos() * 0.08f64.cos()).acos().to_degrees();
        assert!((Params::of(&cfg).tilt_deg - exact).abs() < 1e-9);
    }
}
