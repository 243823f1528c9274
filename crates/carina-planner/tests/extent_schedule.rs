//! The tumor's extent from a cloud with stray points, and the cycle schedule built on it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::nalgebra::Point3;
use carina_planner::{
    JAW_CLEARANCE_M, SIDE_MARGIN_M, TumorExtent, cycle_schedule, pass_spacing_m, tumor_extent,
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
fn the_pass_spacing_leaves_the_allowed_ridge() {
    // Two kerfs of radius r, s apart, meet at height r − √(r² − s²/4) above their floor.
    let r = 0.000_95;
    for h in [2e-5, 1e-4, 2.5e-4] {
        let s = pass_spacing_m(r, h).unwrap();
        let ridge = r - (r * r - s * s / 4.0).sqrt();
        assert!((ridge - h).abs() < 1e-12, "h {h}: s {s}, ridge {ridge}");
    }
    // A ridge as high as the kerf: the kerfs just touch.
    assert!((pass_spacing_m(r, 0.01).unwrap() - 2.0 * r).abs() < 1e-15);
    assert!(pass_spacing_m(r, 0.0).is_err() && pass_spacing_m(0.0, 1e-4).is_err());
}

#[test]
fn the_cycles_share_the_passes_from_the_jaws_to_the_far_end() {
    let e = extent((-0.014, 0.016), (-0.004, 0.005));
    let s = 0.001;
    let first = cycle_schedule(&e, None, None, 6, s).unwrap().unwrap();
    // Next to the jaws; 29 passes to 2 mm past the far end (28 mm at 1 mm), 5 now.
    assert!(
        (first.x_m[0] - (0.016 - JAW_CLEARANCE_M)).abs() < 1e-12,
        "{first:?}"
    );
    assert_eq!(first.x_m.len(), 5);
    for w in first.x_m.windows(2) {
        assert!(((w[0] - w[1]) - s).abs() < 1e-12);
    }
    assert!((first.next_x_m.unwrap() - (first.x_m[4] - s)).abs() < 1e-12);
    assert!((first.y_min_m - (-0.004 - SIDE_MARGIN_M)).abs() < 1e-12);
    assert!((first.y_max_m - (0.005 + SIDE_MARGIN_M)).abs() < 1e-12);
    // Where the cell knows the jaws, the first pass goes there (never past the tumor's end).
    let near = cycle_schedule(&e, None, Some(0.0135), 6, s)
        .unwrap()
        .unwrap();
    assert_eq!(near.x_m[0], 0.0135);
    let past = cycle_schedule(&e, None, Some(0.03), 6, s).unwrap().unwrap();
    assert_eq!(past.x_m[0], 0.016);
    // Cycle after cycle from the front, the last cycle ending on the far end.
    let mut front = *first.x_m.last().unwrap();
    let mut all = first.x_m.clone();
    for left in (1..=5).rev() {
        let c = cycle_schedule(&e, Some(front), None, left, s)
            .unwrap()
            .unwrap();
        assert!((c.x_m[0] - (front - s)).abs() < 1e-12);
        front = *c.x_m.last().unwrap();
        all.extend(&c.x_m);
    }
    assert_eq!(front, -0.014 - SIDE_MARGIN_M);
    assert_eq!(all.len(), 29);
    assert!(
        all.windows(2)
            .all(|w| w[0] - w[1] <= s + 1e-12 && w[0] > w[1])
    );
    // Nothing left beyond the front: no cycle.
    assert!(
        cycle_schedule(&e, Some(-0.016), None, 3, s)
            .unwrap()
            .is_none()
    );
    // A tumor no longer than the jaw clearance, no cycles or no spacing: errors.
    assert!(cycle_schedule(&extent((0.0, 0.003), (-0.004, 0.004)), None, None, 6, s).is_err());
    assert!(cycle_schedule(&e, None, None, 0, s).is_err());
    assert!(cycle_schedule(&e, None, None, 6, 0.0).is_err());
}
