//! Polynomial surface models `polyMN`.
//!
//! `polyMN` is `z = Σ p_ij x^i y^j` over `i ≤ M`, `j ≤ N`, `i + j ≤ max(M, N)` (the usual
//! curve-fitting naming). `poly55` is the paper's total-degree-5 form, `i + j ≤ 5`, with 21
//! coefficients; [`SurfaceModel::total_degree`] builds that form for any degree.
//! Degrees run 0..=10, so names run `poly00` … `poly1010`; the digits split uniquely because a
//! degree is one digit or `10` (`poly110` is (1, 10), `poly101` is (10, 1)).

use crate::{Result, SurfaceError};
use std::fmt;

/// Highest degree a model may have in x or y.
pub const MAX_DEGREE: u8 = 10;

/// A polynomial surface model: degrees in x and y (total degree ≤ the larger one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SurfaceModel {
    /// Highest power of x.
    pub x_degree: u8,
    /// Highest power of y.
    pub y_degree: u8,
}

/// The name the study API uses for a model.
pub type ModelSpec = SurfaceModel;

impl SurfaceModel {
    /// `polyMN`; errors when a degree exceeds [`MAX_DEGREE`].
    pub fn new(x_degree: u8, y_degree: u8) -> Result<Self> {
        if x_degree > MAX_DEGREE || y_degree > MAX_DEGREE {
            return Err(SurfaceError::BadModel {
                name: format!("poly{x_degree}{y_degree}"),
                message: format!("degrees must be at most {MAX_DEGREE}"),
            });
        }
        Ok(Self { x_degree, y_degree })
    }

    /// The total-degree model `i + j ≤ degree` (= `poly{degree}{degree}`).
    pub fn total_degree(degree: u8) -> Result<Self> {
        Self::new(degree, degree)
    }

    /// Parses `poly55`, `poly110`, `poly1010` (case-insensitive).
    pub fn parse(name: &str) -> Result<Self> {
        let bad = |m: &str| SurfaceError::BadModel {
            name: name.to_string(),
            message: m.to_string(),
        };
        let lower = name.trim().to_ascii_lowercase();
        let digits = lower
            .strip_prefix("poly")
            .ok_or_else(|| bad("expected `poly` followed by the x and y degrees"))?;
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad("expected `poly` followed by the x and y degrees"));
        }
        let degree = |s: &str| -> Option<u8> {
            match s.len() {
                1 => s.parse().ok(),
                2 if s == "10" => Some(10),
                _ => None,
            }
        };
        let splits: Vec<(u8, u8)> = (1..digits.len())
            .filter_map(|k| Some((degree(&digits[..k])?, degree(&digits[k..])?)))
            .collect();
        match splits.as_slice() {
            [(m, n)] => Self::new(*m, *n),
            [] => Err(bad("degrees must each be one digit or 10")),
            _ => Err(bad("ambiguous degrees")),
        }
    }

    /// Every model `poly11` … `poly1010` (x and y degree 1..=10), in name order.
    pub fn all() -> Vec<Self> {
        (1..=MAX_DEGREE)
            .flat_map(|m| {
                (1..=MAX_DEGREE).map(move |n| Self {
                    x_degree: m,
                    y_degree: n,
                })
            })
            .collect()
    }

    /// The total degree bound `max(M, N)`.
    pub fn max_degree(&self) -> u8 {
        self.x_degree.max(self.y_degree)
    }

    /// The exponent pairs `(i, j)` of the model's monomials, in coefficient order: by total
    /// degree, then by decreasing power of x (`p00, p10, p01, p20, p11, p02, …`).
    pub fn monomials(&self) -> Vec<(u8, u8)> {
        let d = self.max_degree();
        let mut out = Vec::new();
        for t in 0..=d {
            for i in (0..=t).rev() {
                let j = t - i;
                if i <= self.x_degree && j <= self.y_degree {
                    out.push((i, j));
                }
            }
        }
        out
    }

    /// Number of coefficients.
    pub fn n_coefficients(&self) -> usize {
        self.monomials().len()
    }

    /// The name, `poly{M}{N}`.
    pub fn name(&self) -> String {
        format!("poly{}{}", self.x_degree, self.y_degree)
    }
}

impl fmt::Display for SurfaceModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "poly{}{}", self.x_degree, self.y_degree)
    }
}

impl std::str::FromStr for SurfaceModel {
    type Err = SurfaceError;
    fn from_str(s: &str) -> Result<Self> {
        Self::parse(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_round_trips_every_model_name() {
        for m in SurfaceModel::all() {
            assert_eq!(SurfaceModel::parse(&m.name()).unwrap(), m);
        }
        assert_eq!(
            SurfaceModel::parse("poly110").unwrap(),
            SurfaceModel::new(1, 10).unwrap()
        );
        assert_eq!(
            SurfaceModel::parse("POLY101").unwrap(),
            SurfaceModel::new(10, 1).unwrap()
        );
        for bad in [
            "poly", "poly5", "poly111", "poly1011", "lin55", "poly5x", "poly00x",
        ] {
            assert!(SurfaceModel::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(SurfaceModel::all().len(), 100);
    }

    #[test]
    fn coefficient_counts_follow_the_naming_rule() {
        let n = |s: &str| SurfaceModel::parse(s).unwrap().n_coefficients();
        assert_eq!(n("poly55"), 21);
        assert_eq!(n("poly11"), 3);
        assert_eq!(n("poly22"), 6);
        assert_eq!(n("poly21"), 5); // 1, x, y, x^2, xy
        assert_eq!(n("poly1010"), 66);
        assert_eq!(n("poly13"), 7); // 1 x y xy y2 xy2 y3
        let m = SurfaceModel::parse("poly22").unwrap().monomials();
        assert_eq!(m, vec![(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]);
    }
}
