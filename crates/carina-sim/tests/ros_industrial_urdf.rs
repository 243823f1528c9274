//! A UR description in the layout of UR's ROS description (REP-103 `base_link`, π about z from
//! the controller's `base`) stands in the cell exactly where this project's URDF does: the
//! physics anchors its root at `world_from_base · base_from_root`, and the tool is bolted to
//! `tool0`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use carina_sim::{ArmId, SimCell};
use std::path::Path;

#[test]
fn the_ros_industrial_layout_stands_where_the_projects_urdf_does() {
    let own = common::scene("model_1");
    let mut ros = own.clone();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../carina-kinematics/tests/data");
    ros.robots.ur10e.urdf = data.join("ur10e_ros_industrial.urdf");
    ros.robots.ur5.urdf = data.join("ur5_ros_industrial.urdf");
    let mut a = SimCell::from_scene(&own).unwrap();
    let mut b = SimCell::from_scene(&ros).unwrap();
    let f = b.kinematics(ArmId::Ur10e).frames().unwrap().clone();
    assert_eq!(
        (f.base_link.as_str(), f.flange_link.as_str()),
        ("base", "tool0")
    );
    // Held for 0.2 s of physics, every collider (links, tools, plate, tissue) agrees.
    a.step_n(48).unwrap();
    b.step_n(48).unwrap();
    let worst = common::worst_collider_offset_m(&a, &b);
    assert!(worst < 1e-5, "colliders differ by up to {worst:e} m");
    for id in [ArmId::Ur10e, ArmId::Ur5] {
        let (qa, qb) = (a.actual_q(id), b.actual_q(id));
        let dq = qa
            .iter()
            .zip(qb)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(dq < 1e-5, "{id:?} joints differ by {dq:e} rad");
        assert!(a.fault(id).is_none() && b.fault(id).is_none());
    }
}
