//! The tumor's extent from a cloud with stray points, and the cut schedule built on it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::nalgebra::Point3;
use carina_planner::{
    JAW_CLEARANCE_M, PlannerError, SIDE_MARGIN_M, TumorExtent, cut_schedule, fit_trachea,
    surface_domain, tumor_extent,
};
use common::Rng;

/// The top of an elliptic dome tumor as a camera sees it, semi-axes `ax` (x) × `ay` (y),
/// height `h`, on the floor z = `floor`, centred at (cx, 0): uniform over the footprint.
fn dome(
    rng: &mut Rng,
    n: usize,
    cx: f64,
    ax: f64,
    ay: f64,
    h: f64,
    floor: f64,
) -> Vec<Point3<f64>> {
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let (u, v) = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let r2 = u * u + v * v;
        if r2 <= 1.0 {
            out.push(Point3::new(
                cx + ax * u,
                ay * v,
                floor + h * (1.0 - r2).sqrt(),
            ));
        }
    }
    out
}

#[test]
fn extent_ignores_two_percent_outliers() {
    for seed in 0..32 {
        let mut rng = Rng::new(seed);
        let (cx, ax, ay, h, floor) = (0.001, 0.010, 0.008, 0.008, -0.010);
        let mut pts = dome(&mut rng, 8000, cx, ax, ay, h, floor);
        // 2 % segmentation leaks anywhere in a 60 × 40 × 30 mm box around the tumor.
        let outliers = pts.len() / 49;
        for _ in 0..outliers {
            pts.push(Point3::new(
                rng.uniform(-0.03, 0.03),
                rng.uniform(-0.02, 0.02),
                rng.uniform(-0.015, 0.015),
            ));
        }
        let e = tumor_extent(&pts).unwrap();
        let tol = 5e-4;
        let check = |name: &str, got: f64, want: f64| {
            assert!(
                (got - want).abs() < tol,
                "seed {seed}: {name} {:.3} mm, truth {:.3} mm",
                got * 1e3,
                want * 1e3
            );
        };
        check("x_min", e.x_min_m, cx - ax);
        check("x_max", e.x_max_m, cx + ax);
        check("y_min", e.y_min_m, -ay);
        check("y_max", e.y_max_m, ay);
        check("z_max", e.z_max_m, floor + h);
        assert!(
            e.points >= 8000 && e.points < 8000 + outliers,
            "{}",
            e.points
        );
    }
}

#[test]
fn plain_min_max_would_fail_on_the_same_cloud() {
    // The stray points really are far: the raw bounding box misses by centimetres.
    let mut rng = Rng::new(0);
    let mut pts = dome(&mut rng, 8000, 0.001, 0.010, 0.008, 0.008, -0.010);
    for _ in 0..160 {
        pts.push(Point3::new(
            rng.uniform(-0.03, 0.03),
            rng.uniform(-0.02, 0.02),
            0.0,
        ));
    }
    let raw = pts.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    assert!(raw > 0.011 + 0.005);
}

#[test]
fn a_tumor_split_by_the_gripper_keeps_both_parts() {
    // The jaws hide a 3 mm band across the tumor near its +x end: the far part is kept too.
    let mut rng = Rng::new(1);
    let pts: Vec<_> = dome(&mut rng, 6000, 0.0, 0.010, 0.008, 0.008, -0.010)
        .into_iter()
        .filter(|p| !(p.x > 0.004 && p.x < 0.007))
        .collect();
    let e = tumor_extent(&pts).unwrap();
    assert!(
        (e.x_max_m - 0.010).abs() < 5e-4 && (e.x_min_m + 0.010).abs() < 5e-4,
        "{e:?}"
    );
}

/// A gentle bowl over `|x| ≤ hx`, `|y| ≤ hy`.
fn floor_surface(hx: f64, hy: f64) -> carina_surface::FittedSurface {
    let pts: Vec<_> = (0..=40)
        .flat_map(|i| (0..=40).map(move |j| (i, j)))
        .map(|(i, j)| {
            let (x, y) = (
                -hx + 2.0 * hx * i as f64 / 40.0,
                -hy + 2.0 * hy * j as f64 / 40.0,
            );
            Point3::new(x, y, -0.01 + 3.0 * y * y + 0.5 * x * x)
        })
        .collect();
    fit_trachea(&pts, "poly55", false).unwrap()
}

fn extent(x: (f64, f64), y: (f64, f64)) -> TumorExtent {
    TumorExtent {
        x_min_m: x.0,
        x_max_m: x.1,
        y_min_m: y.0,
        y_max_m: y.1,
        z_max_m: 0.0,
        points: 100,
    }
}

#[test]
fn schedule_starts_at_the_gripper_and_steps_by_l_over_cuts() {
    let surface = floor_surface(0.0375, 0.015);
    let e = extent((-0.014, 0.016), (-0.004, 0.005));
    let s = cut_schedule(&e, 6, &surface).unwrap();
    assert_eq!(s.x_m.len(), 6);
    assert!(
        (s.x_m[0] - (0.016 - JAW_CLEARANCE_M)).abs() < 1e-12,
        "next to the jaws: {s:?}"
    );
    let l = 0.030;
    for w in s.x_m.windows(2) {
        assert!(((w[0] - w[1]) - l / 6.0).abs() < 1e-12, "shift L/6: {s:?}");
    }
    assert!(s.x_m.iter().all(|&x| x >= e.x_min_m && x <= e.x_max_m));
    assert!((s.y_min_m - (-0.004 - SIDE_MARGIN_M)).abs() < 1e-12);
    assert!((s.y_max_m - (0.005 + SIDE_MARGIN_M)).abs() < 1e-12);

    // The shift never carries a cut past the far end (a short tumor, the jaws' 4 mm first).
    let short = cut_schedule(&extent((-0.005, 0.005), (-0.004, 0.004)), 6, &surface).unwrap();
    assert!((short.x_m[0] - 0.001).abs() < 1e-12);
    assert_eq!(*short.x_m.last().unwrap(), -0.005, "{short:?}");
}

#[test]
fn schedule_is_clipped_to_the_surface_domain() {
    // Fitted over |y| ≤ 6 mm only; the tumor with margin asks for −9 … +7 mm.
    let surface = floor_surface(0.0375, 0.006);
    let (lo, hi) = surface_domain(&surface);
    assert!((lo[1] + 0.006).abs() < 1e-12 && (hi[1] - 0.006).abs() < 1e-12);
    let s = cut_schedule(&extent((-0.010, 0.010), (-0.007, 0.005)), 6, &surface).unwrap();
    assert_eq!(s.y_min_m, lo[1]);
    assert!((s.y_max_m - 0.007).abs() > 1e-6 && s.y_max_m == hi[1].min(0.007));
    // A tumor beyond the fitted length is an error, not an extrapolated path.
    let short = floor_surface(0.008, 0.015);
    assert!(matches!(
        cut_schedule(&extent((-0.010, 0.010), (-0.004, 0.004)), 6, &short),
        Err(PlannerError::OutsideDomain { .. })
    ));
    assert!(cut_schedule(&extent((-0.010, 0.010), (-0.004, 0.004)), 0, &surface).is_err());
    assert!(cut_schedule(&extent((0.0, 0.003), (-0.004, 0.004)), 6, &surface).is_err());
}
