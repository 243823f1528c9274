//! The trachea surface fit `z = P(x, y)` the cut paths follow.

use crate::Result;
use carina_surface::{FitOptions, FittedSurface, Robust, SurfaceModel, fit};
use nalgebra::Point3;

/// Fits the scene's surface model (`"poly55"`, …) to the trachea cloud in the trachea frame.
///
/// `robust` selects the outlier-resistant fit ([`Robust::default`], Tukey biweight), which the
/// scenes use because segmentation may leak gripper or tumor points into the trachea cloud.
/// Non-finite points (missing measurements) are skipped. The fit fills the hole the tumor
/// leaves in the cloud: the paths under the tumor follow the model there.
pub fn fit_trachea(
    trachea_in_trachea: &[Point3<f64>],
    model: &str,
    robust: bool,
) -> Result<FittedSurface> {
    let model = SurfaceModel::parse(model)?;
    let pts: Vec<Point3<f64>> = trachea_in_trachea
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .copied()
        .collect();
    let opts = FitOptions {
        robust: robust.then(Robust::default),
    };
    Ok(fit(&pts, model, &opts)?)
}

/// The fitted surface's (x, y) domain: the bounding box of the points it was fitted to,
/// `([x_lo, y_lo], [x_hi, y_hi])` (m).
pub fn surface_domain(surface: &FittedSurface) -> ([f64; 2], [f64; 2]) {
    let [cx, cy] = surface.centre();
    let [sx, sy] = surface.half_extent();
    ([cx - sx, cy - sy], [cx + sx, cy + sy])
}
