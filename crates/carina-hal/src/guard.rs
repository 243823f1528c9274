//! Safety decorators: wrap an [`Arm`] and refuse, before anything reaches the backend, any
//! trajectory that leaves the joint position/velocity limits, the Cartesian workspace box, or
//! exceeds a tool speed cap. The error says which limit, which sample and which joint/axis.

use crate::traits::{Arm, MotionId, MotionStatus};
use crate::{HalError, Result};
use carina_core::{ForwardKinematics, JointLimits, JointState, Pose, Trajectory};
use nalgebra::Point3;

/// Relative slack on limits, so that a trajectory planned exactly at a limit passes.
const LIMIT_SLACK: f64 = 1e-9;

/// Refuses trajectories outside joint position or velocity limits (stated velocities and
/// velocities implied by consecutive samples).
pub struct JointLimitGuard<A> {
    inner: A,
    limits: JointLimits,
}

impl<A: Arm> JointLimitGuard<A> {
    /// Guards `inner` with its own reported limits.
    pub fn new(inner: A) -> Self {
        let limits = inner.joint_limits();
        Self { inner, limits }
    }

    /// Guards `inner` with tighter limits (e.g. a procedure's own velocity cap).
    pub fn with_limits(inner: A, limits: JointLimits) -> Self {
        Self { inner, limits }
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &A {
        &self.inner
    }

    /// Checks a trajectory against the limits without sending it.
    pub fn check(&self, trajectory: &Trajectory) -> Result<()> {
        check_joint_limits(&self.limits, trajectory)
    }
}

/// Checks every sample of `trajectory` against `limits`.
pub fn check_joint_limits(limits: &JointLimits, trajectory: &Trajectory) -> Result<()> {
    trajectory.validate(limits.dof())?;
    for (s, p) in trajectory.points.iter().enumerate() {
        for (j, &q) in p.positions_rad.iter().enumerate() {
            let (lo, hi) = (limits.lower_rad[j], limits.upper_rad[j]);
            if q < lo - LIMIT_SLACK * lo.abs().max(1.0) || q > hi + LIMIT_SLACK * hi.abs().max(1.0)
            {
                return Err(HalError::JointPositionLimit {
                    sample: s,
                    joint: limits.names[j].clone(),
                    value_rad: q,
                    lower_rad: lo,
                    upper_rad: hi,
                });
            }
            let v = p.velocities_rad_per_s[j];
            velocity_ok(limits, s, j, v)?;
        }
        if s > 0 {
            let prev = &trajectory.points[s - 1];
            let dt = p.time_from_start_s - prev.time_from_start_s;
            for j in 0..limits.dof() {
                let v = (p.positions_rad[j] - prev.positions_rad[j]) / dt;
                velocity_ok(limits, s, j, v)?;
            }
        }
    }
    Ok(())
}

fn velocity_ok(limits: &JointLimits, sample: usize, j: usize, v: f64) -> Result<()> {
    let lim = limits.max_velocity_rad_per_s[j];
    if v.abs() > lim * (1.0 + 1e-6) {
        return Err(HalError::JointVelocityLimit {
            sample,
            joint: limits.names[j].clone(),
            value_rad_per_s: v,
            limit_rad_per_s: lim,
        });
    }
    Ok(())
}

impl<A: Arm> Arm for JointLimitGuard<A> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.limits.clone()
    }
    fn joint_state(&self) -> Result<JointState> {
        self.inner.joint_state()
    }
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId> {
        self.check(trajectory)?;
        self.inner.send_trajectory(trajectory)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        self.inner.motion_status(id)
    }
    fn stop(&self) -> Result<()> {
        self.inner.stop()
    }
}

/// An axis-aligned box in the world frame the tool must stay inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceBox {
    /// Lower corner (m).
    pub min_m: [f64; 3],
    /// Upper corner (m).
    pub max_m: [f64; 3],
}

impl WorkspaceBox {
    /// The axis and bounds the point violates, if any.
    pub fn violation(&self, p: &Point3<f64>) -> Option<(char, f64, f64)> {
        (0..3)
            .find(|&i| !(p[i] >= self.min_m[i] && p[i] <= self.max_m[i]))
            .map(|i| (['x', 'y', 'z'][i], self.min_m[i], self.max_m[i]))
    }
}

/// Refuses trajectories whose tool point leaves a world-frame box or exceeds a tool speed.
/// Between samples the joint path is subdivided so no step exceeds `max_joint_step_rad`.
pub struct WorkspaceGuard<A, K> {
    inner: A,
    kinematics: K,
    world_from_base: Pose,
    workspace: WorkspaceBox,
    max_tool_speed_m_per_s: Option<f64>,
    max_joint_step_rad: f64,
}

impl<A: Arm, K: ForwardKinematics> WorkspaceGuard<A, K> {
    /// Guards `inner`; `kinematics` maps joints to `base_from_tcp`.
    pub fn new(inner: A, kinematics: K, world_from_base: Pose, workspace: WorkspaceBox) -> Self {
        Self {
            inner,
            kinematics,
            world_from_base,
            workspace,
            max_tool_speed_m_per_s: None,
            max_joint_step_rad: 0.01,
        }
    }

    /// Adds a tool speed cap (m/s), e.g. the procedure's cut speed.
    pub fn with_max_tool_speed(mut self, max_tool_speed_m_per_s: f64) -> Self {
        self.max_tool_speed_m_per_s = Some(max_tool_speed_m_per_s);
        self
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &A {
        &self.inner
    }

    fn tool_in_world(&self, q: &[f64]) -> Point3<f64> {
        let pose = self.world_from_base * self.kinematics.base_from_tcp(q);
        Point3::from(pose.translation.vector)
    }

    /// Checks a trajectory without sending it.
    pub fn check(&self, trajectory: &Trajectory) -> Result<()> {
        trajectory.validate(self.kinematics.dof())?;
        let mut prev: Option<&[f64]> = None;
        for (s, p) in trajectory.points.iter().enumerate() {
            let tool = self.tool_in_world(&p.positions_rad);
            if let Some(q0) = prev {
                let max_dq = q0
                    .iter()
                    .zip(&p.positions_rad)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let n = (max_dq / self.max_joint_step_rad).ceil().max(1.0) as usize;
                for k in 1..n {
                    let a = k as f64 / n as f64;
                    let q: Vec<f64> = q0
                        .iter()
                        .zip(&p.positions_rad)
                        .map(|(x, y)| x + a * (y - x))
                        .collect();
                    self.check_point(s, &self.tool_in_world(&q))?;
                }
            }
            self.check_point(s, &tool)?;
            prev = Some(&p.positions_rad);
        }
        match self.max_tool_speed_m_per_s {
            Some(cap) => check_tool_speed(&self.kinematics, trajectory, cap),
            None => Ok(()),
        }
    }

    fn check_point(&self, sample: usize, tool: &Point3<f64>) -> Result<()> {
        match self.workspace.violation(tool) {
            Some((axis, lower_m, upper_m)) => Err(HalError::Workspace {
                sample,
                position_m: [tool.x, tool.y, tool.z],
                axis,
                lower_m,
                upper_m,
            }),
            None => Ok(()),
        }
    }
}

impl<A: Arm, K: ForwardKinematics> Arm for WorkspaceGuard<A, K> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn joint_limits(&self) -> JointLimits {
        self.inner.joint_limits()
    }
    fn joint_state(&self) -> Result<JointState> {
        self.inner.joint_state()
    }
    fn send_trajectory(&self, trajectory: &Trajectory) -> Result<MotionId> {
        self.check(trajectory)?;
        self.inner.send_trajectory(trajectory)
    }
    fn motion_status(&self, id: MotionId) -> Result<MotionStatus> {
        self.inner.motion_status(id)
    }
    fn stop(&self) -> Result<()> {
        self.inner.stop()
    }
}

/// Refuses a trajectory whose tool point moves faster than `cap_m_per_s` between any two
/// consecutive samples (`kinematics` gives `base_from_tcp`; distances are frame-independent).
pub fn check_tool_speed(
    kinematics: &dyn ForwardKinematics,
    trajectory: &Trajectory,
    cap_m_per_s: f64,
) -> Result<()> {
    trajectory.validate(kinematics.dof())?;
    let tool = |q: &[f64]| kinematics.base_from_tcp(q).translation.vector;
    for (s, w) in trajectory.points.windows(2).enumerate() {
        let speed = (tool(&w[1].positions_rad) - tool(&w[0].positions_rad)).norm()
            / (w[1].time_from_start_s - w[0].time_from_start_s);
        if speed > cap_m_per_s * (1.0 + 1e-6) {
            return Err(HalError::ToolSpeed {
                sample: s,
                speed_m_per_s: speed,
                limit_m_per_s: cap_m_per_s,
            });
        }
    }
    Ok(())
}
