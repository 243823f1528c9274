//! Computes UR5 joints that put the camera straight above the tissue (the scenes' home pose).
//!
//! `cargo run -p carina-camera --example ur5_home -- scenes/model_1.toml [distance_m] [yaw_rad]
//! [tilt_rad azimuth_rad]`: with a tilt, the camera stands off the vertical by `tilt_rad`
//! toward the horizontal direction `azimuth_rad`, still looking at the tissue origin.

use anyhow::Context;
use carina_camera::{CameraMount, looking_down};
use carina_core::scene::Scene;
use nalgebra::Point3;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .context("usage: ur5_home SCENE [distance_m] [yaw_rad]")?;
    let distance: f64 = args.get(1).map_or(Ok(0.42), |s| s.parse())?;
    let yaw: f64 = args.get(2).map_or(Ok(0.0), |s| s.parse())?;
    let scene = Scene::load(path)?;
    let mount = CameraMount::from_scene(&scene)?;
    let target = scene.tissue.pose.to_pose() * Point3::origin();
    let tilt: f64 = args.get(3).map_or(Ok(0.0), |s| s.parse())?;
    let azimuth: f64 = args.get(4).map_or(Ok(0.0), |s| s.parse())?;
    let down = looking_down(target, distance, yaw)?;
    // Swing the camera about the target: rotate about the horizontal axis perpendicular to
    // the azimuth direction by the tilt.
    let axis =
        nalgebra::Unit::new_normalize(nalgebra::Vector3::new(-azimuth.sin(), azimuth.cos(), 0.0));
    let swing = nalgebra::UnitQuaternion::from_axis_angle(&axis, tilt);
    let about_target = nalgebra::Translation3::from(target.coords)
        * nalgebra::Isometry3::from_parts(nalgebra::Translation3::identity(), swing)
        * nalgebra::Translation3::from(-target.coords);
    let want = about_target * down;
    let q = mount.ik_for_camera(&want, &scene.robots.ur5.home_q_rad)?;
    let got = mount.world_from_camera(&q);
    let (dt, dr) = carina_core::pose::pose_distance(&want, &got);
    println!(
        "home_q_rad = [{}]",
        q.iter()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "camera at {:?} (error {dt:.2e} m, {dr:.2e} rad)",
        got.translation.vector.as_slice()
    );
    let links = mount.arm().chain().link_poses(&q)?;
    let min_z = links
        .iter()
        .map(|p| (mount.world_from_ur5_base() * p).translation.z)
        .fold(f64::INFINITY, f64::min);
    println!("lowest link origin z = {min_z:.3} m (world)");
    let rounded: [f64; 6] = q.map(|v| (v * 1e4).round() / 1e4);
    let r = mount.world_from_camera(&rounded);
    let (dt, dr) = carina_core::pose::pose_distance(&want, &r);
    println!("rounded to 1e-4 rad: error {dt:.2e} m, {dr:.2e} rad");
    Ok(())
}
