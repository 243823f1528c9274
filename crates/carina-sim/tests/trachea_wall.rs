//! The actual tip entering the trachea wall is reported as an event (the cautery off, so
//! nothing is cut and nothing faults).
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_core::Pose;
use carina_kinematics::{CartesianLineSpec, cartesian_line};
use carina_sim::{ArmId, SimCell, SimEvent};
use carina_tissue::Material;
use common::{q6, run};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

#[test]
fn a_tip_pushed_into_the_trachea_wall_is_reported() {
    let scene = common::scene("model_1");
    let mut cell = SimCell::from_scene(&scene).unwrap();
    let kin = cell.kinematics(ArmId::Ur10e).clone();
    let wfb = cell.world_from_base(ArmId::Ur10e);
    let wft = cell.tissue().world_from_trachea();
    let tr = &scene.tissue.trachea;
    // On the airway floor 25 mm from the tumor's centre (clear of the hole and the tumor),
    // tool straight down.
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let floor = Point3::new(-0.025, 0.0, -tr.inner_radius_m);
    assert_eq!(
        cell.tissue()
            .material_at_point(&(floor - Vector3::new(0.0, 0.0, 0.5 * tr.wall_thickness_m))),
        Material::Trachea
    );
    let above = Pose::from_parts(
        Translation3::from((wft * floor).coords + Vector3::new(0.0, 0.0, 0.004)),
        rot,
    );
    common::approach_from_above(&mut cell, &above);
    assert!(
        !cell
            .events()
            .iter()
            .any(|e| matches!(e, SimEvent::TipInTracheaWall { .. })),
        "no wall event while above the lumen: {:?}",
        cell.events()
    );
    // Down 4 mm to the surface and half the wall into it, cautery off.
    let qa = q6(cell.actual_q(ArmId::Ur10e));
    let start = kin.fk(&qa);
    let depth = 0.004 + 0.5 * tr.wall_thickness_m;
    let end =
        Translation3::from(wfb.inverse_transform_vector(&Vector3::new(0.0, 0.0, -depth))) * start;
    let line = cartesian_line(&kin, &start, &end, &qa, &CartesianLineSpec::default()).unwrap();
    let trachea0 = cell.tissue().volume_mm3(Material::Trachea);
    let id = cell.send_trajectory(ArmId::Ur10e, &line).unwrap();
    assert_eq!(
        run(&mut cell, id, 10.0),
        carina_hal::MotionStatus::Succeeded,
        "{:?}",
        cell.events()
    );
    let wall_events: Vec<_> = cell
        .events()
        .iter()
        .filter(|e| matches!(e, SimEvent::TipInTracheaWall { .. }))
        .collect();
    assert!(!wall_events.is_empty(), "{:?}", cell.events());
    if let SimEvent::TipInTracheaWall { tip_in_world_m, .. } = wall_events[0] {
        let tip_t = wft.inverse_transform_point(&Point3::from(*tip_in_world_m));
        assert!(tip_t.z < -tr.inner_radius_m + 1e-3, "reported at {tip_t:?}");
    }
    assert_eq!(
        cell.tissue().volume_mm3(Material::Trachea),
        trachea0,
        "nothing cut with the cautery off"
    );
}
