//! The cut's collision check against the cell's own URDF geometry.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_core::Pose;
use carina_core::fixtures::urdf_path;
use carina_planner::{PlannedPath, first_collision, tool_solids, urdf_solids};
use nalgebra::Point3;

/// The gripper as the shipped cell clamps it on model 1: grip point at (11, 0, −6) mm.
fn jaws() -> Vec<carina_planner::Solid> {
    let trachea_from_base = Pose::translation(0.011 + 0.03, 0.0, -0.006 + 0.005);
    let mut s = urdf_solids(&urdf_path("gripper.urdf"), "gripper_base", &[]).unwrap();
    for o in &mut s {
        o.pose = trachea_from_base * o.pose;
    }
    s
}

fn at(p: Point3<f64>) -> PlannedPath {
    PlannedPath {
        index: 0,
        x_m: p.x,
        pass_x_m: vec![p.x],
        points_in_trachea: vec![p],
    }
}

#[test]
fn the_tool_clears_the_jaws_away_from_them_and_hits_them_next_to_them() {
    let tool = tool_solids(&urdf_path("cautery_tool.urdf")).unwrap();
    let names: Vec<&str> = tool.iter().map(|t| t.name.as_str()).collect();
    assert!(names.contains(&"tip_bend[1]"), "{names:?}");
    let jaws = jaws();
    let pitch = 28.3_f64.to_radians();
    // Far behind the jaws on the floor: clear.
    let far = first_collision(
        &at(Point3::new(0.0038, -0.0017, -0.0079)),
        pitch,
        &tool,
        &jaws,
        5e-4,
    );
    assert_eq!(far, None);
    // The tip inside the right jaw: a collision naming both solids.
    let hit = first_collision(
        &at(Point3::new(0.011, -0.004, -0.004)),
        pitch,
        &tool,
        &jaws,
        5e-4,
    )
    .expect("collision");
    assert_eq!(hit.obstacle, "gripper_jaw_right[0]");
    assert!(hit.tool.starts_with("tip_bend"), "{hit:?}");
}
