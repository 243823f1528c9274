//! The workspace rule: the tool point stays inside a world-frame box, and optionally below a
//! tool speed; [`check_tool_speed`] is shared with the cut-speed rule.

use super::{Guarded, TrajectoryCheck};
use crate::traits::Arm;
use crate::{HalError, Result};
use carina_core::{ForwardKinematics, Pose, Trajectory};
use nalgebra::Point3;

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
pub type WorkspaceGuard<A, K> = Guarded<A, WorkspaceCheck<K>>;

/// The rule of [`WorkspaceGuard`].
pub struct WorkspaceCheck<K> {
    kinematics: K,
    world_from_base: Pose,
    workspace: WorkspaceBox,
    max_tool_speed_m_per_s: Option<f64>,
    max_joint_step_rad: f64,
}

impl<A: Arm, K: ForwardKinematics> WorkspaceGuard<A, K> {
    /// Guards `inner`; `kinematics` maps joints to `base_from_tcp`.
    pub fn new(inner: A, kinematics: K, world_from_base: Pose, workspace: WorkspaceBox) -> Self {
        Self::from_parts(
            inner,
            WorkspaceCheck {
                kinematics,
                world_from_base,
                workspace,
                max_tool_speed_m_per_s: None,
                max_joint_step_rad: 0.01,
            },
        )
    }

    /// Adds a tool speed cap (m/s), e.g. the procedure's cut speed.
    pub fn with_max_tool_speed(mut self, max_tool_speed_m_per_s: f64) -> Self {
        self.rule.max_tool_speed_m_per_s = Some(max_tool_speed_m_per_s);
        self
    }
}

impl<K: ForwardKinematics> WorkspaceCheck<K> {
    fn tool_in_world(&self, q: &[f64]) -> Point3<f64> {
        let pose = self.world_from_base * self.kinematics.base_from_tcp(q);
        Point3::from(pose.translation.vector)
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

impl<K: ForwardKinematics> TrajectoryCheck for WorkspaceCheck<K> {
    fn check(&self, trajectory: &Trajectory) -> Result<()> {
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
