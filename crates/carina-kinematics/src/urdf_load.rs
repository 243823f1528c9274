//! Loading serial chains and fixed transforms from URDF files (urdf-rs).
//!
//! # Bounds
//!
//! A URDF is outside data (shared between labs, possibly truncated or crafted), and urdf-rs
//! parses it recursively. Before the parser sees a file, [`read_robot`] / [`parse_robot`] check,
//! in one iterative pass (no recursion, memory independent of the input's depth):
//!
//! * size: at most [`MAX_URDF_BYTES`] (checked while reading, so `/dev/zero` or a FIFO is an
//!   error, not a hang);
//! * nesting: elements at most [`MAX_URDF_DEPTH`] deep (a real URDF is ~5 deep; 100 000 nested
//!   elements used to overflow the stack);
//! * element count: at most [`MAX_URDF_ELEMENTS`];
//! * no DTD: a `<!DOCTYPE …[…]>` internal subset or any `<!ENTITY` declaration is rejected
//!   (that is how an entity-expansion bomb is written; URDF never needs one);
//! * processing instructions (`<?xml …?>`) at most [`MAX_URDF_PI_BYTES`] long.
//!
//! The same pass refuses, as malformed XML, what would hide the rest of the text from it: a
//! comment, CDATA section or processing instruction that never ends, and a tag without a name.
//!
//! Breaking one is a [`KinematicsError::Limit`] naming the file, the limit and the line/column,
//! returned in well under a second and a few MB whatever the input.

use crate::chain::{ChainElement, JointKind, JointLimit, SerialChain};
use crate::xml_check::Refusal;
use crate::{KinematicsError, Result};
use carina_core::Pose;
use carina_core::pose::pose_from_xyz_rpy;
use nalgebra::{Unit, Vector3};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use urdf_rs::{Joint, JointType, Robot};

/// Largest URDF file accepted (bytes): 4 MiB (the shipped UR10e URDF is 8 KB).
pub const MAX_URDF_BYTES: u64 = 4 << 20;
/// Deepest element nesting accepted (`<robot>` is level 1; a URDF needs ~5).
pub const MAX_URDF_DEPTH: usize = 64;
/// Most elements accepted in one URDF.
pub const MAX_URDF_ELEMENTS: usize = 100_000;
/// Longest processing instruction accepted (bytes, `<?` to `?>`): the XML declaration is
/// about 40; the XML reader takes time quadratic in a long one (1.1 s for 211 KB).
pub const MAX_URDF_PI_BYTES: usize = 1024;

/// Reads and parses a URDF file within the [bounds](self#bounds); errors name the file.
pub fn read_robot(path: &Path) -> Result<Robot> {
    use std::io::Read;
    let io_err = |source| KinematicsError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io_err)?;
    let mut bytes = Vec::new();
    file.take(MAX_URDF_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io_err)?;
    if bytes.len() as u64 > MAX_URDF_BYTES {
        return Err(KinematicsError::Limit {
            path: path.to_path_buf(),
            message: format!("file larger than {MAX_URDF_BYTES} bytes (limit MAX_URDF_BYTES)"),
        });
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        KinematicsError::Xml {
            path: path.to_path_buf(),
            message: format!("line {line}: not UTF-8 text (byte {at})"),
        }
    })?;
    parse_robot(&text, path)
}

/// The XML parser's position first, as `line L, column C: reason`, whichever way the parser
/// wrote it (`Parse error; Line: 151, Column: 238, Reason: Duplicate attribute`, or
/// `Syntax: 32:33 Unexpected token inside opening tag`); every other message as it is.
fn xml_position_first(message: &str) -> String {
    let parts: Vec<&str> = message.split("; ").collect();
    if let [_, pos, ..] = parts[..]
        && let Some((l, rest)) = pos.split_once(", Column: ")
        && let Some(line) = l.strip_prefix("Line: ")
        && let Some((col, reason)) = rest.split_once(", Reason: ")
    {
        return format!("line {line}, column {}: {reason}", col.trim());
    }
    let body = message.strip_prefix("Syntax: ").unwrap_or(message);
    if let Some((pos, reason)) = body.split_once(' ')
        && let Some((l, c)) = pos.split_once(':')
        && !l.is_empty()
        && !c.is_empty()
        && l.bytes().chain(c.bytes()).all(|b| b.is_ascii_digit())
    {
        return format!("line {l}, column {c}: {reason}");
    }
    message.to_string()
}

/// Parses URDF text within the [bounds](self#bounds); `path` is used in error messages only.
pub fn parse_robot(text: &str, path: &Path) -> Result<Robot> {
    if text.len() as u64 > MAX_URDF_BYTES {
        return Err(KinematicsError::Limit {
            path: path.to_path_buf(),
            message: format!("text larger than {MAX_URDF_BYTES} bytes (limit MAX_URDF_BYTES)"),
        });
    }
    match crate::xml_check::check_bounds(text) {
        Some(Refusal::Limit(message)) => {
            return Err(KinematicsError::Limit {
                path: path.to_path_buf(),
                message,
            });
        }
        Some(Refusal::Malformed(message)) => {
            return Err(KinematicsError::Xml {
                path: path.to_path_buf(),
                message,
            });
        }
        None => {}
    }
    urdf_rs::read_from_string(text).map_err(|e| {
        let mut message = xml_position_first(&e.to_string());
        if let Some(at) = crate::xml_check::locate_nesting_error(text) {
            message = format!("{message} ({at})");
        } else if !message.starts_with("line ")
            && let Some(at) = crate::xml_check::locate_bad_number(text)
                .or_else(|| crate::xml_check::locate_quoted_value(text, &message))
        {
            message = format!("{message} ({at})");
        }
        KinematicsError::Xml {
            path: path.to_path_buf(),
            message,
        }
    })
}

/// Loads the serial chain from `base_link` to `tip_link` of the URDF at `path`.
///
/// Fixed joints on the way are kept as rigid elements; revolute, continuous and prismatic joints
/// are the degrees of freedom. Errors name the file and the joint/link element on: unreadable
/// file, malformed XML, a missing link, a joint whose parent/child link does not exist, a tip that
/// is not below the base, floating/planar/spherical joints on the chain, and a missing, inverted
/// or non-finite `<limit>` or `<axis>` on a moving joint.
pub fn load_chain(path: impl AsRef<Path>, base_link: &str, tip_link: &str) -> Result<SerialChain> {
    let path = path.as_ref();
    let robot = read_robot(path)?;
    chain_from_robot(&robot, path, base_link, tip_link)
}

/// Builds the chain from an already parsed robot (`path` is used in error messages only).
pub fn chain_from_robot(
    robot: &Robot,
    path: &Path,
    base_link: &str,
    tip_link: &str,
) -> Result<SerialChain> {
    let joints = joint_path(robot, path, base_link, tip_link)?;
    let elements = joints
        .into_iter()
        .map(|j| element_from_joint(j, path))
        .collect::<Result<Vec<_>>>()?;
    Ok(SerialChain {
        source: path.display().to_string(),
        base_link: base_link.to_owned(),
        tip_link: tip_link.to_owned(),
        elements,
    })
}

/// `from_link_from_to_link` between two links of a URDF joined only by fixed joints
/// (e.g. `flange` → `tcp` of a tool, `flange` → `camera_optical` of a camera mount).
///
/// `to_link` may be below `from_link` or above it (then the inverse is returned). A moving joint
/// between them is an [`KinematicsError::UnsupportedJoint`] error.
pub fn load_fixed_transform(
    path: impl AsRef<Path>,
    from_link: &str,
    to_link: &str,
) -> Result<Pose> {
    let path = path.as_ref();
    let robot = read_robot(path)?;
    let (chain, inverted) = match chain_from_robot(&robot, path, from_link, to_link) {
        Ok(c) => (c, false),
        Err(err @ KinematicsError::BrokenChain { .. }) => {
            // Maybe `from_link` is below `to_link`; report the original error if not.
            match chain_from_robot(&robot, path, to_link, from_link) {
                Ok(c) => (c, true),
                Err(_) => return Err(err),
            }
        }
        Err(e) => return Err(e),
    };
    if let Some(e) = chain.elements.iter().find(|e| e.kind != JointKind::Fixed) {
        return Err(KinematicsError::UnsupportedJoint {
            path: path.to_path_buf(),
            joint: e.joint_name.clone(),
            joint_type: format!("{:?}", e.kind).to_lowercase(),
            message: format!("only fixed joints may lie between `{from_link}` and `{to_link}`"),
        });
    }
    let pose = chain.fk(&[]);
    Ok(if inverted { pose.inverse() } else { pose })
}

fn link_element(path: &Path, element: String, link: &str) -> KinematicsError {
    KinematicsError::MissingLink {
        path: path.to_path_buf(),
        element,
        link: link.to_owned(),
    }
}

/// The joints from `base` down to `tip`, in order, after checking the tree's consistency.
fn joint_path<'r>(robot: &'r Robot, path: &Path, base: &str, tip: &str) -> Result<Vec<&'r Joint>> {
    let links: BTreeSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    for (what, name) in [("requested base link", base), ("requested tip link", tip)] {
        if !links.contains(name) {
            return Err(link_element(
                path,
                format!("{what} (<link name=\"{name}\">)"),
                name,
            ));
        }
    }
    let mut parent_joint: BTreeMap<&str, &Joint> = BTreeMap::new();
    for j in &robot.joints {
        if !links.contains(j.parent.link.as_str()) {
            return Err(KinematicsError::BrokenChain {
                path: path.to_path_buf(),
                element: format!("joint `{}` <parent link=\"{}\">", j.name, j.parent.link),
                message: format!("parent link `{}` does not exist", j.parent.link),
            });
        }
        if !links.contains(j.child.link.as_str()) {
            return Err(link_element(
                path,
                format!("joint `{}` <child link=\"{}\">", j.name, j.child.link),
                &j.child.link,
            ));
        }
        if let Some(other) = parent_joint.insert(j.child.link.as_str(), j) {
            return Err(KinematicsError::BrokenChain {
                path: path.to_path_buf(),
                element: format!("joint `{}` <child link=\"{}\">", j.name, j.child.link),
                message: format!(
                    "link `{}` is also the child of joint `{}`",
                    j.child.link, other.name
                ),
            });
        }
    }
    let mut chain = Vec::new();
    let mut visited = BTreeSet::new();
    let mut current = tip;
    while current != base {
        if !visited.insert(current) {
            return Err(KinematicsError::BrokenChain {
                path: path.to_path_buf(),
                element: format!("<link name=\"{current}\">"),
                message: "the joints form a loop".into(),
            });
        }
        let Some(j) = parent_joint.get(current) else {
            return Err(KinematicsError::BrokenChain {
                path: path.to_path_buf(),
                element: format!("<link name=\"{current}\">"),
                message: format!(
                    "no joint has `{current}` as child, so tip link `{tip}` is not below base link `{base}`"
                ),
            });
        };
        chain.push(*j);
        current = j.parent.link.as_str();
    }
    chain.reverse();
    Ok(chain)
}

fn element_from_joint(j: &Joint, path: &Path) -> Result<ChainElement> {
    let bad = |element: &str, message: String| KinematicsError::BadJoint {
        path: path.to_path_buf(),
        joint: j.name.clone(),
        element: element.to_owned(),
        message,
    };
    let (xyz, rpy) = (j.origin.xyz.0, j.origin.rpy.0);
    if xyz.iter().chain(&rpy).any(|v| !v.is_finite()) {
        return Err(bad("<origin>", "non-finite xyz/rpy".into()));
    }
    let kind = match j.joint_type {
        JointType::Fixed => JointKind::Fixed,
        JointType::Revolute | JointType::Continuous => JointKind::Revolute,
        JointType::Prismatic => JointKind::Prismatic,
        ref other => {
            return Err(KinematicsError::UnsupportedJoint {
                path: path.to_path_buf(),
                joint: j.name.clone(),
                joint_type: format!("{other:?}").to_lowercase(),
                message: "a serial chain supports fixed, revolute, continuous and prismatic joints"
                    .into(),
            });
        }
    };
    let axis_v = Vector3::from(j.axis.xyz.0);
    let axis = if kind == JointKind::Fixed {
        Unit::new_normalize(Vector3::z())
    } else {
        if !(axis_v.iter().all(|v| v.is_finite()) && axis_v.norm() > 1e-9) {
            return Err(bad(
                "<axis>",
                format!("axis {:?} is not a finite non-zero vector", j.axis.xyz.0),
            ));
        }
        Unit::new_normalize(axis_v)
    };
    let limit = match j.joint_type {
        JointType::Fixed => None,
        JointType::Continuous => {
            let l = &j.limit;
            if !(l.velocity.is_finite() && l.velocity > 0.0) {
                return Err(bad("<limit>", "continuous joint needs velocity > 0".into()));
            }
            Some(JointLimit {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                velocity: l.velocity,
                effort: l.effort,
            })
        }
        _ => {
            let l = &j.limit;
            // urdf-rs fills a missing <limit> with zeros, which this check rejects as well.
            if !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
                return Err(bad(
                    "<limit>",
                    format!(
                        "missing or inverted position limits (lower = {}, upper = {}); need lower < upper",
                        l.lower, l.upper
                    ),
                ));
            }
            if !(l.velocity.is_finite() && l.velocity > 0.0) {
                return Err(bad(
                    "<limit>",
                    format!("velocity = {} must be > 0", l.velocity),
                ));
            }
            if !(l.effort.is_finite() && l.effort >= 0.0) {
                return Err(bad("<limit>", format!("effort = {} must be ≥ 0", l.effort)));
            }
            Some(JointLimit {
                lower: l.lower,
                upper: l.upper,
                velocity: l.velocity,
                effort: l.effort,
            })
        }
    };
    Ok(ChainElement {
        joint_name: j.name.clone(),
        child_link: j.child.link.clone(),
        parent_from_joint: pose_from_xyz_rpy(xyz, rpy),
        kind,
        axis,
        limit,
    })
}

#[cfg(test)]
mod xml_message_tests {
    use super::xml_position_first;

    #[test]
    fn the_parser_position_comes_first_in_lower_case() {
        assert_eq!(
            xml_position_first("Parse error; Line: 151, Column: 238, Reason: Duplicate attribute"),
            "line 151, column 238: Duplicate attribute"
        );
        assert_eq!(
            xml_position_first("missing field `name`"),
            "missing field `name`"
        );
    }
}
