//! The kerf model: how wide and deep the electrocautery cuts at a power and speed.
//!
//! It lives here because both sides use it: the tissue model ablates with it and the planner
//! keeps the kerf floor — the tip minus the kerf radius — a clearance above the fitted wall.
//! The derivation (energy per vaporized volume) is in `carina-tissue`'s crate docs.

use crate::scene::CauteryConfig;
use serde::{Deserialize, Serialize};

/// Speeds below this are treated as this speed (a dwelling tip; m/s).
pub const MIN_SPEED_M_PER_S: f64 = 0.0005;

/// Kerf and char sizes that follow from the linear energy density `P / v`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KerfModel {
    /// Delivered energy per unit tip path length `P / max(v, v_min)` (J/m).
    pub linear_energy_j_per_m: f64,
    /// Radius around the energized electrode segment inside which tissue vaporizes (m).
    pub kerf_radius_m: f64,
    /// Thickness of the char layer beyond the kerf (m).
    pub char_thickness_m: f64,
}

impl KerfModel {
    /// `E' = P / max(v, v_min)`; vaporized area `A = η·E'/e_v`; kerf radius
    /// `r_k = √(r_e² + A/π)`; char thickness `t_c = k_c·E'`. Zero power gives no kerf.
    pub fn new(power_w: f64, speed_m_per_s: f64, c: &CauteryConfig) -> Self {
        if power_w <= 0.0 {
            return Self {
                linear_energy_j_per_m: 0.0,
                kerf_radius_m: 0.0,
                char_thickness_m: 0.0,
            };
        }
        let e = power_w / speed_m_per_s.max(MIN_SPEED_M_PER_S);
        let area = c.efficiency * e / c.vaporization_energy_j_per_m3;
        Self {
            linear_energy_j_per_m: e,
            kerf_radius_m: (c.electrode_radius_m.powi(2) + area / std::f64::consts::PI).sqrt(),
            char_thickness_m: c.char_m_per_j_per_m * e,
        }
    }
}

/// The speed at which to evaluate the kerf model for a tip moving at `speed_m_per_s` that has
/// been slower than [`MIN_SPEED_M_PER_S`] for `slow_s` (this step included; 0 when it is not
/// slow), the electrode energized over `active_length_m`.
///
/// The steady-state model spreads `E' = P / v` over the tip's path. A dwelling electrode has no
/// path: it puts `P·t` into the tissue along its active length `L_a`, a vaporized
/// cross-section `η·P·t / (e_v·L_a)` around it — the steady-state formula at the equivalent
/// speed `L_a / t`. So a dwell burns wider the longer it lasts: a pause at the end of a cut at
/// speed `v` burns past the cut's own kerf only after `L_a / v` (2.5 s for the paper's 2 mm/s
/// and a 5 mm electrode), and reaches the clamp at [`MIN_SPEED_M_PER_S`] after `L_a / v_min`
/// (10 s). Evaluated per step at the clamp instead, a tip that stops for a single step would
/// burn as if it had dwelt for 10 s.
pub fn dwell_speed_m_per_s(speed_m_per_s: f64, slow_s: f64, active_length_m: f64) -> f64 {
    if speed_m_per_s >= MIN_SPEED_M_PER_S || slow_s <= 0.0 {
        return speed_m_per_s;
    }
    speed_m_per_s.max(active_length_m / slow_s)
}

/// The tip speed a point of tissue under the moving electrode sees: the mean speed over the
/// last stretch of moving path as long as the electrode's contact with the tissue along the
/// path, its diameter `2·r_e`.
///
/// A point of tissue takes up energy while the electrode passes over it, which at speed `v`
/// lasts `2·r_e / v` (0.4 s for the paper's 0.4 mm electrode at 2 mm/s). So the kerf there
/// follows the energy delivered over that stretch, `P·Σdt / Σds`, not the speed of one
/// physics step: a 4 ms dip in a servo stream barely heats the tissue more, while a per-step
/// model would widen the kerf at every dip and never narrow it again (the carving is a
/// union). A steady motion gives its own speed. The window trails the tip (the cut cannot see
/// ahead), which shifts the averaging by one electrode radius along the path.
///
/// Only moving steps (at or above [`MIN_SPEED_M_PER_S`]) enter it; a tip at rest burns by
/// [`dwell_speed_m_per_s`]. [`FootprintSpeed::clear`] when the power goes off.
#[derive(Debug, Clone, Default)]
pub struct FootprintSpeed {
    window_m: f64,
    steps: std::collections::VecDeque<(f64, f64)>,
    path_m: f64,
    time_s: f64,
}

impl FootprintSpeed {
    /// A window of `window_m` of path (the electrode's diameter; see the type's docs).
    pub fn new(window_m: f64) -> Self {
        Self {
            window_m,
            ..Self::default()
        }
    }

    /// The window for `c`'s electrode: `2·electrode_radius_m`.
    pub fn for_cautery(c: &CauteryConfig) -> Self {
        Self::new(2.0 * c.electrode_radius_m)
    }

    /// Forgets the path so far (the power went off).
    pub fn clear(&mut self) {
        self.steps.clear();
        self.path_m = 0.0;
        self.time_s = 0.0;
    }

    /// Adds a moving step of `path_m` in `dt_s` and returns the window's mean speed (m/s):
    /// the step's own speed until the window holds `window_m` of path.
    pub fn push(&mut self, path_m: f64, dt_s: f64) -> f64 {
        self.steps.push_back((path_m, dt_s));
        self.path_m += path_m;
        self.time_s += dt_s;
        while let Some(&(ds, dt)) = self.steps.front() {
            if self.steps.len() == 1 || self.path_m - ds < self.window_m {
                break;
            }
            self.steps.pop_front();
            self.path_m -= ds;
            self.time_s -= dt;
        }
        self.path_m / self.time_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dwell_widens_the_kerf_with_its_duration_up_to_the_clamp() {
        let c = CauteryConfig::default();
        let r = |v: f64| KerfModel::new(c.power_w, v, &c).kerf_radius_m;
        let la = c.active_length_m;
        // Moving at or above the clamp: the speed itself.
        assert_eq!(dwell_speed_m_per_s(0.002, 1.0, la), 0.002);
        // At rest for t: the equivalent speed L_a / t, and by hand the area η·P·t/(e_v·L_a):
        // 0.5 · 24 W · 0.1 s / (2.6 GJ/m³ · 5 mm) = 0.092 mm², r = √(r_e² + A/π) = 0.435 mm.
        let v = dwell_speed_m_per_s(0.0, 0.1, la);
        assert!((v - la / 0.1).abs() < 1e-12);
        let a = 0.5 * 24.0 * 0.1 / (2.6e9 * la);
        let by_hand = (c.electrode_radius_m.powi(2) + a / std::f64::consts::PI).sqrt();
        assert!((r(v) - by_hand).abs() < 1e-9, "{} {by_hand}", r(v));
        // Inside the cut's own kerf until the pause has lasted L_a / v_cut (2.5 s).
        let moving = r(c.speed_m_per_s);
        assert!(r(v) < moving);
        let t_eq = la / c.speed_m_per_s;
        assert!((r(dwell_speed_m_per_s(0.0, t_eq, la)) - moving).abs() < 1e-12);
        // Longer dwells burn wider, up to the clamp after L_a / v_min.
        assert!(r(dwell_speed_m_per_s(0.0, 5.0, la)) > r(v));
        let long = dwell_speed_m_per_s(0.0, 20.0, la);
        assert_eq!(r(long), r(MIN_SPEED_M_PER_S));
    }

    #[test]
    fn the_footprint_speed_is_the_mean_over_one_electrode_diameter_of_path() {
        let c = CauteryConfig::default();
        let w = 2.0 * c.electrode_radius_m;
        let mut f = FootprintSpeed::for_cautery(&c);
        let dt = 1.0 / 240.0;
        let v = 0.002;
        // A steady motion: its own speed, from the first step on.
        for _ in 0..200 {
            assert!((f.push(v * dt, dt) - v).abs() < 1e-12);
        }
        // One step at half speed and the next at one and a half times it (a late servo
        // target): inside a window of w / (v·dt) ≈ 96 steps, the mean hardly moves.
        let slow = f.push(0.5 * v * dt, dt);
        let fast = f.push(1.5 * v * dt, dt);
        let steps = w / (v * dt);
        assert!((v - slow) < 0.5 * v / steps * 1.1, "{slow}");
        assert!((fast - v).abs() < 1e-9, "{fast}");
        // A longer slowdown: after one window at v/2 the window's mean is v/2.
        for _ in 0..(2.0 * steps) as usize {
            f.push(0.5 * v * dt, dt);
        }
        assert!((f.push(0.5 * v * dt, dt) - 0.5 * v).abs() < 1e-9);
        // Cleared: the next step's own speed.
        f.clear();
        assert!((f.push(3.0 * v * dt, dt) - 3.0 * v).abs() < 1e-12);
    }

    #[test]
    fn paper_settings_give_a_kerf_of_about_one_millimetre_radius() {
        let k = KerfModel::new(24.0, 0.002, &CauteryConfig::default());
        // E' = 12 kJ/m; A = 0.5 · 12e3 / 2.6e9 = 2.31 mm²; r = √(0.16 + 0.734) mm = 0.946 mm.
        assert!((k.linear_energy_j_per_m - 12_000.0).abs() < 1e-9);
        assert!(
            (k.kerf_radius_m - 0.000_945_5).abs() < 1e-6,
            "{}",
            k.kerf_radius_m
        );
        assert!((k.char_thickness_m - 0.0003).abs() < 1e-12);
        assert_eq!(
            KerfModel::new(0.0, 0.002, &CauteryConfig::default()).kerf_radius_m,
            0.0
        );
    }
}
