//! The tissue the gripper's jaws hold, from the gripper URDF.

use crate::{Result, SimError};
use carina_core::pose::pose_from_xyz_rpy;
use carina_kinematics::chain_from_robot;
use nalgebra::{Point3, Vector3};
use std::path::Path;
use urdf_rs::Robot;

/// The two jaw links of `gripper.urdf`.
pub const JAW_LINKS: [&str; 2] = ["gripper_jaw_left", "gripper_jaw_right"];

/// The box between the two jaws in the gripper's base frame at stage position 0: along the
/// jaws' common length and height, across the gap between their inner faces. Returns its
/// centre and half extents (m); an error names the URDF and the jaw link when a jaw is missing,
/// has no box collision, or the jaws do not face each other across y.
pub fn jaw_hold_in_gripper_base(
    robot: &Robot,
    path: &Path,
    base_link: &str,
) -> Result<(Point3<f64>, Vector3<f64>)> {
    let urdf_err = |link: &str, message: &str| SimError::Urdf {
        path: path.to_path_buf(),
        element: format!("<link name=\"{link}\">"),
        message: message.into(),
    };
    let mut boxes = Vec::new();
    for name in JAW_LINKS {
        let link = robot
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| urdf_err(name, "the gripper jaw is missing"))?;
        let chain = chain_from_robot(robot, path, base_link, name)?;
        let base_from_link = chain.fk(&vec![0.0; chain.dof()]);
        let (c, size) = link
            .collision
            .iter()
            .find_map(|c| match &c.geometry {
                urdf_rs::Geometry::Box { size } => Some((c, size.0)),
                _ => None,
            })
            .ok_or_else(|| urdf_err(name, "the jaw needs a <box> collision"))?;
        let base_from_box = base_from_link * pose_from_xyz_rpy(*c.origin.xyz, *c.origin.rpy);
        // The box's corners in the base frame, as an axis-aligned range.
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for corner in 0..8 {
            let h = Vector3::from_fn(|a, _| {
                let sign = if corner >> a & 1 == 1 { 0.5 } else { -0.5 };
                sign * size[a]
            });
            let p = base_from_box * Point3::from(h);
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        boxes.push((lo, hi));
    }
    let [(la, ha), (lb, hb)] = [boxes[0], boxes[1]];
    // Across y: from the inner face of one jaw to the inner face of the other.
    let (y0, y1) = if ha.y <= lb.y {
        (ha.y, lb.y)
    } else if hb.y <= la.y {
        (hb.y, la.y)
    } else {
        return Err(urdf_err(JAW_LINKS[0], "the jaws overlap across y"));
    };
    let lo = Vector3::new(la.x.max(lb.x), y0, la.z.max(lb.z));
    let hi = Vector3::new(ha.x.min(hb.x), y1, ha.z.min(hb.z));
    if !(hi - lo).iter().all(|d| *d > 0.0) {
        return Err(urdf_err(JAW_LINKS[0], "the jaws do not face each other"));
    }
    Ok((Point3::from((lo + hi) / 2.0), (hi - lo) / 2.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hold_of_the_shipped_gripper_is_between_its_jaws() {
        let path = carina_core::fixtures::urdf_path("gripper.urdf");
        let robot = crate::robot::read_urdf(&path).unwrap();
        let (c, h) = jaw_hold_in_gripper_base(&robot, &path, "gripper_base").unwrap();
        // gripper.urdf: the jaws (6 × 4 × 25 mm boxes) hang from the carriage at y = ±4 mm,
        // x = −30 mm, down to the grip point 5 mm below it: the gap is |y| < 2 mm over the
        // jaws' 6 mm length, from the jaw tips 25 mm up.
        let g = super::super::GRIP_POINT_IN_GRIPPER_BASE;
        assert!(
            (c.x - g[0]).abs() < 1e-12 && (c.y - g[1]).abs() < 1e-12,
            "{c}"
        );
        assert!(
            (c.z - h.z - g[2]).abs() < 1e-12,
            "jaw tips at the grip point: {c} {h}"
        );
        assert!(
            (h - Vector3::new(0.003, 0.002, 0.0125)).norm() < 1e-12,
            "{h}"
        );
    }

    /// The shipped gripper with `edit` applied to its text, parsed as if from `bad.urdf`.
    fn edited(edit: impl Fn(&str) -> String) -> (Robot, std::path::PathBuf) {
        let path = carina_core::fixtures::urdf_path("gripper.urdf");
        let text = edit(&std::fs::read_to_string(&path).unwrap());
        let bad = std::path::PathBuf::from("bad_gripper.urdf");
        (carina_kinematics::parse_robot(&text, &bad).unwrap(), bad)
    }

    fn error_of(edit: impl Fn(&str) -> String) -> String {
        let (robot, path) = edited(edit);
        jaw_hold_in_gripper_base(&robot, &path, "gripper_base")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_bad_gripper_is_an_error_naming_the_file_and_the_jaw() {
        // A jaw missing (renamed, with its joint).
        let e = error_of(|t| t.replace("gripper_jaw_right", "gripper_finger_right"));
        assert!(
            e.contains("bad_gripper.urdf")
                && e.contains("gripper_jaw_right")
                && e.contains("missing"),
            "{e}"
        );
        // A jaw whose collision is a cylinder, not a box.
        let e = error_of(|t| {
            let right = t.find("<link name=\"gripper_jaw_right\">").unwrap();
            let (head, tail) = t.split_at(right);
            let tail = tail.replacen(
                "<collision>\n      <origin xyz=\"0 0 -0.0125\" rpy=\"0 0 0\"/>\n      <geometry><box size=\"0.006 0.004 0.025\"/></geometry>",
                "<collision>\n      <origin xyz=\"0 0 -0.0125\" rpy=\"0 0 0\"/>\n      <geometry><cylinder radius=\"0.002\" length=\"0.025\"/></geometry>",
                1,
            );
            format!("{head}{tail}")
        });
        assert!(
            e.contains("bad_gripper.urdf")
                && e.contains("gripper_jaw_right")
                && e.contains("<box>"),
            "{e}"
        );
        // Jaws that overlap (both on the same side).
        let e = error_of(|t| t.replace("xyz=\"-0.03 -0.004 0.02\"", "xyz=\"-0.03 0.003 0.02\""));
        assert!(
            e.contains("bad_gripper.urdf") && e.contains("overlap"),
            "{e}"
        );
        // Jaws apart along x: they do not face each other.
        let e = error_of(|t| t.replace("xyz=\"-0.03 -0.004 0.02\"", "xyz=\"0.03 -0.004 0.02\""));
        assert!(
            e.contains("bad_gripper.urdf") && e.contains("do not face"),
            "{e}"
        );
    }
}
