//! Closed-form inverse kinematics of Universal Robots arms.
//!
//! [`UrDh`] holds the DH parameters, [`solve_dh`] the analytic solution (see [`solve`] for the
//! derivation and the singularity choices), [`UrIk`] ties it to a loaded chain (base and flange
//! offsets read from the URDF joint origins) and [`select`] wraps, filters by joint limits and
//! picks the branch nearest the current joints.

pub mod refine;
pub mod select;
pub mod solve;

pub use refine::{refine_on_chain, solve_on_chain};
pub use select::{fit_to_limits, nearest_in_limits, weighted_distance_sq};
pub use solve::{same_solution, solve_dh, unreachable_reason, wrap_to_pi};

use crate::calibration::DhTable;
use crate::chain::{JointKind, SerialChain};
use crate::{KinematicsError, Result};
use carina_core::Pose;
use nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// DH parameters of a UR arm (standard DH, alpha = [π/2, 0, 0, π/2, −π/2, 0], metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UrDh {
    /// Base to shoulder height.
    pub d1: f64,
    /// Upper-arm length (negative in UR's convention).
    pub a2: f64,
    /// Forearm length (negative in UR's convention).
    pub a3: f64,
    /// Shoulder-to-wrist-1 offset along the parallel joint axes.
    pub d4: f64,
    /// Wrist 1 to wrist 2.
    pub d5: f64,
    /// Wrist 2 to the flange.
    pub d6: f64,
}

impl UrDh {
    /// UR10e (Universal_Robots_ROS2_Description `config/ur10e`).
    pub const UR10E: UrDh = UrDh {
        d1: 0.1807,
        a2: -0.6127,
        a3: -0.57155,
        d4: 0.17415,
        d5: 0.11985,
        d6: 0.11655,
    };
    /// UR5 (CB3; Universal_Robots_ROS2_Description `config/ur5`).
    pub const UR5: UrDh = UrDh {
        d1: 0.089159,
        a2: -0.425,
        a3: -0.39225,
        d4: 0.10915,
        d5: 0.09465,
        d6: 0.0823,
    };

    /// `dh0_from_dh6` by the DH product (used to cross-check loaded chains): the nominal
    /// [`DhTable`]'s.
    pub fn fk(&self, q: &[f64; 6]) -> Pose {
        DhTable::nominal(self).fk(q)
    }

    fn check(&self, source: &str) -> Result<()> {
        let ok = [self.d4, self.d5, self.d6]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
            && [self.a2, self.a3]
                .iter()
                .all(|v| v.is_finite() && v.abs() > 1e-6)
            && self.d1.is_finite();
        if ok {
            Ok(())
        } else {
            Err(KinematicsError::NotUrChain {
                source_name: source.to_owned(),
                joint: "-".into(),
                message: format!("DH parameters {self:?} need d4, d5, d6 > 0 and a2, a3 ≠ 0"),
            })
        }
    }
}

/// The closed-form IK bound to a concrete base and flange frame.
///
/// `base_from_flange = base_from_dh0 · dh0_from_dh6(q) · dh6_from_flange`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UrIk {
    /// DH parameters.
    pub dh: UrDh,
    /// Where DH frame 0 sits in the chain's base link (identity for this project's URDFs).
    pub base_from_dh0: Pose,
    /// Fixed frames after the last joint (identity when the flange is `wrist_3_link`).
    pub dh6_from_flange: Pose,
}

/// Tolerance (m / rad) on the URDF joint origins when recognizing the UR DH structure.
pub const STRUCTURE_TOL: f64 = 1e-9;

impl UrIk {
    /// IK for a chain whose base is DH frame 0 and whose flange is DH frame 6.
    pub fn new(dh: UrDh) -> Self {
        Self {
            dh,
            base_from_dh0: Pose::identity(),
            dh6_from_flange: Pose::identity(),
        }
    }

    /// Reads the DH parameters from a loaded chain's joint origins.
    ///
    /// The chain needs 6 revolute joints about their +z axes; fixed joints are folded into the
    /// next joint's origin (or into `dh6_from_flange` after the last). Joint 1's origin gives
    /// `d1` (its translation along its own z) and `base_from_dh0`; joints 2–6 must have the
    /// origins the DH table implies — `rpy (π/2,0,0)`; `xyz (a2,0,0)`; `xyz (a3,0,d4)`;
    /// `xyz (0,−d5,0) rpy (π/2,0,0)`; `xyz (0,d6,0) rpy (−π/2,0,0)` — within [`STRUCTURE_TOL`].
    pub fn from_chain(chain: &SerialChain) -> Result<Self> {
        let src = chain.source.as_str();
        let not_ur = |joint: &str, message: String| KinematicsError::NotUrChain {
            source_name: src.to_owned(),
            joint: joint.to_owned(),
            message,
        };
        let mut origins: Vec<(String, Pose)> = Vec::with_capacity(6);
        let mut pending = Pose::identity();
        for e in &chain.elements {
            pending *= e.parent_from_joint;
            if e.kind == JointKind::Fixed {
                continue;
            }
            if e.kind != JointKind::Revolute {
                return Err(not_ur(&e.joint_name, "joint is not revolute".into()));
            }
            if (e.axis.into_inner() - Vector3::z()).norm() > STRUCTURE_TOL {
                return Err(not_ur(
                    &e.joint_name,
                    format!("axis {:?} is not +z", e.axis.into_inner()),
                ));
            }
            origins.push((e.joint_name.clone(), pending));
            pending = Pose::identity();
        }
        if origins.len() != 6 {
            return Err(not_ur(
                &chain.tip_link,
                format!("chain has {} moving joints, need 6", origins.len()),
            ));
        }
        let o1 = origins[0].1;
        let d1 = o1.translation.vector.dot(&(o1.rotation * Vector3::z()));
        let base_from_dh0 = o1 * Translation3::new(0.0, 0.0, -d1);
        let t = |i: usize| origins[i].1.translation.vector;
        let dh = UrDh {
            d1,
            a2: t(2).x,
            a3: t(3).x,
            d4: t(3).z,
            d5: -t(4).y,
            d6: t(5).y,
        };
        let rx = |a: f64| {
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&Vector3::x_axis(), a))
        };
        let expected = [
            (Vector3::zeros(), rx(FRAC_PI_2)),
            (Vector3::new(dh.a2, 0.0, 0.0), rx(0.0)),
            (Vector3::new(dh.a3, 0.0, dh.d4), rx(0.0)),
            (Vector3::new(0.0, -dh.d5, 0.0), rx(FRAC_PI_2)),
            (Vector3::new(0.0, dh.d6, 0.0), rx(-FRAC_PI_2)),
        ];
        for (i, (xyz, rot)) in expected.iter().enumerate() {
            let (name, o) = &origins[i + 1];
            let dt = (o.translation.vector - xyz).norm();
            let dr = o.rotation.angle_to(rot);
            if dt > STRUCTURE_TOL || dr > STRUCTURE_TOL {
                return Err(not_ur(
                    name,
                    format!(
                        "origin xyz {:?} differs from the DH form {:?} by {dt:.3e} m / {dr:.3e} rad",
                        o.translation.vector.as_slice(),
                        xyz.as_slice()
                    ),
                ));
            }
        }
        dh.check(src)?;
        let ik = Self {
            dh,
            base_from_dh0,
            dh6_from_flange: pending,
        };
        // Cross-check against the chain itself.
        for q in [
            [0.0; 6],
            [0.3, -1.1, 1.7, -0.4, 0.9, 2.2],
            [-2.5, 0.7, -2.9, 3.0, -1.3, -0.6],
        ] {
            let (dt, dr) = carina_core::pose::pose_distance(&ik.fk(&q), &chain.fk(&q));
            if dt > 1e-9 || dr > 1e-9 {
                return Err(not_ur(
                    &chain.tip_link,
                    format!("DH model deviates from the chain by {dt:.3e} m / {dr:.3e} rad"),
                ));
            }
        }
        Ok(ik)
    }

    /// `base_from_flange` for joints `q`.
    pub fn fk(&self, q: &[f64; 6]) -> Pose {
        self.base_from_dh0 * self.dh.fk(q) * self.dh6_from_flange
    }

    /// The DH-frame pose that the solver sees for a flange pose.
    fn dh0_from_dh6(&self, base_from_flange: &Pose) -> Pose {
        self.base_from_dh0.inverse() * base_from_flange * self.dh6_from_flange.inverse()
    }

    /// All solutions (joints in `[−π, π]`, no limit filtering) for `base_from_flange`;
    /// `hint` resolves the wrist singularity (see [`solve`]).
    pub fn solve(&self, base_from_flange: &Pose, hint: &[f64; 6]) -> Vec<[f64; 6]> {
        solve_dh(&self.dh, &self.dh0_from_dh6(base_from_flange), hint)
    }

    /// Why [`UrIk::solve`] has no solution for `base_from_flange` (`None` if it has one).
    pub fn unreachable_reason(&self, base_from_flange: &Pose) -> Option<String> {
        unreachable_reason(&self.dh, &self.dh0_from_dh6(base_from_flange))
    }
}
