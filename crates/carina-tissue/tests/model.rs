//! Determinism, bad input, save/load, retraction and the full resection.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::scene::CauteryConfig;
use carina_tissue::io::bytes_path;
use carina_tissue::{CutGoal, Material, RetractSpec, TissueModel, random_config};
use common::*;
use nalgebra::{Point3, Vector3};

#[test]
fn shipped_scenes_build_with_plausible_volumes() {
    for i in 1..=5 {
        let sc = scene(&format!("model_{i}"));
        let m = TissueModel::from_scene(&sc).unwrap();
        let tumor = m.initial_volume_mm3(Material::Tumor);
        println!(
            "model_{i}: dims {:?}, tumor {tumor:.0} mm³, trachea {:.0} mm³, base {:.0} mm³",
            m.grid().dims(),
            m.initial_volume_mm3(Material::Trachea),
            m.initial_volume_mm3(Material::Base)
        );
        assert!(
            (300.0..4000.0).contains(&tumor),
            "model_{i}: tumor {tumor} mm³"
        );
        // The half-shell π/2·(R² − r²)·L less the hole (a disc of the hole radius through the
        // wall), within 5 %.
        let t = &sc.tissue.trachea;
        let (r, big) = (
            t.inner_radius_m * 1e3,
            (t.inner_radius_m + t.wall_thickness_m) * 1e3,
        );
        let hole =
            std::f64::consts::PI * (t.hole_radius_m * 1e3).powi(2) * t.wall_thickness_m * 1e3;
        let shell = std::f64::consts::FRAC_PI_2 * (big * big - r * r) * t.length_m * 1e3 - hole;
        let trachea = m.initial_volume_mm3(Material::Trachea);
        assert!(
            (trachea / shell - 1.0).abs() < 0.05,
            "model_{i}: trachea {trachea} mm³ vs {shell}"
        );
        let top = m.column_top_z(0.0, 0.0).unwrap();
        let want = -sc.tissue.trachea.inner_radius_m + sc.tissue.tumor.height_m;
        assert!(
            (top - want).abs() <= sc.tissue.voxel_size_m,
            "model_{i}: top {top} vs {want}"
        );
        // The true surface, the labels and the queries agree.
        // At |y| = 0.7 r a 0.5 mm vertical step is ≈ 0.36 mm along the normal: more than half a
        // voxel diagonal, whatever the lattice offset.
        let y = sc.tissue.trachea.inner_radius_m * 0.7;
        let zs = m.trachea_surface_z(0.03, y).unwrap();
        assert_eq!(
            m.material_at_point(&Point3::new(0.03, y, zs - 0.0008)),
            Material::Trachea
        );
        assert_eq!(
            m.material_at_point(&Point3::new(0.03, y, zs + 0.0005)),
            Material::Air,
            "model_{i}: y {y} zs {zs}"
        );
        assert_eq!(m.trachea_surface_z(0.0, 0.05), None);
        let s = m.summary(&CutGoal { offset_m: 0.001 });
        assert!(!s.perforated && s.tumor_volume_removed_pct == 0.0);
        assert!(s.lumen_reopening_pct < 80.0 && s.lumen_reopening_pct == s.lumen_reopening_pre_pct);
    }
}

#[test]
fn same_scene_and_seed_give_identical_grids_and_metrics() {
    let sc = scene("model_4");
    let c = sc.cautery;
    let run = || {
        let mut m = TissueModel::from_scene(&sc).unwrap();
        resection(&mut m, 3, 0.001, &c);
        let json = serde_json::to_string(&m.summary(&CutGoal { offset_m: 0.001 })).unwrap();
        (m.to_bytes(), json)
    };
    let (a, ja) = run();
    let (b, jb) = run();
    assert!(a == b, "grids differ");
    assert_eq!(ja, jb);
    let other = TissueModel::from_config(&sc.tissue, sc.seed + 1).unwrap();
    assert!(
        other.to_bytes() != TissueModel::from_scene(&sc).unwrap().to_bytes(),
        "seed ignored"
    );
    assert_eq!(random_config(5), random_config(5));
    assert_ne!(random_config(5), random_config(6));
}

#[test]
fn impossible_dimensions_name_the_field() {
    let base = scene("model_1").tissue;
    type Edit = Box<dyn Fn(&mut carina_core::scene::TissueConfig)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("tissue.voxel_size_m", Box::new(|c| c.voxel_size_m = 0.0)),
        ("tissue.voxel_size_m", Box::new(|c| c.voxel_size_m = -0.001)),
        (
            "tissue.base.length_m",
            Box::new(|c| c.base.length_m = -0.075),
        ),
        (
            "tissue.base.thickness_m",
            Box::new(|c| c.base.thickness_m = f64::NAN),
        ),
        (
            "tissue.trachea.wall_thickness_m",
            Box::new(|c| c.trachea.wall_thickness_m = 0.0),
        ),
        (
            "tissue.tumor.diameter_m",
            Box::new(|c| c.tumor.diameter_m = 0.08),
        ),
        (
            "tissue.tumor.height_m",
            Box::new(|c| c.tumor.height_m = 0.05),
        ),
        (
            "tissue.trachea.hole_radius_m",
            Box::new(|c| c.trachea.hole_radius_m = 0.012),
        ),
        (
            "tissue.trachea.length_m",
            Box::new(|c| c.trachea.length_m = 0.2),
        ),
    ];
    for (field, edit) in cases {
        let mut cfg = base.clone();
        edit(&mut cfg);
        let err = TissueModel::from_config(&cfg, 1).unwrap_err().to_string();
        assert!(err.contains(field), "expected {field} in: {err}");
    }
    let mut m = TissueModel::from_config(&base, 1).unwrap();
    let c = CauteryConfig::default();
    let p = Point3::origin();
    let e = m
        .ablate_segment(p, p, Vector3::zeros(), 24.0, 0.002, &c)
        .unwrap_err();
    assert!(e.to_string().contains("electrode_axis"), "{e}");
    let e = m
        .ablate_segment(p, p, Vector3::z(), -1.0, 0.002, &c)
        .unwrap_err();
    assert!(e.to_string().contains("power_w"), "{e}");
    let e = m
        .ablate_segment(p, p, Vector3::z(), 24.0, 0.0, &c)
        .unwrap_err();
    assert!(e.to_string().contains("speed_m_per_s"), "{e}");
    let bad = CauteryConfig {
        efficiency: 2.0,
        ..c
    };
    let e = m
        .ablate_segment(p, p, Vector3::z(), 24.0, 0.002, &bad)
        .unwrap_err();
    assert!(e.to_string().contains("cautery.efficiency"), "{e}");
    let spec = RetractSpec {
        hinge_point_in_trachea: p,
        flap_direction_in_trachea: Vector3::z(),
        peel_angle_rad: 0.5,
        tension_force_n: 0.0,
        hold: None,
    };
    assert!(
        m.retract(&spec)
            .unwrap_err()
            .to_string()
            .contains("flap_direction")
    );
    assert!(TissueModel::from_bytes(b"nonsense", &bytes_path()).is_err());
}

#[test]
fn save_load_round_trips_exactly() {
    let sc = scene("model_3");
    let mut m = TissueModel::from_scene(&sc).unwrap();
    resection(&mut m, 6, 0.001, &sc.cautery);
    assert!(m.flap().is_some());
    // Leave a coalesced step pending: it is saved too.
    let (a, b) = (
        Point3::new(0.0, 0.0, -0.008),
        Point3::new(0.0, 0.00001, -0.008),
    );
    m.ablate_segment(a, b, Vector3::z(), 24.0, 0.002, &sc.cautery)
        .unwrap();
    assert!(m.has_pending_ablation());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("state.ctis");
    m.save(&path).unwrap();
    let back = TissueModel::load(&path).unwrap();
    assert!(back == m);
    let bytes = std::fs::read(&path).unwrap();
    assert!(
        bytes.len() < m.grid().len() / 20,
        "{} bytes for {} voxels",
        bytes.len(),
        m.grid().len()
    );
    // Truncation is an error naming the file, not a panic.
    std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
    let err = TissueModel::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("state.ctis") && err.contains("truncated"),
        "{err}"
    );
}

#[test]
fn full_resection_detaches_the_tumor_without_perforation() {
    for i in 1..=5 {
        let sc = scene(&format!("model_{i}"));
        let mut m = TissueModel::from_scene(&sc).unwrap();
        resection(
            &mut m,
            sc.planner.cuts as usize,
            sc.planner.offset_m,
            &sc.cautery,
        );
        let s = m.summary(&CutGoal {
            offset_m: sc.planner.offset_m,
        });
        println!(
            "model_{i}: removed {:.1} % (tumor only {:.1} %), healthy {:.1} mm³, lumen {:.1} % (pre {:.1} %), rmse {:?} mm over {} pts, min wall {:.2} mm, detached {}",
            s.tumor_volume_removed_pct,
            s.tumor_only_removed_pct,
            s.healthy_volume_removed_mm3,
            s.lumen_reopening_pct,
            s.lumen_reopening_pre_pct,
            s.cut_surface_rmse_mm,
            s.cut_surface_points,
            s.min_wall_thickness_mm,
            s.flap_detached
        );
        assert!(!s.perforated, "model_{i}");
        assert!(s.flap_detached, "model_{i}");
        assert_eq!(s.cuts.len(), sc.planner.cuts as usize);
        assert!(s.tumor_only_removed_pct > 60.0, "model_{i}: {s:?}");
        assert!(s.lumen_reopening_pct > 50.0 && s.lumen_reopening_pct > s.lumen_reopening_pre_pct);
        let rmse = s.cut_surface_rmse_mm.unwrap();
        assert!(rmse < 2.0, "model_{i}: rmse {rmse}");
        let f = m.flap().unwrap();
        // The flap is moved: its tissue is seen where its pose puts it, not where it grew.
        let pose = f.trachea_from_component();
        assert!(pose.rotation.angle() > 0.7);
    }
}

#[test]
fn retraction_moves_only_severed_tissue_and_keeps_volume() {
    let sc = scene("model_1");
    let c = sc.cautery;
    let mut m = TissueModel::from_scene(&sc).unwrap();
    // Nothing is severed yet: retraction moves nothing.
    let spec = RetractSpec {
        hinge_point_in_trachea: Point3::new(-0.011, 0.0, -0.009),
        flap_direction_in_trachea: Vector3::x(),
        peel_angle_rad: 0.8,
        tension_force_n: 0.0,
        hold: None,
    };
    let r = m.retract(&spec).unwrap();
    assert_eq!(r.severed_voxels, 0);
    assert!(m.flap().is_none());
    // Undercut the whole tumor at floor + 1.5 mm with passes 1 mm apart (the active segment
    // lying along +x), then peel.
    let before: f64 = m.volumes_mm3()[1..].iter().sum();
    let mut removed = 0.0;
    for n in 0..24 {
        let x = 0.0115 - n as f64 * 0.001;
        let path = surface_path(&m, x, 0.0015, 0.95, 40);
        removed += drive(&mut m, &path, Vector3::x(), c.power_w, c.speed_m_per_s, &c);
    }
    let r = m.retract(&spec).unwrap();
    assert!(
        r.severed_tumor_mm3 > 0.4 * m.initial_volume_mm3(Material::Tumor),
        "{r:?}"
    );
    assert!(r.flap_detached && m.flap_detached());
    assert!(r.severed_healthy_mm3 == 0.0);
    let after: f64 = m.volumes_mm3()[1..].iter().sum();
    assert!(
        (before - removed - after).abs() < 1e-6,
        "volume not conserved"
    );
    let f = m.flap().unwrap();
    let top_before = Point3::new(0.0, 0.0, -0.01 + 0.007);
    let top_after = f.trachea_from_component() * top_before;
    assert_eq!(m.grid().material_at_point(&top_before), Material::Air);
    assert!(m.material_at_point(&top_after).is_tissue());
    assert!(top_after.z > top_before.z + 0.005);
    let pts = m.surface_points();
    assert!(
        pts.iter()
            .any(|p| (p.point_in_trachea - top_after).norm() < 0.001)
    );
    let mesh = m.surface_mesh();
    assert_eq!(mesh.triangles.len(), mesh.triangle_materials.len());
    assert!(mesh.triangles.len() > 2 * pts.len());
}

/// How many voxels of `a`'s main grid differ from `b`'s.
fn voxels_differing(a: &TissueModel, b: &TissueModel) -> usize {
    a.grid()
        .voxels()
        .iter()
        .zip(b.grid().voxels())
        .filter(|(x, y)| x != y)
        .count()
}

#[test]
fn coalesced_steps_apply_the_same_voxels_as_one_sweep() {
    let sc = scene("model_1");
    let c = sc.cautery;
    let mut stepped = TissueModel::from_scene(&sc).unwrap();
    let mut single = stepped.clone();
    let z = -sc.tissue.trachea.inner_radius_m + 0.003;
    let pts = [Point3::new(0.001, -0.009, z), Point3::new(0.0013, 0.009, z)];
    let axis = pitched_axis(0.4939);
    let a = drive(&mut stepped, &pts, axis, c.power_w, c.speed_m_per_s, &c);
    let tail = stepped.flush_ablation().removed_total_mm3();
    let b = single
        .ablate_segment(pts[0], pts[1], axis, c.power_w, c.speed_m_per_s, &c)
        .unwrap();
    let b = b.removed_total_mm3() + single.flush_ablation().removed_total_mm3();
    let differ = voxels_differing(&stepped, &single);
    assert!(differ <= 2, "{differ} voxels differ");
    assert!(
        (a + tail - b).abs() <= 2.0 * stepped.grid().voxel_volume_mm3(),
        "{a} + {tail} vs {b}"
    );
    assert!(b > 20.0);
    assert!((stepped.cuts()[0].energy_j - single.cuts()[0].energy_j).abs() < 1e-6);
}

/// The sim's tool speed is a moving mean whose last digits change every step: steps whose
/// kerf differs by far less than `COALESCE_TOL_M` still coalesce into the one sweep's voxels,
/// and a speed change that moves the kerf by more than it ends the chunk.
#[test]
fn steps_with_a_jittering_speed_coalesce_and_a_kerf_change_ends_the_chunk() {
    let sc = scene("model_1");
    let c = sc.cautery;
    let mut stepped = TissueModel::from_scene(&sc).unwrap();
    let mut single = stepped.clone();
    let z = -sc.tissue.trachea.inner_radius_m + 0.003;
    let (a, b) = (Point3::new(0.001, -0.009, z), Point3::new(0.0013, 0.009, z));
    let axis = pitched_axis(0.4939);
    let n = ((b - a).norm() / (c.speed_m_per_s * common::DT_S)).ceil() as usize;
    let mut removed = 0.0;
    let mut flushed_mid_chunk = 0;
    let chunk_m = carina_tissue::ablation::CHUNK_VOXELS * stepped.grid().voxel_size_m();
    for s in 0..n {
        let p0 = a + (b - a) * (s as f64 / n as f64);
        let p1 = a + (b - a) * ((s + 1) as f64 / n as f64);
        // ±1e-6 relative: the kerf radius moves by about half a nanometre.
        let jitter = 1.0 + 1e-6 * if s % 2 == 0 { 1.0 } else { -1.0 };
        let r = stepped
            .ablate_segment(p0, p1, axis, c.power_w, c.speed_m_per_s * jitter, &c)
            .unwrap();
        removed += r.removed_total_mm3();
        // A chunk is applied only once it holds half a voxel of travel.
        let travelled = (p1 - a).norm();
        if r.removed_total_mm3() > 0.0 && travelled < chunk_m {
            flushed_mid_chunk += 1;
        }
    }
    removed += stepped.flush_ablation().removed_total_mm3();
    assert_eq!(
        flushed_mid_chunk, 0,
        "a jittering speed broke the first chunk"
    );
    let one = single
        .ablate_segment(a, b, axis, c.power_w, c.speed_m_per_s, &c)
        .unwrap()
        .removed_total_mm3()
        + single.flush_ablation().removed_total_mm3();
    let differ = voxels_differing(&stepped, &single);
    assert!(differ <= 2, "{differ} voxels differ");
    assert!((removed - one).abs() <= 2.0 * stepped.grid().voxel_volume_mm3());

    // Half the speed widens the kerf by far more than the tolerance: the pending step is
    // applied before the slower one starts its own chunk.
    let mut m = TissueModel::from_scene(&sc).unwrap();
    let step = (b - a) / n as f64;
    m.ablate_segment(a, a + step, axis, c.power_w, c.speed_m_per_s, &c)
        .unwrap();
    let r = m
        .ablate_segment(
            a + step,
            a + step * 2.0,
            axis,
            c.power_w,
            c.speed_m_per_s / 2.0,
            &c,
        )
        .unwrap();
    assert!(
        r.removed_total_mm3() > 0.0,
        "the first step was not applied"
    );
    assert!(m.has_pending_ablation());
}

#[test]
fn random_models_are_valid_and_within_the_paper_ranges() {
    for seed in 0..500 {
        let c = random_config(seed);
        c.validate("random_config").unwrap();
        assert!(
            (0.070..=0.080).contains(&c.base.length_m) && (0.048..=0.055).contains(&c.base.width_m)
        );
        assert!((0.016..=0.024).contains(&c.tumor.diameter_m));
        assert!(c.trachea.length_m <= c.base.length_m);
    }
    let m = TissueModel::from_config(&random_config(77), 77).unwrap();
    assert!(m.initial_volume_mm3(Material::Tumor) > 300.0);
}
