//! One cycle's trajectories for the UR10e with the cautery tool in the model_1 cell: the cut
//! follows the passes at the cutting speed with the pitched tool, and the cycle starts and ends
//! at home.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use carina_core::Trajectory;
use carina_core::nalgebra::{Point3, Vector3};
use carina_core::scene::Scene;
use carina_kinematics::ArmModel;
use carina_planner::{CellModel, PlannedPath, plan_cycle, to_cut_path, trachea_from_tool_rotation};
use common::{halfpipe_z, repo_root};

const SPEED: f64 = 0.002;

fn q6(t: &Trajectory, k: usize) -> [f64; 6] {
    t.points[k].positions_rad.as_slice().try_into().unwrap()
}

fn max_diff(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn distance_to_polyline(p: &Point3<f64>, line: &[Point3<f64>]) -> f64 {
    line.windows(2)
        .map(|w| {
            let d = w[1] - w[0];
            let t = ((p - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            (p - (w[0] + d * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

fn cell_and_path() -> (Scene, ArmModel, PlannedPath) {
    let root = repo_root();
    let scene = Scene::load(root.join("scenes/model_1.toml")).unwrap();
    let arm = ArmModel::ur10e_from_urdf(
        root.join("urdf/ur10e.urdf"),
        Some(&root.join("urdf/cautery_tool.urdf")),
    )
    .unwrap();
    // Two passes 1 mm apart over the true half-pipe, 2 mm above its floor: left → right at
    // x = 6 mm, a step along the airway, right → left at x = 5 mm.
    let r = scene.tissue.trachea.inner_radius_m;
    let pass = |x: f64, ys: Vec<f64>| {
        ys.into_iter()
            .map(move |y| Point3::new(x, y, halfpipe_z(r, y).unwrap() + 0.002))
            .collect::<Vec<_>>()
    };
    let ys: Vec<f64> = (0..=17).map(|k| -0.0085 + k as f64 * 1e-3).collect();
    let mut points = pass(0.006, ys.clone());
    points.extend(pass(0.005, ys.into_iter().rev().collect()));
    let path = PlannedPath {
        index: 0,
        x_m: 0.006,
        pass_x_m: vec![0.006, 0.005],
        points_in_trachea: points,
    };
    (scene, arm, path)
}

/// The model_1 cell as the planner sees it: no tool or gripper shapes, the transits checked
/// by `arm_solids` against `standing` (unchecked without solids).
fn cell_model<'a>(
    scene: &Scene,
    arm: &'a ArmModel,
    arm_solids: Option<&'a carina_planner::ArmSolids>,
    standing: &'a [carina_planner::Solid],
) -> CellModel<'a> {
    CellModel {
        arm,
        world_from_base: scene.robots.ur10e.base.to_pose(),
        world_from_trachea: scene.tissue.pose.to_pose(),
        home_q_rad: scene.robots.ur10e.home_q_rad,
        tool_solids: &[],
        obstacles_in_trachea: &[],
        arm_solids,
        standing_in_base: standing,
        tool_model: None,
        seen_from_believed: carina_core::Pose::identity(),
    }
}

#[test]
fn cut_follows_the_path_at_speed_from_home_to_home() {
    let (scene, arm, path) = cell_and_path();
    let cell = cell_model(&scene, &arm, None, &[]);
    let pitch = scene.planner.pitch_rad;
    let c = plan_cycle(&cell, &path, pitch, SPEED).unwrap();
    let home = cell.home_q_rad;

    // Home → … → home, each motion starting where the previous one ended.
    assert!(max_diff(&q6(&c.reach_in, 0), &home) < 1e-12);
    assert!(max_diff(&q6(&c.retract, c.retract.points.len() - 1), &home) < 1e-9);
    let end = |t: &Trajectory| q6(t, t.points.len() - 1);
    assert!(max_diff(&end(&c.reach_in), &q6(&c.cut, 0)) < 1e-6);
    assert!(max_diff(&end(&c.cut), &q6(&c.retract, 0)) < 1e-6);
    for t in [&c.reach_in, &c.cut, &c.retract] {
        t.validate(6).unwrap();
    }

    // The tip (FK through the same cell model) in the trachea frame.
    let trachea_from_base = cell.world_from_trachea.inverse() * cell.world_from_base;
    let rot = trachea_from_tool_rotation(pitch);
    let tips: Vec<(f64, Point3<f64>)> = (0..c.cut.points.len())
        .map(|k| {
            let pose = trachea_from_base * arm.fk(&q6(&c.cut, k));
            assert!(
                pose.rotation.angle_to(&rot) < 1e-6,
                "pitched tool at sample {k}"
            );
            (
                c.cut.points[k].time_from_start_s,
                Point3::from(pose.translation.vector),
            )
        })
        .collect();
    let pts = &path.points_in_trachea;
    let worst = tips
        .iter()
        .map(|(_, p)| distance_to_polyline(p, pts))
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "tip leaves the path by {:.4} mm", worst * 1e3);
    // Along the passes in order: starts at the first tip, ends at the last, reaches the right
    // end in between.
    let first = tips[0].1;
    let last = tips[tips.len() - 1].1;
    assert!((first - pts[0]).norm() < 1e-6 && (last - pts[pts.len() - 1]).norm() < 1e-6);
    let right = tips
        .iter()
        .map(|(_, p)| p.y)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((right - 0.0085).abs() < 1e-6);

    // Constant cutting speed, sample to sample, and in total.
    for w in tips.windows(2) {
        let v = (w[1].1 - w[0].1).norm() / (w[1].0 - w[0].0);
        assert!(
            (v - SPEED).abs() < 0.02 * SPEED,
            "tip speed {:.3} mm/s",
            v * 1e3
        );
    }
    let length: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let expected = length / SPEED;
    assert!((c.cut.duration_s() - expected).abs() < 0.01 * expected);

    // The review form carries the same poses in the world frame.
    let review = to_cut_path(&path, &cell.world_from_trachea, pitch, SPEED, 24.0);
    review.validate().unwrap();
    assert_eq!(review.frame_from_tip.len(), pts.len());
    let p0 = review.frame_from_tip[0].translation.vector;
    assert!((p0 - (cell.world_from_trachea * pts[0]).coords).norm() < 1e-12);
}

#[test]
fn an_unreachable_path_is_an_error_not_a_panic() {
    let (scene, arm, mut path) = cell_and_path();
    let cell = cell_model(&scene, &arm, None, &[]);
    for p in &mut path.points_in_trachea {
        *p += Vector3::new(3.0, 0.0, 0.0);
    }
    let e = plan_cycle(&cell, &path, scene.planner.pitch_rad, SPEED).unwrap_err();
    assert!(e.to_string().contains("unreachable"), "{e}");
    path.points_in_trachea.truncate(1);
    assert!(plan_cycle(&cell, &path, scene.planner.pitch_rad, SPEED).is_err());
}

/// The model_1 cell's transits checked against the UR5 and its camera where they stand.
fn standing_ur5(scene: &Scene) -> Vec<carina_planner::Solid> {
    let root = repo_root();
    let ur5_urdf = root.join("urdf/ur5.urdf");
    let mount = root.join("urdf/camera_mount.urdf");
    let ur5 = ArmModel::ur5_from_urdf(&ur5_urdf, Some(&mount)).unwrap();
    let ur10e_from_ur5 =
        scene.robots.ur10e.base.to_pose().inverse() * scene.robots.ur5.base.to_pose();
    carina_planner::standing_arm_solids(
        "ur5",
        &ur5,
        &ur5_urdf,
        &carina_planner::MeshLookup::default(),
        Some(&mount),
        &scene.robots.ur5.home_q_rad,
        &ur10e_from_ur5,
    )
    .unwrap()
}

fn ball_at(name: &str, p: Point3<f64>, radius_m: f64) -> carina_planner::Solid {
    carina_planner::Solid {
        name: name.into(),
        pose: carina_core::Pose::translation(p.x, p.y, p.z),
        // Shapes are in millimetres (the planner's parry unit).
        shape: parry3d::shape::SharedShape::ball((radius_m * 1e3) as f32),
    }
}

#[test]
fn transits_clear_the_standing_camera_arm_or_go_around_it() {
    let (scene, arm, path) = cell_and_path();
    let root = repo_root();
    let tool = carina_planner::tool_solids(&root.join("urdf/cautery_tool.urdf")).unwrap();
    let solids = carina_planner::ArmSolids::load(
        &root.join("urdf/ur10e.urdf"),
        &arm,
        &tool,
        &carina_planner::MeshLookup::default(),
    )
    .unwrap();
    let mut standing = standing_ur5(&scene);
    let pitch = scene.planner.pitch_rad;
    let cell = |standing: &[carina_planner::Solid]| {
        plan_cycle(
            &cell_model(&scene, &arm, Some(&solids), standing),
            &path,
            pitch,
            SPEED,
        )
    };
    let clear = |t: &Trajectory, standing: &[carina_planner::Solid]| {
        carina_planner::first_arm_collision(
            &solids,
            &arm,
            t,
            standing,
            carina_planner::TRANSIT_CLEARANCE_M,
        )
        .unwrap()
    };

    // The shipped cell: the straight reach-in clears the camera arm.
    let straight = cell(&standing).unwrap();
    assert_eq!(clear(&straight.reach_in, &standing), None);
    assert_eq!(clear(&straight.retract, &standing), None);

    // A 1 cm ball where the forearm's end passes along the straight reach-in: that route is
    // refused by the check, and for some such place the plan goes around it on a route that
    // clears (the others it refuses, naming the ball).
    let pts = &straight.reach_in.points;
    // The joint-space part ends where the joints first come to rest.
    let rest = (1..pts.len())
        .find(|&k| pts[k].velocities_rad_per_s.iter().all(|v| v.abs() < 1e-9))
        .unwrap();
    let names = arm.chain().link_names();
    let w1 = names.iter().position(|n| *n == "wrist_1_link").unwrap();
    let mut went_around = 0;
    for k in (1..8).map(|i| i * rest / 8) {
        let wrist =
            arm.chain().link_poses(&q6(&straight.reach_in, k)).unwrap()[w1] * Point3::origin();
        let mut with_ball = standing.clone();
        with_ball.push(ball_at("ball", wrist, 0.005));
        let hit = clear(&straight.reach_in, &with_ball).expect("the ball is in the way");
        assert_eq!(hit.obstacle, "ball");
        match cell(&with_ball) {
            Ok(c) => {
                assert_eq!(clear(&c.reach_in, &with_ball), None);
                assert_eq!(clear(&c.retract, &with_ball), None);
                assert_ne!(c.reach_in.points.len(), straight.reach_in.points.len());
                went_around += 1;
            }
            Err(e) => {
                let m = e.to_string();
                assert!(m.contains("ball") && m.contains("no transit clears"), "{m}");
            }
        }
    }
    assert!(went_around > 0, "no detour around any of the balls");

    // A ball around the approach point (50 mm back along the electrode from the cut's first
    // tip): no route reaches it, and the refusal says why.
    let above = arm.fk(&q6(&straight.cut, 0)) * Point3::new(0.0, 0.0, -0.05);
    standing.push(ball_at("wall", above, 0.02));
    let e = cell(&standing).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("reach-in") && m.contains("no transit clears"),
        "{m}"
    );
}
