//! A serial kinematic chain (base link → tip link) and its forward kinematics and Jacobian.

use crate::{KinematicsError, Result};
use carina_core::{JointLimits, Pose};
use nalgebra::{Matrix6xX, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// How a chain element moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rigid: contributes only its origin transform.
    Fixed,
    /// Rotation about the axis (URDF `revolute`, or `continuous` with infinite position limits).
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

/// Position, velocity and effort limits of one moving joint, as read from `<limit>`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimit {
    /// Lower position limit (rad or m; `-inf` for a continuous joint).
    pub lower: f64,
    /// Upper position limit (rad or m; `+inf` for a continuous joint).
    pub upper: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
    /// Effort limit (N·m or N).
    pub effort: f64,
}

/// One joint of the chain and the link it carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainElement {
    /// The URDF joint name.
    pub joint_name: String,
    /// The joint's child link (its frame is the joint frame after the motion).
    pub child_link: String,
    /// The joint's `<origin>`: `parent_link_from_joint_frame` at zero joint position.
    pub parent_from_joint: Pose,
    /// How it moves.
    pub kind: JointKind,
    /// Unit motion axis in the joint frame (unused for fixed joints).
    pub axis: Unit<Vector3<f64>>,
    /// Limits (`None` for fixed joints).
    pub limit: Option<JointLimit>,
}

impl ChainElement {
    /// `joint_frame_from_child_link` for joint position `q`.
    fn motion(&self, q: f64) -> Pose {
        match self.kind {
            JointKind::Fixed => Pose::identity(),
            JointKind::Revolute => Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Pose::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }
}

/// A serial chain from `base_link` to `tip_link`; the moving joints define its degrees of freedom.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SerialChain {
    /// Where the chain came from (the URDF path) — used in error messages.
    pub source: String,
    /// Root link of the chain.
    pub base_link: String,
    /// Last link of the chain.
    pub tip_link: String,
    /// The joints from base to tip (fixed ones included).
    pub elements: Vec<ChainElement>,
}

impl SerialChain {
    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.elements
            .iter()
            .filter(|e| e.kind != JointKind::Fixed)
            .count()
    }

    /// The moving joints, in order.
    pub fn moving_joints(&self) -> impl Iterator<Item = &ChainElement> {
        self.elements.iter().filter(|e| e.kind != JointKind::Fixed)
    }

    /// Names of the moving joints, in order.
    pub fn joint_names(&self) -> Vec<String> {
        self.moving_joints().map(|e| e.joint_name.clone()).collect()
    }

    /// Link names in chain order: the base link, then each element's child link.
    pub fn link_names(&self) -> Vec<&str> {
        std::iter::once(self.base_link.as_str())
            .chain(self.elements.iter().map(|e| e.child_link.as_str()))
            .collect()
    }

    /// `base_from_tip` for joint positions `q` (one value per moving joint).
    ///
    /// Missing values are taken as 0 and extra values are ignored; use [`SerialChain::try_fk`]
    /// to have the length checked.
    pub fn fk(&self, q: &[f64]) -> Pose {
        let mut k = 0;
        let mut base_from_link = Pose::identity();
        for e in &self.elements {
            base_from_link *= e.parent_from_joint;
            if e.kind != JointKind::Fixed {
                base_from_link *= e.motion(q.get(k).copied().unwrap_or(0.0));
                k += 1;
            }
        }
        base_from_link
    }

    /// `base_from_tip`, checking that `q` has exactly [`SerialChain::dof`] entries.
    pub fn try_fk(&self, q: &[f64]) -> Result<Pose> {
        self.check_dof("SerialChain::fk", q)?;
        Ok(self.fk(q))
    }

    /// `base_from_link` of every link in [`SerialChain::link_names`] order (base first).
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Pose>> {
        self.check_dof("SerialChain::link_poses", q)?;
        let mut poses = Vec::with_capacity(self.elements.len() + 1);
        let mut base_from_link = Pose::identity();
        poses.push(base_from_link);
        let mut k = 0;
        for e in &self.elements {
            base_from_link *= e.parent_from_joint;
            if e.kind != JointKind::Fixed {
                base_from_link *= e.motion(q[k]);
                k += 1;
            }
            poses.push(base_from_link);
        }
        Ok(poses)
    }

    /// Geometric Jacobian (6 × dof) of the tip origin, in the base frame: rows 0–2 map joint
    /// rates to the linear velocity of the tip origin (m/s), rows 3–5 to the angular velocity.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        let tip = self.try_fk(q)?;
        self.jacobian_at_point(q, &Point3::from(tip.translation.vector))
    }

    /// Geometric Jacobian of a point rigidly attached to the tip, given in base coordinates.
    pub fn jacobian_at_point(
        &self,
        q: &[f64],
        point_in_base: &Point3<f64>,
    ) -> Result<Matrix6xX<f64>> {
        self.check_dof("SerialChain::jacobian", q)?;
        let mut jac = Matrix6xX::zeros(self.dof());
        let mut base_from_link = Pose::identity();
        let mut k = 0;
        for e in &self.elements {
            base_from_link *= e.parent_from_joint;
            if e.kind == JointKind::Fixed {
                continue;
            }
            let axis_in_base = base_from_link.rotation * e.axis.into_inner();
            let origin_in_base = base_from_link.translation.vector;
            let (lin, ang) = match e.kind {
                JointKind::Revolute => (
                    axis_in_base.cross(&(point_in_base.coords - origin_in_base)),
                    axis_in_base,
                ),
                _ => (axis_in_base, Vector3::zeros()),
            };
            jac.fixed_view_mut::<3, 1>(0, k).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, k).copy_from(&ang);
            base_from_link *= e.motion(q[k]);
            k += 1;
        }
        Ok(jac)
    }

    /// The joint-limit table of the moving joints, with caller-chosen acceleration limits
    /// (URDF has none).
    pub fn joint_limits(&self, max_acceleration_rad_per_s2: Vec<f64>) -> Result<JointLimits> {
        let joints: Vec<&ChainElement> = self.moving_joints().collect();
        let lim = |e: &ChainElement| {
            e.limit.unwrap_or(JointLimit {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                velocity: f64::INFINITY,
                effort: f64::INFINITY,
            })
        };
        let limits = JointLimits {
            names: joints.iter().map(|e| e.joint_name.clone()).collect(),
            lower_rad: joints.iter().map(|e| lim(e).lower).collect(),
            upper_rad: joints.iter().map(|e| lim(e).upper).collect(),
            max_velocity_rad_per_s: joints.iter().map(|e| lim(e).velocity).collect(),
            max_acceleration_rad_per_s2,
            max_effort_nm: joints.iter().map(|e| lim(e).effort).collect(),
        };
        limits.validate()?;
        Ok(limits)
    }

    pub(crate) fn check_dof(&self, context: &str, q: &[f64]) -> Result<()> {
        let n = self.dof();
        if q.len() != n {
            return Err(KinematicsError::DofMismatch {
                context: format!("{context} ({})", self.source),
                expected: n,
                actual: q.len(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_link() -> SerialChain {
        let z = Vector3::z_axis();
        let el = |name: &str, x: f64, kind| ChainElement {
            joint_name: name.into(),
            child_link: format!("{name}_link"),
            parent_from_joint: Pose::translation(x, 0.0, 0.0),
            kind,
            axis: z,
            limit: Some(JointLimit {
                lower: -3.0,
                upper: 3.0,
                velocity: 1.0,
                effort: 1.0,
            }),
        };
        SerialChain {
            source: "test".into(),
            base_link: "base".into(),
            tip_link: "tip".into(),
            elements: vec![
                el("j1", 0.0, JointKind::Revolute),
                el("j2", 1.0, JointKind::Revolute),
                ChainElement {
                    limit: None,
                    ..el("tip", 0.5, JointKind::Fixed)
                },
            ],
        }
    }

    #[test]
    fn planar_two_link_fk_and_jacobian() {
        let c = two_link();
        assert_eq!(c.dof(), 2);
        let q = [0.3, -0.7];
        let p = c.fk(&q).translation.vector;
        let expect_x = 0.3f64.cos() + 0.5 * (-0.4f64).cos();
        let expect_y = 0.3f64.sin() + 0.5 * (-0.4f64).sin();
        assert!((p.x - expect_x).abs() < 1e-12 && (p.y - expect_y).abs() < 1e-12);
        let j = c.jacobian(&q).unwrap();
        let h = 1e-6;
        for k in 0..2 {
            let mut qp = q;
            qp[k] += h;
            let mut qm = q;
            qm[k] -= h;
            let d = (c.fk(&qp).translation.vector - c.fk(&qm).translation.vector) / (2.0 * h);
            assert!((j.fixed_view::<3, 1>(0, k) - d).norm() < 1e-8);
            assert!((j[(5, k)] - 1.0).abs() < 1e-12);
        }
        assert!(c.try_fk(&[0.0]).is_err());
        assert_eq!(c.link_poses(&q).unwrap().len(), 4);
    }
}
