//! The acceptance checks with analytic answers.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::scene::CauteryConfig;
use carina_tissue::build::Geometry;
use carina_tissue::{
    CutGoal, KerfModel, Material, TissueModel, TumorShape, Voxel, VoxelGrid, random_config,
};
use common::*;
use nalgebra::{Point3, Vector3};
use std::f64::consts::PI;

fn rasterized_volume_m3(shape: &TumorShape, s: f64) -> f64 {
    let reach = shape.semi_axes_m * shape.max_profile() + Vector3::repeat(2.0 * s);
    let lo = shape.center_m - reach;
    let dims = [0, 1, 2].map(|a| (2.0 * reach[a] / s).ceil() as usize);
    let mut g = VoxelGrid::new(dims, lo, s);
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                if shape.contains(&g.center_of(i, j, k)) {
                    g.set_voxel(i, j, k, Voxel::pristine(Material::Tumor));
                }
            }
        }
    }
    g.count(Material::Tumor) as f64 * s.powi(3)
}

#[test]
fn sphere_and_ellipsoid_volumes_match_the_formula_within_1_percent() {
    let s = 0.00025;
    for (c, axes) in [
        (Point3::new(0.0, 0.0, 0.0), Vector3::new(0.01, 0.01, 0.01)),
        (
            Point3::new(0.00011, -0.00007, 0.00003),
            Vector3::new(0.010, 0.008, 0.006),
        ),
        (
            Point3::new(0.0, 0.0, -0.01),
            Vector3::new(0.011, 0.0066, 0.0085),
        ),
    ] {
        let shape = TumorShape::ellipsoid(c, axes);
        let v = rasterized_volume_m3(&shape, s);
        let exact = 4.0 / 3.0 * PI * axes.x * axes.y * axes.z;
        let err = (v / exact - 1.0).abs();
        assert!(
            err < 0.01,
            "axes {axes:?}: {v:e} vs {exact:e} ({:.3} %)",
            err * 100.0
        );
    }
}

/// The built model's tumor (no lobes, no noise) against a column-by-column analytic integral
/// of the clipped ellipsoid (ellipsoid ∩ free lumen).
#[test]
fn built_tumor_matches_the_analytic_clipped_ellipsoid_within_1_percent() {
    let mut cfg = scene("model_2").tissue;
    cfg.tumor.lobes = 0;
    cfg.tumor.lobe_amplitude = 0.0;
    cfg.tumor.noise_amplitude = 0.0;
    let m = TissueModel::from_config(&cfg, 9).unwrap();
    let voxels = m.initial_volume_mm3(Material::Tumor) * 1e-9;
    let shape = m.tumor_shape();
    let (a, b, c) = (
        shape.semi_axes_m.x,
        shape.semi_axes_m.y,
        shape.semi_axes_m.z,
    );
    assert!((c - cfg.tumor.height_m).abs() < 1e-15);
    let r = cfg.trachea.inner_radius_m;
    let n = 2000;
    let mut integral = 0.0;
    for ix in 0..n {
        let x = -a + 2.0 * a * (ix as f64 + 0.5) / n as f64;
        for iy in 0..n {
            let y = -b + 2.0 * b * (iy as f64 + 0.5) / n as f64;
            let q = 1.0 - (x / a).powi(2) - (y / b).powi(2);
            if q <= 0.0 || y.abs() >= r {
                continue;
            }
            let top = -r + c * q.sqrt();
            let floor = -(r * r - y * y).sqrt();
            integral += (top - floor).max(0.0) * (2.0 * a / n as f64) * (2.0 * b / n as f64);
        }
    }
    let err = (voxels / integral - 1.0).abs();
    assert!(
        err < 0.01,
        "{voxels:e} vs {integral:e} ({:.3} %)",
        err * 100.0
    );
}

/// A straight pass at constant height inside solid base tissue removes the Steiner volume of
/// the swept active segment: V = 2·r·L·D + π·r²·(L + D) + 4/3·π·r³. The voxel count of one
/// pass aliases by about ±2 % against the 0.25 mm lattice (a 1 mm kerf is four voxels across),
/// so each configuration is cut at four sub-voxel offsets and the mean is compared.
#[test]
fn straight_cut_removes_the_expected_slab_within_2_percent() {
    let sc = scene("model_1");
    let c = CauteryConfig::default();
    let g = Geometry::of(&sc.tissue);
    for (steps, active) in [(true, 0.002), (false, 0.0), (true, 0.0)] {
        let cc = CauteryConfig {
            active_length_m: active,
            ..c
        };
        let mut removed_sum = 0.0;
        let offsets_m = [0.0, 0.000_07, 0.000_13, 0.000_19];
        let mut exact = 0.0;
        for off in offsets_m {
            let mut m = TissueModel::from_config(&sc.tissue, sc.seed).unwrap();
            let z = g.block_bottom_z_m + 0.004 + off;
            let y = g.outer_radius_m + 0.003 + off;
            // Slightly oblique in y (so the lattice does not alias the kerf), constant height.
            let pts = [Point3::new(-0.01, y, z), Point3::new(0.01, y + 0.008, z)];
            let removed = if steps {
                drive(&mut m, &pts, Vector3::z(), c.power_w, c.speed_m_per_s, &cc)
            } else {
                m.ablate_segment(
                    pts[0],
                    pts[1],
                    Vector3::z(),
                    c.power_w,
                    c.speed_m_per_s,
                    &cc,
                )
                .unwrap()
                .removed_total_mm3()
            };
            let r = KerfModel::new(c.power_w, c.speed_m_per_s, &cc).kerf_radius_m * 1e3;
            let (l, d) = (active * 1e3, (pts[1] - pts[0]).norm() * 1e3);
            exact = 2.0 * r * l * d + PI * r * r * (l + d) + 4.0 / 3.0 * PI * r.powi(3);
            // One pass alone is within the lattice's aliasing.
            assert!((removed / exact - 1.0).abs() < 0.04, "{removed} vs {exact}");
            removed_sum += removed;
            // Constant-height cut: every removed voxel was base, and the cut log agrees.
            let base_lost = m.initial_volume_mm3(Material::Base)
                - m.volume_mm3(Material::Base)
                - m.volume_mm3(Material::Char);
            assert!((base_lost - removed).abs() < 1e-6);
        }
        let mean = removed_sum / offsets_m.len() as f64;
        let err = (mean / exact - 1.0).abs();
        assert!(
            err < 0.02,
            "active {active}: mean {mean} vs {exact} mm³ ({:.2} %)",
            err * 100.0
        );
    }
}

#[test]
fn doubling_power_strictly_increases_removed_volume() {
    let sc = scene("model_1");
    let c = CauteryConfig::default();
    let mut last = 0.0;
    for p in [6.0, 12.0, 24.0, 48.0, 96.0] {
        let mut m = TissueModel::from_scene(&sc).unwrap();
        let path = surface_path(&m, 0.002, 0.003, 0.9, 30);
        let removed = drive(&mut m, &path, pitched_axis(0.4939), p, c.speed_m_per_s, &c);
        assert!(removed > last, "{p} W removed {removed} mm³ ≤ {last}");
        last = removed;
    }
    // And halving the speed at fixed power also removes more.
    let mut fast = TissueModel::from_scene(&sc).unwrap();
    let mut slow = TissueModel::from_scene(&sc).unwrap();
    let path = surface_path(&fast, 0.002, 0.003, 0.9, 30);
    let rf = drive(&mut fast, &path, pitched_axis(0.4939), 24.0, 0.004, &c);
    let rs = drive(&mut slow, &path, pitched_axis(0.4939), 24.0, 0.002, &c);
    assert!(rs > rf, "{rs} vs {rf}");
}

fn cut_at_offset(m: &mut TissueModel, offset_m: f64) {
    let c = CauteryConfig::default();
    let hole = m.config().trachea.hole_radius_m;
    for x in [-(hole + 0.003), hole + 0.003, 0.0] {
        let path = surface_path(m, x, offset_m, 0.9, 40);
        drive(
            m,
            &path,
            pitched_axis(28.3_f64.to_radians()),
            c.power_w,
            c.speed_m_per_s,
            &c,
        );
    }
}

#[test]
fn cut_1mm_above_the_flat_floor_removes_no_healthy_tissue() {
    for i in 1..=5 {
        let sc = scene(&format!("model_{i}"));
        let mut m = TissueModel::from_scene(&sc).unwrap();
        let c = sc.cautery;
        for x in [-0.012, 0.012] {
            let path = surface_path(&m, x, 0.001, 0.25, 10);
            drive(
                &mut m,
                &path,
                pitched_axis(0.4939),
                c.power_w,
                c.speed_m_per_s,
                &c,
            );
        }
        let s = m.summary(&CutGoal { offset_m: 0.001 });
        assert_eq!(s.healthy_volume_removed_mm3, 0.0, "model_{i}");
        assert!(
            s.min_wall_thickness_mm > s.nominal_wall_thickness_mm - 0.3,
            "model_{i}: {s:?}"
        );
    }
}

#[test]
fn cut_1mm_above_the_surface_never_perforates() {
    let mut cfgs: Vec<_> = (1..=5)
        .map(|i| scene(&format!("model_{i}")).tissue)
        .collect();
    cfgs.extend((0..4).map(random_config));
    for (n, cfg) in cfgs.iter().enumerate() {
        let mut m = TissueModel::from_config(cfg, n as u64).unwrap();
        cut_at_offset(&mut m, 0.001);
        let s = m.summary(&CutGoal { offset_m: 0.001 });
        assert!(!s.perforated, "model {n} perforated at +1 mm");
        // A vertical 1 mm offset is only ≈ 1 mm · cos(slope) of normal clearance on the steep
        // sides of the lumen (≈ 0.4 mm at |y| = 0.9 r): the kerf grazes the wall there by
        // r_k − clearance; allow 0.4 mm for voxel and sampling aliasing.
        let r = cfg.trachea.inner_radius_m;
        let y = 0.9 * r;
        let z = -(r * r - y * y).sqrt() + 0.001;
        let clearance_mm = (r - (y * y + z * z).sqrt()) * 1e3;
        let r_k_mm = s.cuts[0].min_kerf_clearance_mm.map_or(0.0, |_| 0.946);
        let bound = s.nominal_wall_thickness_mm - (r_k_mm - clearance_mm) - 0.4;
        assert!(
            s.min_wall_thickness_mm > bound,
            "model {n}: {} ≤ {bound}",
            s.min_wall_thickness_mm
        );
    }
}

/// A tip path 1 mm below the lumen surface cuts `1 mm + r_k` ≈ 1.95 mm deep with the default
/// cautery, through every wall of the shipped models and of the generator's range (1.4–1.7 mm).
#[test]
fn cut_1mm_below_the_surface_always_perforates() {
    let mut cfgs: Vec<_> = (1..=5)
        .map(|i| scene(&format!("model_{i}")).tissue)
        .collect();
    cfgs.extend((0..8).map(random_config));
    for (n, cfg) in cfgs.iter().enumerate() {
        let mut m = TissueModel::from_config(cfg, n as u64).unwrap();
        cut_at_offset(&mut m, -0.001);
        let s = m.summary(&CutGoal { offset_m: 0.001 });
        assert!(
            s.perforated,
            "model {n}: wall {} mm not perforated at -1 mm",
            cfg.trachea.wall_thickness_m * 1e3
        );
        assert!(s.perforated_area_mm2 > 1.0 && s.trachea_volume_removed_mm3 > 10.0);
        assert_eq!(s.min_wall_thickness_mm, 0.0, "model {n}");
    }
}

/// The same cut on a wall thicker than the cut depth leaves what the kerf model predicts
/// (nominal − 1 mm − r_k): the perforation above is the cut depth, not an artefact.
#[test]
fn cut_1mm_below_a_thick_wall_leaves_the_predicted_remainder() {
    // `cut_at_offset` cuts with the default cautery.
    let c = CauteryConfig::default();
    let r_k_mm = KerfModel::new(c.power_w, c.speed_m_per_s, &c).kerf_radius_m * 1e3;
    for wall_m in [0.0025, 0.0030] {
        let mut cfg = scene("model_1").tissue;
        cfg.trachea.wall_thickness_m = wall_m;
        let mut m = TissueModel::from_config(&cfg, 1).unwrap();
        cut_at_offset(&mut m, -0.001);
        let s = m.summary(&CutGoal { offset_m: 0.001 });
        assert!(!s.perforated, "{wall_m} m wall perforated");
        let expect_left = s.nominal_wall_thickness_mm - 1.0 - r_k_mm;
        assert!(
            (s.min_wall_thickness_mm - expect_left).abs() < 0.35,
            "{wall_m} m wall: {} mm left, expected ≈ {expect_left}",
            s.min_wall_thickness_mm
        );
    }
}
