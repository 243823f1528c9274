//! Transit motions checked against the cell's standing geometry: the UR10e's links and its tool,
//! along a joint trajectory, against the UR5 and its camera where they stand (the workflow
//! never moves the camera arm during a cycle), before the motion runs.
//!
//! Link shapes are the URDF `<collision>` primitives and mesh hulls ([`crate::urdf_solids`]), posed by the
//! arm's own chain; the check samples the trajectory so that no joint moves more than
//! [`CHECK_STEP_RAD`] between checked samples, and asks for [`TRANSIT_CLEARANCE_M`] of
//! separation, more than the arm sweeps between two checks at its reach.

use crate::collision::{MeshLookup, Solid, UNIT_M, link_solids, to_parry};
use crate::{PlannerError, Result};
use carina_core::{Pose, Trajectory};
use carina_kinematics::{ArmModel, read_robot};
use parry3d::math::Pose as PPose;
use std::path::Path;

/// Largest joint change between two checked samples (rad): 5 mm of travel at 1 m of reach.
pub const CHECK_STEP_RAD: f64 = 0.005;
/// Separation a transit keeps from the standing geometry (m).
pub const TRANSIT_CLEARANCE_M: f64 = 0.01;

/// The moving arm's collision solids: per link of its chain (link frame), and the tool's
/// (tcp frame).
#[derive(Debug, Clone)]
pub struct ArmSolids {
    /// Index into the chain's link poses, and that link's solids.
    links: Vec<(usize, Vec<Solid>)>,
    tool: Vec<Solid>,
}

impl ArmSolids {
    /// The solids of the links of `arm`'s chain from the arm URDF at `path` (its meshes
    /// found through `meshes`), and the tool's solids posed from the tcp
    /// ([`crate::tool_solids`]).
    pub fn load(
        path: &Path,
        arm: &ArmModel,
        tool_from_tcp: &[Solid],
        meshes: &MeshLookup,
    ) -> Result<Self> {
        let robot = read_robot(path)?;
        let loaded = meshes.load(&robot, path)?;
        let names = arm.chain().link_names();
        let mut links = Vec::new();
        for (index, name) in names.iter().enumerate() {
            if let Some(link) = robot.links.iter().find(|l| l.name == *name) {
                let solids = link_solids(link, path, &loaded)?;
                if !solids.is_empty() {
                    links.push((index, solids));
                }
            }
        }
        Ok(Self {
            links,
            tool: tool_from_tcp.to_vec(),
        })
    }

    /// Every solid's `base_from_solid` at joints `q`.
    fn posed_poses(&self, arm: &ArmModel, q: &[f64; 6]) -> Result<Vec<(Pose, &Solid)>> {
        let poses = arm.chain().link_poses(q)?;
        let mut out = Vec::new();
        for (i, solids) in &self.links {
            for s in solids {
                out.push((poses[*i] * s.pose, s));
            }
        }
        let base_from_tcp: Pose = arm.fk(q);
        for s in &self.tool {
            out.push((base_from_tcp * s.pose, s));
        }
        Ok(out)
    }

    /// Every solid as a parry pose in the base frame at joints `q`.
    fn posed(&self, arm: &ArmModel, q: &[f64; 6]) -> Result<Vec<(PPose, &Solid)>> {
        Ok(self
            .posed_poses(arm, q)?
            .into_iter()
            .map(|(p, s)| (to_parry(&p), s))
            .collect())
    }
}

/// Where a transit would touch the standing geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmCollision {
    /// The arm's solid.
    pub link: String,
    /// The obstacle's.
    pub obstacle: String,
    /// Time into the trajectory (s).
    pub time_s: f64,
    /// Their separation (m; 0 when they overlap).
    pub distance_m: f64,
}

/// The first sample of `traj` at which a solid of the arm comes within `margin_m` of an
/// obstacle posed in the arm's base frame (samples chosen as the module docs say; the last is
/// always checked).
pub fn first_arm_collision(
    solids: &ArmSolids,
    arm: &ArmModel,
    traj: &Trajectory,
    obstacles_in_base: &[Solid],
    margin_m: f64,
) -> Result<Option<ArmCollision>> {
    if obstacles_in_base.is_empty() {
        return Ok(None);
    }
    let obstacles: Vec<(PPose, &Solid)> = obstacles_in_base
        .iter()
        .map(|o| (to_parry(&o.pose), o))
        .collect();
    let mut checked: Option<&[f64]> = None;
    for (n, p) in traj.points.iter().enumerate() {
        let last = n + 1 == traj.points.len();
        let moved = checked.is_none_or(|c| {
            c.iter()
                .zip(&p.positions_rad)
                .any(|(a, b)| (a - b).abs() >= CHECK_STEP_RAD)
        });
        if !(moved || last) {
            continue;
        }
        checked = Some(&p.positions_rad);
        let q: [f64; 6] = p.positions_rad.as_slice().try_into().map_err(|_| {
            PlannerError::invalid("first_arm_collision", "trajectory", "is not 6-dof")
        })?;
        for (pa, a) in solids.posed(arm, &q)? {
            for (po, o) in &obstacles {
                // An unsupported pair counts as touching: a check that cannot tell says no.
                let d = parry3d::query::distance(&pa, a.shape.as_ref(), po, o.shape.as_ref())
                    .map_or(0.0, |d| f64::from(d.distance) * UNIT_M);
                if d < margin_m {
                    return Ok(Some(ArmCollision {
                        link: a.name.clone(),
                        obstacle: o.name.clone(),
                        time_s: p.time_from_start_s,
                        distance_m: d,
                    }));
                }
            }
        }
    }
    Ok(None)
}

/// The solids of an arm standing still at joints `q`, with what its flange carries (the URDF
/// at `mount_urdf`, root link `flange`), as `frame_from_solid` for `frame_from_base`; each name
/// is prefixed by `label` (e.g. `ur5`). The arm's meshes are found through `meshes`.
pub fn standing_arm_solids(
    label: &str,
    arm: &ArmModel,
    arm_urdf: &Path,
    meshes: &MeshLookup,
    mount_urdf: Option<&Path>,
    q: &[f64; 6],
    frame_from_base: &Pose,
) -> Result<Vec<Solid>> {
    let tcp_from_flange = arm.flange_from_tcp().inverse();
    let mut mount = match mount_urdf {
        Some(p) => crate::urdf_solids(p, "flange", &[])?,
        None => Vec::new(),
    };
    for s in &mut mount {
        s.pose = tcp_from_flange * s.pose;
    }
    let solids = ArmSolids::load(arm_urdf, arm, &mount, meshes)?;
    Ok(solids
        .posed_poses(arm, q)?
        .into_iter()
        .map(|(base_from_solid, s)| Solid {
            name: format!("{label} {}", s.name),
            pose: frame_from_base * base_from_solid,
            shape: s.shape.clone(),
        })
        .collect())
}
