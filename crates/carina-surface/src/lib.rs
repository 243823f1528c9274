//! `carina-surface`: polynomial surface models `z = P(x, y)`, their least-squares and robust
//! fits, and the degree/time Pareto study.
//!
//! ```
//! use carina_surface::{FitOptions, SurfaceModel, fit};
//! use carina_core::nalgebra::Point3;
//! let pts: Vec<Point3<f64>> = (0..400)
//!     .map(|k| {
//!         let (x, y) = ((k % 20) as f64 * 1e-3, (k / 20) as f64 * 1e-3);
//!         Point3::new(x, y, 0.002 + 0.5 * x * x - 0.3 * x * y)
//!     })
//!     .collect();
//! let s = fit(&pts, SurfaceModel::parse("poly55").unwrap(), &FitOptions::default()).unwrap();
//! assert!(s.fit_rmse_m < 1e-12);
//! assert!((s.eval(0.01, 0.01) - (0.002 + 0.5e-4 - 0.3e-4)).abs() < 1e-12);
//! ```
//!
//! Method: inputs are centred and scaled to `[−1, 1]²`, the model is fitted in a Chebyshev
//! tensor basis `T_i(u) T_j(v)` whose normal equations are built in one pass over the points
//! from moments (`T_a T_b = (T_{a+b} + T_{|a−b|})/2`, so poly55 needs 66 moment sums per point,
//! computed by recurrence, no `powf`), and solved by an equilibrated Cholesky with two steps of
//! iterative refinement. Coefficients are reported in monomials of the input coordinates
//! ([`FittedSurface::coefficients`]) and of the normalized ones.
//!
//! # Accuracy
//! The condition estimate of every solve is kept in [`FittedSurface::condition_estimate`];
//! a pivot below 1e-12 of the unit-diagonal Gram is reported as degenerate input. The test
//! suite compares against a Householder QR of the full design matrix for poly1010 and checks
//! exact recovery of a degree-5 polynomial.

mod basis;
mod error;
mod fit;
mod lsq;
mod model;
pub mod plot;
mod robust;
mod study;
pub mod synthetic;

pub use error::{Result, SurfaceError};
pub use fit::{FitOptions, FittedSurface, fit, fit_cloud};
pub use model::{MAX_DEGREE, ModelSpec, SurfaceModel};
pub use robust::{Loss, Robust};
pub use study::{
    Choice, ModelSummary, StudyOptions, StudyResult, StudyRow, fit_study, fit_study_named,
    pareto_front,
};
