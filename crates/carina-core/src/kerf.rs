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

#[cfg(test)]
mod tests {
    use super::*;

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
