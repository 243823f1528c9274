//! A UR arm model: the URDF chain, its closed-form IK, the mounted tool and the joint limits.

use crate::calibration::{ArmCalibration, DhTable};
use crate::chain::SerialChain;
use crate::frames::ArmFrames;
use crate::trajectory::CartesianLineSpec;
use crate::ur_ik::{
    UrDh, UrIk, fit_to_limits, refine_on_chain, same_solution, solve_on_chain, weighted_distance_sq,
};
use crate::urdf_load::{load_chain, load_fixed_transform, read_robot};
use crate::{KinematicsError, Result};
use carina_core::{ForwardKinematics, JointLimits, Pose, Trajectory};
use nalgebra::{Matrix6, Point3};
use std::path::Path;

/// Default acceleration limits are the velocity limit reached in this time (s): UR10e shoulder
/// 2.094 rad/s → 4.19 rad/s², wrists/UR5 3.142 rad/s → 6.28 rad/s². URDF has no acceleration
/// limits; these are conservative against UR's own joint acceleration maximum. Override them with
/// [`ArmModel::set_acceleration_limits`].
pub const DEFAULT_ACCEL_RAMP_S: f64 = 0.5;

/// A tool (or camera mount) URDF and the two links whose fixed transform is `flange_from_tcp`.
#[derive(Debug, Clone, Copy)]
pub struct ToolMount<'a> {
    /// The tool URDF.
    pub urdf: &'a Path,
    /// The link bolted to the arm flange (`flange` in this project's tool URDFs).
    pub flange_link: &'a str,
    /// The tool-centre frame (`tcp`, `camera_optical`).
    pub tcp_link: &'a str,
}

/// The tool's fixed `flange_from_tcp` (identity without a tool).
fn flange_from_tcp(tool: Option<ToolMount<'_>>) -> Result<Pose> {
    match tool {
        Some(t) => load_fixed_transform(t.urdf, t.flange_link, t.tcp_link),
        None => Ok(Pose::identity()),
    }
}

/// A calibration in use, and the description's own chain it replaced.
#[derive(Debug, Clone, PartialEq)]
struct Calibrated {
    calibration: ArmCalibration,
    nominal_chain: SerialChain,
}

/// A 6-joint UR arm with a tool: forward kinematics (URDF chain), closed-form IK, limits.
///
/// With a kinematics calibration ([`ArmModel::with_calibration`]) the chain is the calibrated
/// one; the closed-form IK stays the nominal table's and each of its solutions is moved onto
/// the calibrated chain ([`solve_on_chain`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    chain: SerialChain,
    ik: UrIk,
    calibration: Option<Box<Calibrated>>,
    flange_from_tcp: Pose,
    limits: JointLimits,
    ik_weights: [f64; 6],
    frames: Option<ArmFrames>,
}

impl ArmModel {
    /// Loads the chain `base_link → flange_link` from `urdf` and, if given, the tool's fixed
    /// `flange_from_tcp` (identity without a tool).
    pub fn load(
        urdf: impl AsRef<Path>,
        base_link: &str,
        flange_link: &str,
        tool: Option<ToolMount<'_>>,
    ) -> Result<Self> {
        let chain = load_chain(urdf, base_link, flange_link)?;
        Self::from_chain(chain, flange_from_tcp(tool)?)
    }

    /// The UR10e from `urdf` (the controller's base → flange, [`ArmFrames::resolve`]) with the
    /// cautery tool's `flange` → `tcp` transform from `tool_urdf`, if given.
    pub fn ur10e_from_urdf(urdf: impl AsRef<Path>, tool_urdf: Option<&Path>) -> Result<Self> {
        let tool = tool_urdf.map(|p| ToolMount {
            urdf: p,
            flange_link: "flange",
            tcp_link: "tcp",
        });
        Self::load_ur(urdf.as_ref(), tool)
    }

    /// The UR5 from `urdf` with the camera mount's `flange` → `camera_optical` transform from
    /// `mount_urdf`, if given (then "tcp" means the camera's optical frame).
    pub fn ur5_from_urdf(urdf: impl AsRef<Path>, mount_urdf: Option<&Path>) -> Result<Self> {
        let tool = mount_urdf.map(|p| ToolMount {
            urdf: p,
            flange_link: "flange",
            tcp_link: "camera_optical",
        });
        Self::load_ur(urdf.as_ref(), tool)
    }

    /// A UR description, its frames found by name ([`ArmFrames::resolve`]).
    fn load_ur(urdf: &Path, tool: Option<ToolMount<'_>>) -> Result<Self> {
        let robot = read_robot(urdf)?;
        let frames = ArmFrames::resolve(&robot, urdf)?;
        let chain = frames.chain(&robot, urdf)?;
        let mut arm = Self::from_chain(chain, flange_from_tcp(tool)?)?;
        arm.frames = Some(frames);
        Ok(arm)
    }

    /// The controller frames the arm was loaded with (none when built from a chain or from
    /// explicitly named links).
    pub fn frames(&self) -> Option<&ArmFrames> {
        self.frames.as_ref()
    }

    /// `base_from_root`: where the URDF's root link sits in the controller's base frame
    /// (identity unless the description is ROS-Industrial's).
    pub fn base_from_root(&self) -> Pose {
        self.frames
            .as_ref()
            .map_or(Pose::identity(), |f| f.base_from_root)
    }

    /// The link the tool is bolted to (the controller's flange frame).
    pub fn flange_link(&self) -> &str {
        &self.chain.tip_link
    }

    /// Builds the arm from a loaded chain (it must have the UR DH structure, see
    /// [`UrIk::from_chain`], and 6 limited joints).
    pub fn from_chain(chain: SerialChain, flange_from_tcp: Pose) -> Result<Self> {
        let ik = UrIk::from_chain(&chain)?;
        let accel = chain
            .moving_joints()
            .map(|e| {
                e.limit
                    .map_or(f64::INFINITY, |l| l.velocity / DEFAULT_ACCEL_RAMP_S)
            })
            .collect();
        let limits = chain.joint_limits(accel)?;
        Ok(Self {
            chain,
            ik,
            flange_from_tcp,
            limits,
            ik_weights: [1.0; 6],
            frames: None,
            calibration: None,
        })
    }

    /// This arm with its own kinematics calibration ([`ArmCalibration::apply`] on the nominal
    /// chain; a calibration already applied is replaced).
    pub fn with_calibration(&self, calibration: ArmCalibration) -> Result<Self> {
        let nominal = self.nominal_chain();
        let chain = calibration.apply(&nominal)?;
        Ok(Self {
            chain,
            calibration: Some(Box::new(Calibrated {
                calibration,
                nominal_chain: nominal,
            })),
            ..self.clone()
        })
    }

    /// This arm calibrated with a controller's DH table (see [`ArmCalibration::from_dh`]).
    pub fn with_dh_calibration(&self, table: &DhTable, checksum: [u32; 6]) -> Result<Self> {
        self.with_calibration(ArmCalibration::from_dh(
            table,
            self.ik.base_from_dh0,
            checksum,
        )?)
    }

    /// The calibration in use (`None`: the nominal table).
    pub fn calibration(&self) -> Option<&ArmCalibration> {
        self.calibration.as_ref().map(|c| &c.calibration)
    }

    /// The same arm on the nominal table (no calibration).
    pub fn nominal(&self) -> Self {
        Self {
            chain: self.nominal_chain(),
            calibration: None,
            ..self.clone()
        }
    }

    /// The chain of the description itself, before any calibration.
    fn nominal_chain(&self) -> SerialChain {
        self.calibration
            .as_ref()
            .map_or_else(|| self.chain.clone(), |c| c.nominal_chain.clone())
    }

    /// `base_from_tcp` (the tool frame; the flange when there is no tool).
    pub fn fk(&self, q: &[f64; 6]) -> Pose {
        self.fk_flange(q) * self.flange_from_tcp
    }

    /// `base_from_flange` (URDF chain product).
    pub fn fk_flange(&self, q: &[f64; 6]) -> Pose {
        self.chain.fk(q)
    }

    /// Geometric Jacobian of the tcp in the base frame (rows: linear m/s, then angular rad/s).
    pub fn jacobian_tcp(&self, q: &[f64; 6]) -> Result<Matrix6<f64>> {
        let tcp = Point3::from(self.fk(q).translation.vector);
        let j = self.chain.jacobian_at_point(q, &tcp)?;
        Ok(j.fixed_columns::<6>(0).into_owned())
    }

    /// All IK solutions for a tcp pose, each joint in its representation within the limits
    /// nearest to 0 (i.e. `[−π, π]` for this project's arms); up to 8.
    pub fn ik_all(&self, base_from_tcp: &Pose) -> Vec<[f64; 6]> {
        self.ik_all_flange(&(base_from_tcp * self.flange_from_tcp.inverse()))
    }

    /// All IK solutions for a flange pose (see [`ArmModel::ik_all`]).
    pub fn ik_all_flange(&self, base_from_flange: &Pose) -> Vec<[f64; 6]> {
        self.ik_all_near_flange(base_from_flange, &[0.0; 6])
    }

    /// All IK solutions for a flange pose, each joint wrapped (by 2π) to the representation
    /// within its limits nearest to `current`; solutions with a joint outside its limits in
    /// every representation are dropped. `current` also resolves the wrist singularity (q6).
    pub fn ik_all_near_flange(&self, base_from_flange: &Pose, current: &[f64; 6]) -> Vec<[f64; 6]> {
        let closed_form = self.ik.solve(base_from_flange, current);
        let solutions: Vec<[f64; 6]> = if self.calibration.is_none() {
            closed_form
        } else {
            let mut refined: Vec<[f64; 6]> = Vec::with_capacity(closed_form.len());
            for q in closed_form
                .iter()
                .filter_map(|s| solve_on_chain(&self.ik, &self.chain, base_from_flange, s))
            {
                if !refined.iter().any(|r| same_solution(r, &q)) {
                    refined.push(q);
                }
            }
            if refined.is_empty() {
                // The calibrated pose lies just across a boundary of the nominal closed form
                // (the shoulder cylinder, the elbow's reach): start from the current joints.
                refined.extend(refine_on_chain(&self.chain, base_from_flange, current));
            }
            refined
        };
        solutions
            .iter()
            .filter_map(|s| fit_to_limits(s, current, &self.limits))
            .collect()
    }

    /// The IK solution for a tcp pose nearest to `current` (minimum weighted squared joint
    /// distance, weights [`ArmModel::ik_weights`]).
    pub fn ik_nearest(&self, base_from_tcp: &Pose, current: &[f64; 6]) -> Result<[f64; 6]> {
        self.ik_nearest_flange(&(base_from_tcp * self.flange_from_tcp.inverse()), current)
    }

    /// The IK solution for a flange pose nearest to `current` (see [`ArmModel::ik_nearest`]).
    pub fn ik_nearest_flange(
        &self,
        base_from_flange: &Pose,
        current: &[f64; 6],
    ) -> Result<[f64; 6]> {
        if let Some((i, name)) = self.limits.position_violation(current) {
            return Err(KinematicsError::invalid(
                "ArmModel::ik_nearest",
                format!("current[{i}] ({name})"),
                format!(
                    "{} rad is outside the joint limits or not finite",
                    current[i]
                ),
            ));
        }
        let mut best: Option<([f64; 6], f64)> = None;
        for s in self.ik_all_near_flange(base_from_flange, current) {
            let d = weighted_distance_sq(&s, current, &self.ik_weights);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((s, d));
            }
        }
        if let Some((s, _)) = best {
            return Ok(s);
        }
        let reason = self
            .ik
            .unreachable_reason(base_from_flange)
            .unwrap_or_else(|| {
                format!(
                    "all {} closed-form solutions violate the joint limits of {}",
                    self.ik.solve(base_from_flange, current).len(),
                    self.chain.source
                )
            });
        Err(KinematicsError::Unreachable { reason })
    }

    /// A rest-to-rest joint trajectory through `waypoints` within this arm's limits
    /// (see [`crate::trajectory::joint_trajectory`]).
    pub fn joint_trajectory(&self, waypoints: &[[f64; 6]], dt_s: f64) -> Result<Trajectory> {
        let w: Vec<Vec<f64>> = waypoints.iter().map(|q| q.to_vec()).collect();
        crate::trajectory::joint_trajectory(&w, &self.limits, dt_s)
    }

    /// A constant-speed straight tcp line from `fk(q_start)`-consistent `base_from_tcp_start`
    /// to `base_from_tcp_end` (see [`crate::trajectory::cartesian_line`]).
    pub fn cartesian_line(
        &self,
        base_from_tcp_start: &Pose,
        base_from_tcp_end: &Pose,
        q_start: &[f64; 6],
        spec: &CartesianLineSpec,
    ) -> Result<Trajectory> {
        crate::trajectory::cartesian_line(
            self,
            base_from_tcp_start,
            base_from_tcp_end,
            q_start,
            spec,
        )
    }

    /// Joint limits (from the URDF; accelerations from [`DEFAULT_ACCEL_RAMP_S`] unless set).
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Replaces the acceleration limits (rad/s², one per joint, all > 0).
    pub fn set_acceleration_limits(&mut self, max_acceleration_rad_per_s2: [f64; 6]) -> Result<()> {
        let mut limits = self.limits.clone();
        limits.max_acceleration_rad_per_s2 = max_acceleration_rad_per_s2.to_vec();
        limits.validate()?;
        self.limits = limits;
        Ok(())
    }

    /// Lowers the velocity limits (rad/s, one per joint, each in `(0, URDF limit]`), e.g. for a
    /// speed-scaled mode; raising them above the URDF is refused.
    pub fn set_velocity_limits(&mut self, max_velocity_rad_per_s: [f64; 6]) -> Result<()> {
        for (i, (v, e)) in max_velocity_rad_per_s
            .iter()
            .zip(self.chain.moving_joints())
            .enumerate()
        {
            let urdf = e.limit.map_or(f64::INFINITY, |l| l.velocity);
            if !(*v > 0.0 && *v <= urdf) {
                return Err(KinematicsError::invalid(
                    "ArmModel::set_velocity_limits",
                    format!("max_velocity_rad_per_s[{i}] ({})", e.joint_name),
                    format!("{v} must be in (0, {urdf}] (the URDF limit)"),
                ));
            }
        }
        self.limits.max_velocity_rad_per_s = max_velocity_rad_per_s.to_vec();
        Ok(())
    }

    /// Joint weights of the nearest-branch distance (default all 1).
    pub fn ik_weights(&self) -> [f64; 6] {
        self.ik_weights
    }

    /// Sets the nearest-branch weights (finite, ≥ 0, not all 0).
    pub fn set_ik_weights(&mut self, weights: [f64; 6]) -> Result<()> {
        if weights.iter().any(|w| !w.is_finite() || *w < 0.0) || weights.iter().all(|w| *w == 0.0) {
            return Err(KinematicsError::invalid(
                "ArmModel::set_ik_weights",
                "weights",
                "must be finite, ≥ 0 and not all 0",
            ));
        }
        self.ik_weights = weights;
        Ok(())
    }

    /// `flange_from_tcp` of the mounted tool.
    pub fn flange_from_tcp(&self) -> Pose {
        self.flange_from_tcp
    }

    /// Replaces the tool transform (e.g. a bent electrode).
    pub fn set_flange_from_tcp(&mut self, flange_from_tcp: Pose) {
        self.flange_from_tcp = flange_from_tcp;
    }

    /// The URDF chain (base link → flange).
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// The closed-form IK (DH parameters read from the URDF).
    pub fn ur_ik(&self) -> &UrIk {
        &self.ik
    }

    /// DH parameters read from the URDF.
    pub fn dh(&self) -> UrDh {
        self.ik.dh
    }

    /// Joint names, in order.
    pub fn joint_names(&self) -> &[String] {
        &self.limits.names
    }
}

impl ForwardKinematics for ArmModel {
    fn dof(&self) -> usize {
        6
    }

    /// `base_from_tcp`; missing joint values are taken as 0 and extra ones ignored.
    fn base_from_tcp(&self, q_rad: &[f64]) -> Pose {
        let mut q = [0.0; 6];
        for (dst, src) in q.iter_mut().zip(q_rad) {
            *dst = *src;
        }
        self.fk(&q)
    }
}

/// The first six joint values of a state as the arrays the arm model takes (0 where the slice
/// is shorter).
pub fn q6(q: &[f64]) -> [f64; 6] {
    std::array::from_fn(|i| q.get(i).copied().unwrap_or(0.0))
}
