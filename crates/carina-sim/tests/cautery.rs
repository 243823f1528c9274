//! The cautery ablates along the actual tip track, and only while energized.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_core::Pose;
use carina_hal::MotionStatus;
use carina_kinematics::{CartesianLineSpec, cartesian_line, joint_trajectory};
use carina_sim::{ArmId, SimCell};
use carina_tissue::Material;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

use common::{q6, run};

#[test]
fn an_energized_plunge_into_the_tumor_removes_tumor_along_the_actual_track() {
    let scene = common::scene("model_1");
    let mut cell = SimCell::from_scene(&scene).unwrap();
    let kin = cell.kinematics(ArmId::Ur10e).clone();
    let wfb = cell.world_from_base(ArmId::Ur10e);
    let wft = cell.tissue().world_from_trachea();
    let t = &scene.tissue;
    // Tool pointing straight down, its shaft leaning toward −x (away from the gripper).
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    // On the tumor's −x half: the gripper's carriage overhangs the +x half.
    let top = wft * Point3::new(-0.004, 0.0, -t.trachea.inner_radius_m + t.tumor.height_m);
    let above = Pose::from_parts(
        Translation3::from(top.coords + Vector3::new(0.0, 0.0, 0.004)),
        rot,
    );
    common::approach_from_above(&mut cell, &above);
    let limits = cell.joint_limits(ArmId::Ur10e).clone();
    let tumor0 = cell.tissue().volume_mm3(Material::Tumor);

    // Plunge 7 mm at 2 mm/s, energized.
    let qa = q6(cell.actual_q(ArmId::Ur10e));
    let start = kin.fk(&qa);
    let end =
        Translation3::from(wfb.inverse_transform_vector(&Vector3::new(0.0, 0.0, -0.007))) * start;
    let line = cartesian_line(&kin, &start, &end, &qa, &CartesianLineSpec::default()).unwrap();
    cell.set_power_w(24.0).unwrap();
    cell.record_tip_track(true);
    let id = cell.send_trajectory(ArmId::Ur10e, &line).unwrap();

    assert_eq!(
        run(&mut cell, id, 10.0),
        MotionStatus::Succeeded,
        "{:?}",
        cell.events()
    );
    cell.set_power_w(0.0).unwrap();
    let tumor1 = cell.tissue().volume_mm3(Material::Tumor);
    let removed = tumor0 - tumor1;
    println!("FIGURE cautery: 7 mm plunge at 24 W, 2 mm/s removed {removed:.2} mm³ of tumor");
    assert!(removed > 0.5, "removed {removed} mm³");
    // Where the actual tip went, the tissue is gone.
    let (_, last) = *cell.tip_track().last().unwrap();
    let last_t = wft.inverse_transform_point(&last);
    assert_eq!(cell.tissue().material_at_point(&last_t), Material::Air);
    // Off: moving back up removes nothing more.
    let qb = q6(cell.actual_q(ArmId::Ur10e));
    let back = joint_trajectory(&[qb.to_vec(), qa.to_vec()], &limits, 0.008).unwrap();
    let id = cell.send_trajectory(ArmId::Ur10e, &back).unwrap();
    assert_eq!(run(&mut cell, id, 10.0), MotionStatus::Succeeded);
    assert_eq!(cell.tissue().volume_mm3(Material::Tumor), tumor1);
    assert!(
        cell.events()
            .iter()
            .all(|e| !matches!(e, carina_sim::SimEvent::Fault { .. })),
        "{:?}",
        cell.events()
    );
}
