//! Writes a small synthetic Carina recording: a fake camera looking down at a half-pipe
//! "trachea" with a bump "tumor", per cycle a capture (colour, depth, truth labels), boxes and
//! masks, the clouds, a fitted surface, the planned and predicted cut, a two-link arm moving the
//! tool tip along the cut at 100 Hz of sim time, the tissue, and the cycle's scalars.
//!
//! `cargo run -p carina-viz --example record_demo -- OUT.rrd [CYCLES] [WIDTH HEIGHT]`
//! (defaults: 3 cycles, 1224 × 1024 like the Zivid 2+ M60). Prints the expected row counts, in
//! the `entity=count` form `scripts/verify_rrd.py --expect` takes.

use anyhow::{Context, Result};
use carina_core::pose::pose_from_xyz_rpy;
use carina_core::{
    Box2, CameraIntrinsics, DetectionClass, Frame, LabeledBox, Mask, PointCloud, Pose, RgbdFrame,
};
use carina_perception::Segmentation;
use carina_planner::PlannedPath;
use carina_surface::{FitOptions, SurfaceModel};
use carina_viz::{LinkGeometry, LinkShape, Recorder, TissueMaterial, classes, paths};
use carina_workflow::{CycleRecord, Observer, Stage};
use nalgebra::{Point2, Point3};

/// The demo's size.
#[derive(Debug, Clone, Copy)]
pub struct Demo {
    /// Cycles (one capture each).
    pub cycles: u32,
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
}

/// Stages the demo announces per cycle.
const STAGES: [Stage; 5] = [
    Stage::Imaging,
    Stage::Segmentation,
    Stage::Planning,
    Stage::Resect,
    Stage::Tension,
];
/// Physics rate of the fake arm motion (Hz) and the cut duration (s).
const PHYSICS_HZ: f64 = 100.0;
const CUT_S: f64 = 2.0;

/// Trachea surface height (trachea frame): a half-pipe of radius 12 mm.
fn trachea_z(y: f64) -> f64 {
    let r: f64 = 0.012;
    r - (r * r - y.min(r).max(-r).powi(2)).sqrt()
}

/// Tumor bump height above the trachea (m), shrinking with each cut.
fn tumor_h(x: f64, y: f64, cut: u32) -> f64 {
    let d2 = ((x - 0.0) / 0.009).powi(2) + (y / 0.006).powi(2);
    let h = 0.006 * (1.0 - 0.12 * f64::from(cut));
    if d2 < 1.0 { h * (1.0 - d2) } else { 0.0 }
}

/// world_from_trachea: the trachea lies 5 cm in front of the arm, 2 cm up.
fn world_from_trachea() -> Pose {
    pose_from_xyz_rpy([0.5, 0.0, 0.02], [0.0, 0.0, 0.0])
}

/// The camera 12 cm above the trachea looking straight down (optical z = world -z).
fn world_from_camera() -> Pose {
    pose_from_xyz_rpy([0.5, 0.0, 0.14], [std::f64::consts::PI, 0.0, 0.0])
}

/// Renders the scene by casting each pixel's ray onto z = surface(x, y) (a few fixed-point steps).
fn capture(demo: &Demo, cut: u32) -> Result<(RgbdFrame, Vec<u8>)> {
    let (w, h) = (demo.width_px, demo.height_px);
    let f = 1250.0 * f64::from(w) / 1224.0;
    let k = CameraIntrinsics::centered(w, h, f);
    let world_from_camera = world_from_camera();
    let trachea_from_camera = world_from_trachea().inverse() * world_from_camera;
    let mut color = Vec::with_capacity(k.pixel_count());
    let mut depth = Vec::with_capacity(k.pixel_count());
    let mut labels = Vec::with_capacity(k.pixel_count());
    for v in 0..h {
        for u in 0..w {
            let ray = k.unproject(&Point2::new(f64::from(u), f64::from(v)), 1.0);
            let mut z_cam = 0.12;
            let mut label = classes::BACKGROUND;
            for _ in 0..6 {
                let p = trachea_from_camera * (ray * z_cam);
                let (zt, inside) = (trachea_z(p.y), p.y.abs() < 0.012 && p.x.abs() < 0.035);
                let bump = tumor_h(p.x, p.y, cut);
                let z = if inside { zt + bump } else { 0.0 };
                label = if !inside {
                    classes::BACKGROUND
                } else if bump > 0.0 {
                    classes::TUMOR
                } else {
                    classes::TRACHEA
                };
                // depth along the optical axis to the plane z = z (camera looks down -z)
                z_cam = trachea_from_camera.translation.z - z;
            }
            depth.push(z_cam as f32);
            labels.push(label as u8);
            let shade = (255.0 - 12000.0 * (z_cam - 0.105)).clamp(40.0, 255.0) as u8;
            color.push(match label {
                classes::TUMOR => [shade, 60, 70],
                classes::TRACHEA => [shade, shade.saturating_sub(40), shade.saturating_sub(60)],
                _ => [40, 90, 40],
            });
        }
    }
    let frame = RgbdFrame::new(color, depth, k, world_from_camera, 0.0)?;
    Ok((frame, labels))
}

/// The tight box of one label and the mask.
fn mask_and_box(labels: &[u8], w: u32, h: u32, id: u16) -> Result<(Mask, Box2)> {
    let data: Vec<bool> = labels.iter().map(|&l| u16::from(l) == id).collect();
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (i, _) in data.iter().enumerate().filter(|(_, b)| **b) {
        let (x, y) = (i as u32 % w, i as u32 / w);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
    }
    let bbox = Box2 {
        min_x_px: f64::from(x0.min(x1)),
        min_y_px: f64::from(y0.min(y1)),
        max_x_px: f64::from(x1),
        max_y_px: f64::from(y1),
    };
    Ok((Mask::from_data(w, h, data)?, bbox))
}

fn cloud_in_world(frame: &RgbdFrame, mask: &Mask) -> PointCloud {
    let k = &frame.intrinsics;
    let points = mask
        .data
        .iter()
        .enumerate()
        .filter(|(_, m)| **m)
        .map(|(i, _)| {
            let (u, v) = (i as u32 % k.width_px, i as u32 / k.width_px);
            let d = f64::from(frame.depth_m[i]);
            frame.world_from_camera * k.unproject(&Point2::new(f64::from(u), f64::from(v)), d)
        })
        .collect();
    PointCloud::new(Frame::World, points)
}

/// The planned path of cut `i` across the airway at x_i, 1 mm above `z`.
fn path(i: usize, cuts: u32, z: &dyn Fn(f64, f64) -> f64) -> PlannedPath {
    let x = -0.008 + 0.016 * i as f64 / f64::from(cuts.max(2) - 1);
    let points_in_trachea = (0..=20)
        .map(|j| {
            let y = -0.009 + 0.018 * f64::from(j) / 20.0;
            Point3::new(x, y, z(x, y) + 0.001)
        })
        .collect();
    PlannedPath {
        index: i,
        x_m: x,
        pass_x_m: vec![x],
        points_in_trachea,
    }
}

/// A two-link "arm": base at the origin, link_1 a 0.4 m box, link_2 a cylinder to the tip.
fn arm_shapes() -> Vec<LinkShape> {
    vec![
        LinkShape {
            link: "base_link".into(),
            link_from_shape: pose_from_xyz_rpy([0.0, 0.0, 0.05], [0.0; 3]),
            geometry: LinkGeometry::Cylinder {
                radius_m: 0.06,
                length_m: 0.1,
            },
            rgba: [90, 110, 140, 255],
        },
        LinkShape {
            link: "link_1".into(),
            link_from_shape: pose_from_xyz_rpy([0.2, 0.0, 0.0], [0.0; 3]),
            geometry: LinkGeometry::Box {
                size_m: [0.4, 0.05, 0.05],
            },
            rgba: [170, 175, 185, 255],
        },
        LinkShape {
            link: "link_2".into(),
            link_from_shape: pose_from_xyz_rpy([0.0, 0.0, -0.1], [0.0; 3]),
            geometry: LinkGeometry::Cylinder {
                radius_m: 0.01,
                length_m: 0.2,
            },
            rgba: [220, 220, 220, 255],
        },
        LinkShape {
            link: "link_2".into(),
            link_from_shape: Pose::identity(),
            geometry: LinkGeometry::Sphere { radius_m: 0.015 },
            rgba: [220, 120, 40, 255],
        },
    ]
}

/// Link poses that put link_2's bottom (0.2 m below it) at `tip`.
fn arm_poses(tip: &Point3<f64>) -> Vec<(&'static str, Pose)> {
    let shoulder = Point3::new(0.0, 0.0, 0.1);
    let elbow = Point3::new(tip.x, tip.y, tip.z + 0.2);
    let d = elbow - shoulder;
    let yaw = d.y.atan2(d.x);
    let pitch = -(d.z).atan2((d.x * d.x + d.y * d.y).sqrt());
    vec![
        ("base_link", Pose::identity()),
        (
            "link_1",
            pose_from_xyz_rpy([0.0, 0.0, 0.1], [0.0, pitch, yaw]),
        ),
        (
            "link_2",
            pose_from_xyz_rpy([elbow.x, elbow.y, elbow.z], [0.0; 3]),
        ),
    ]
}

/// Points of one material (world frame).
type Points = Vec<Point3<f64>>;

/// Tissue voxels (world frame) at 1 mm: trachea wall, the remaining and the removed tumor.
fn tissue(cut: u32) -> (Points, Points, Points) {
    let wt = world_from_trachea();
    let (mut trachea, mut tumor, mut removed) = (Vec::new(), Vec::new(), Vec::new());
    for ix in -35..=35 {
        for iy in -12..=12 {
            let (x, y) = (f64::from(ix) * 1e-3, f64::from(iy) * 1e-3);
            let z0 = trachea_z(y);
            trachea.push(wt * Point3::new(x, y, z0 - 0.001));
            let (now, before) = (tumor_h(x, y, cut), tumor_h(x, y, 0));
            for iz in 0..6 {
                let z = f64::from(iz) * 1e-3;
                if z < now {
                    tumor.push(wt * Point3::new(x, y, z0 + z));
                } else if z < before {
                    removed.push(wt * Point3::new(x, y, z0 + z));
                }
            }
        }
    }
    (trachea, tumor, removed)
}

/// Records the demo; returns the expected `(entity, rows)` of what it logged.
pub fn record(rec: &Recorder, demo: &Demo) -> Result<Vec<(String, usize)>> {
    let mut obs = rec.clone();
    rec.set_world_from_trachea(&world_from_trachea());
    rec.log_robot_geometry("demo_arm", &arm_shapes());
    let wt = world_from_trachea();
    let steps = (CUT_S * PHYSICS_HZ) as u32;
    let mut link_rows = 0usize;
    let mut t = 0.0;
    for cycle in 0..demo.cycles {
        let mut stage = STAGES.iter();
        let mut next_stage = |obs: &mut Recorder| {
            if let Some(s) = stage.next() {
                obs.stage(cycle, *s);
            }
        };
        rec.set_sim_time_s(t);
        next_stage(&mut obs);
        let (frame, labels) = capture(demo, cycle)?;
        obs.captured(cycle, 0, &frame);
        rec.log_truth_labels(&labels, demo.width_px, demo.height_px)?;

        t += 1.0;
        rec.set_sim_time_s(t);
        next_stage(&mut obs);
        let (w, h) = (demo.width_px, demo.height_px);
        let (trachea_mask, trachea_box) = mask_and_box(&labels, w, h, classes::TRACHEA)?;
        let (tumor_mask, tumor_box) = mask_and_box(&labels, w, h, classes::TUMOR)?;
        let boxes = [
            LabeledBox {
                class: DetectionClass::Trachea,
                bbox: trachea_box,
                score: 0.97,
            },
            LabeledBox {
                class: DetectionClass::Tumor,
                bbox: tumor_box,
                score: 0.91,
            },
        ];
        let seg = Segmentation {
            trachea_cloud_in_world: cloud_in_world(&frame, &trachea_mask),
            tumor_cloud_in_world: cloud_in_world(&frame, &tumor_mask),
            trachea_mask,
            tumor_mask,
            trachea_quality: None,
            tumor_quality: None,
        };
        obs.segmented(cycle, &boxes, &seg);

        t += 1.0;
        rec.set_sim_time_s(t);
        next_stage(&mut obs);
        let trachea_pts: Vec<Point3<f64>> = seg
            .trachea_cloud_in_world
            .valid_points()
            .map(|p| wt.inverse() * p)
            .collect();
        let surface = carina_surface::fit(
            &trachea_pts,
            SurfaceModel::new(5, 5)?,
            &FitOptions::default(),
        )
        .context("fit")?;
        let planned = path(cycle as usize, demo.cycles, &|x, y| surface.eval(x, y));
        let next = (cycle + 1 < demo.cycles)
            .then(|| path(cycle as usize + 1, demo.cycles, &|x, y| surface.eval(x, y)));
        obs.planned(cycle, &surface, &planned, next.as_ref());

        t += 1.0;
        next_stage(&mut obs);
        let mut executed = Vec::new();
        let n = planned.points_in_trachea.len() - 1;
        for step in 0..=steps {
            rec.set_sim_time_s(t + f64::from(step) / PHYSICS_HZ);
            let s = f64::from(step) / f64::from(steps) * n as f64;
            let i = (s.floor() as usize).min(n - 1);
            let frac = s - i as f64;
            let p = &planned.points_in_trachea;
            let tip = wt * (p[i] + (p[i + 1] - p[i]) * frac);
            if rec.log_link_poses("demo_arm", &arm_poses(&tip)) {
                link_rows += 1;
            }
            rec.log_tool_tip(&tip, 24.0);
            executed.push(tip);
        }
        rec.log_executed_path(&executed);
        t += CUT_S;

        t += 1.0;
        rec.set_sim_time_s(t);
        next_stage(&mut obs);
        rec.log_gripper(
            &pose_from_xyz_rpy([0.54, 0.0, 0.03], [0.0; 3]),
            0.003 * f64::from(cycle + 1),
        );
        let (trachea, tumor, removed) = tissue(cycle + 1);
        rec.log_tissue(TissueMaterial::Trachea, &trachea, 1e-3);
        rec.log_tissue(TissueMaterial::Tumor, &tumor, 1e-3);
        rec.log_tissue(TissueMaterial::Removed, &removed, 1e-3);
        let (_, tumor0, _) = tissue(0);
        rec.log_removal_pct(100.0 * (1.0 - tumor.len() as f64 / tumor0.len() as f64));
        rec.log_event(&format!("supervisor: cut {} approved", cycle + 1));
        let record = CycleRecord {
            cycle,
            images: 1,
            surface_fit_rmse_m: surface.fit_rmse_m,
            cut_x_m: planned.x_m,
            cut_length_m: 0.018,
            self_supervision_rmse_m: (cycle > 0).then_some(0.0002),
            energized_s: CUT_S,
            ..CycleRecord::default()
        };
        obs.cycle_done(&record);
        t += 1.0;
    }
    let c = demo.cycles as usize;
    Ok(vec![
        (paths::CAMERA_COLOR.into(), c),
        (paths::CAMERA_DEPTH.into(), c),
        (paths::CAMERA_TRUTH.into(), c),
        (paths::CAMERA_BOXES.into(), c),
        (paths::CAMERA_SEGMENTATION.into(), c),
        (paths::CLOUD_TUMOR.into(), c),
        (paths::SURFACE.into(), c),
        (paths::PATH_PLANNED.into(), c),
        (paths::PATH_PREDICTED.into(), c.saturating_sub(1)),
        (paths::PATH_EXECUTED.into(), c),
        (paths::metric("surface_fit_rmse_mm"), c),
        (
            paths::metric("self_supervision_rmse_mm"),
            c.saturating_sub(1),
        ),
        (paths::metric("tumor_removed_pct"), c),
        (paths::tissue("tumor"), c),
        (paths::LOG_STAGES.into(), STAGES.len() * c),
        // one supervisor line and one cycle summary per cycle
        (paths::LOG_EVENTS.into(), 2 * c),
        (paths::link("demo_arm", "link_2"), link_rows),
        (format!("{}/shape_1", paths::link("demo_arm", "link_2")), 2),
    ])
}

#[allow(dead_code)] // the integration test includes this file for `record` only
fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first() else {
        anyhow::bail!("usage: record_demo OUT.rrd [CYCLES] [WIDTH HEIGHT]");
    };
    let num = |i: usize, default: u32| -> Result<u32> {
        args.get(i).map_or(Ok(default), |s| {
            s.parse().with_context(|| format!("argument {s:?}"))
        })
    };
    let demo = Demo {
        cycles: num(1, 3)?,
        width_px: num(2, 1224)?,
        height_px: num(3, 1024)?,
    };
    let rec = Recorder::to_file(out)?;
    let expect = record(&rec, &demo)?;
    rec.finish()?;
    let size = std::fs::metadata(out)?.len();
    eprintln!(
        "wrote {out}: {} cycles at {}x{}, {:.2} MB",
        demo.cycles,
        demo.width_px,
        demo.height_px,
        size as f64 / 1e6
    );
    for (entity, n) in expect {
        println!("{entity}={n}");
    }
    Ok(())
}
