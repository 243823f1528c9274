//! One cycle's motions: reach in, cut along the cycle's passes, retract home.

use crate::tool::trachea_from_tool_rotation;
use crate::{PlannedPath, PlannerError, Result};
use carina_core::{Pose, Trajectory};
use carina_kinematics::{ArmModel, CartesianLineSpec, KinematicsError, joint_trajectory};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// Distance of the approach point from the path's start (and of the leave point from its end)
/// back along the electrode axis (m): the electrode slides in and out along itself, so the
/// tip is its foremost point all the way in and the tool never sweeps over the gripper side;
/// 50 mm puts the approach point above the gripper's carriage.
pub const APPROACH_DISTANCE_M: f64 = 0.05;
/// Tool speed while approaching and leaving the tissue (m/s).
pub const APPROACH_SPEED_M_PER_S: f64 = 0.01;
/// Fraction of the joint velocity limits used for transit moves (keeps the tool well under the
/// backend's tool-speed cap).
pub const TRANSIT_VELOCITY_SCALE: f64 = 0.25;
/// Sample period of the joint-space transit moves (s).
const TRANSIT_DT_S: f64 = 0.008;
/// Joint continuity tolerance when chaining trajectories (rad).
const CHAIN_TOL_RAD: f64 = 1e-6;

/// Everything the motion planner needs about the cell, as the workflow believes it.
#[derive(Debug, Clone, Copy)]
pub struct CellModel<'a> {
    /// UR10e kinematics with the cautery tool (tcp = electrode tip).
    pub arm: &'a ArmModel,
    /// Estimated `world_from_ur10e_base`.
    pub world_from_base: Pose,
    /// `world_from_trachea` (the tissue pose).
    pub world_from_trachea: Pose,
    /// The UR10e home joints.
    pub home_q_rad: [f64; 6],
    /// The tool's collision solids, posed from the tip ([`crate::tool_solids`]).
    pub tool_solids: &'a [crate::Solid],
    /// The cell geometry a cut must clear (the gripper's jaws and carriage), in the trachea
    /// frame ([`crate::urdf_solids`]); empty when the cell does not know it.
    pub obstacles_in_trachea: &'a [crate::Solid],
    /// The UR10e's own solids for checking its transits ([`crate::ArmSolids`]); `None` leaves
    /// transits unchecked.
    pub arm_solids: Option<&'a crate::ArmSolids>,
    /// What stands in the cell while the UR10e moves (the UR5 and its camera), in the UR10e's
    /// base frame as the workflow believes it; empty when the cell does not know it.
    pub standing_in_base: &'a [crate::Solid],
    /// The electrode as the camera sees it, for the tool check ([`crate::ToolModel`]);
    /// `None`: the cell cannot check its tool.
    pub tool_model: Option<&'a crate::ToolModel>,
    /// What the tool check measured, `world_seen_from_world_believed`: where the camera
    /// places a tip the cell believes is at a point. Every tip is commanded at the inverse of
    /// this applied to the plan, so that the tip the camera would see lands on the plan (the
    /// plan is made in what the camera sees). Identity until a check corrects it.
    pub seen_from_believed: Pose,
}

impl CellModel<'_> {
    /// `ur10e_base_from_tcp` to command for the tip at `p_in_trachea` with orientation `rot`
    /// (trachea frame), less the tip correction.
    pub fn base_from_tcp(&self, p_in_trachea: &Point3<f64>, rot: &UnitQuaternion<f64>) -> Pose {
        let trachea_from_tcp = Isometry3::from_parts(Translation3::from(p_in_trachea.coords), *rot);
        self.world_from_base.inverse()
            * self.seen_from_believed.inverse()
            * self.world_from_trachea
            * trachea_from_tcp
    }

    /// [`Self::seen_from_believed`] in the trachea frame.
    pub fn seen_from_believed_in_trachea(&self) -> Pose {
        self.world_from_trachea.inverse() * self.seen_from_believed * self.world_from_trachea
    }
}

/// The three motions of one cycle (UR10e joint trajectories, chained: each starts where the
/// previous one ends).
#[derive(Debug, Clone, PartialEq)]
pub struct CycleTrajectories {
    /// Home → above the path start (joint space) → down to the start (Cartesian).
    pub reach_in: Trajectory,
    /// Along the path's tips in order (Cartesian, cutting speed).
    pub cut: Trajectory,
    /// Straight up from the start (Cartesian) → home (joint space).
    pub retract: Trajectory,
}

fn last_q(t: &Trajectory, stage: &str) -> Result<[f64; 6]> {
    let bad = |m: &str| PlannerError::invalid("plan_cycle", stage, m);
    let p = t.points.last().ok_or_else(|| bad("empty trajectory"))?;
    p.positions_rad
        .as_slice()
        .try_into()
        .map_err(|_| bad("trajectory is not 6-dof"))
}

/// Turns a path into the reach-in / cut (along its tips in order) / retract trajectories of
/// one cycle, the tool pitched by `pitch_rad` ([`trachea_from_tool_rotation`])
/// and cutting at `speed_m_per_s`. Transit moves run at [`TRANSIT_VELOCITY_SCALE`] of the
/// joint velocity limits; approach and leave at [`APPROACH_SPEED_M_PER_S`] along
/// [`APPROACH_DISTANCE_M`] back along the electrode from the path's start and to its end. Every IK solution is the one nearest
/// to the previous configuration (starting from home).
pub fn plan_cycle(
    cell: &CellModel<'_>,
    path: &PlannedPath,
    pitch_rad: f64,
    speed_m_per_s: f64,
) -> Result<CycleTrajectories> {
    let rot = trachea_from_tool_rotation(pitch_rad);
    let (Some(first), true) = (
        path.points_in_trachea.first(),
        path.points_in_trachea.len() >= 2,
    ) else {
        return Err(PlannerError::invalid(
            "plan_cycle",
            "path",
            format!(
                "cut path {} at x = {:.4} m needs at least two points",
                path.index, path.x_m
            ),
        ));
    };
    let up = rot * Vector3::new(0.0, 0.0, -APPROACH_DISTANCE_M);
    let above_start = cell.base_from_tcp(&(first + up), &rot);
    let start = cell.base_from_tcp(first, &rot);
    let mut limits = cell.arm.limits().clone();
    for v in &mut limits.max_velocity_rad_per_s {
        *v *= TRANSIT_VELOCITY_SCALE;
    }
    let limits = &limits;
    let ctx = |stage: &str| {
        let stage = format!(
            "{stage} (cut {} at x = {:.1} mm)",
            path.index,
            path.x_m * 1e3
        );
        move |e: KinematicsError| PlannerError::motion(stage, e)
    };

    let q_above = cell
        .arm
        .ik_nearest(&above_start, &cell.home_q_rad)
        .map_err(ctx("approach point unreachable"))?;
    let mut reach_in = transit(
        cell,
        path.index,
        "reach-in",
        &cell.home_q_rad,
        &q_above,
        limits,
    )?;
    let approach = CartesianLineSpec {
        speed_m_per_s: APPROACH_SPEED_M_PER_S,
        ..CartesianLineSpec::default()
    };
    let descent = cell
        .arm
        .cartesian_line(&above_start, &start, &q_above, &approach)
        .map_err(ctx("descent to the path start"))?;
    reach_in.append(&descent, CHAIN_TOL_RAD)?;

    let cut_spec = CartesianLineSpec {
        speed_m_per_s,
        ..CartesianLineSpec::default()
    };
    let mut cut = Trajectory::default();
    let mut q = last_q(&reach_in, "reach_in")?;
    for (a, b) in path.points_in_trachea.windows(2).map(|w| (w[0], w[1])) {
        let seg = cell
            .arm
            .cartesian_line(
                &cell.base_from_tcp(&a, &rot),
                &cell.base_from_tcp(&b, &rot),
                &q,
                &cut_spec,
            )
            .map_err(ctx("cut not executable"))?;
        cut.append(&seg, CHAIN_TOL_RAD)?;
        q = last_q(&cut, "cut")?;
    }

    // Leave back along the electrode from where the cut ended, then go home.
    let last = path.points_in_trachea[path.points_in_trachea.len() - 1];
    let end = cell.base_from_tcp(&last, &rot);
    let above_end = cell.base_from_tcp(&(last + up), &rot);
    let mut retract = cell
        .arm
        .cartesian_line(&end, &above_end, &q, &approach)
        .map_err(ctx("leaving the tissue"))?;
    let q_up = last_q(&retract, "retract")?;
    let home = transit(
        cell,
        path.index,
        "return home",
        &q_up,
        &cell.home_q_rad,
        limits,
    )?;
    retract.append(&home, CHAIN_TOL_RAD)?;
    Ok(CycleTrajectories {
        reach_in,
        cut,
        retract,
    })
}

/// Joint groups a transit may move one after another: the base pan, the shoulder and elbow,
/// the wrist.
const JOINT_GROUPS: [&[usize]; 3] = [&[0], &[1, 2], &[3, 4, 5]];

/// A joint-space transit from `from` to `to` that keeps [`crate::TRANSIT_CLEARANCE_M`] from the
/// standing cell: straight in joint space if that clears, else the first of the routes that
/// move the [`JOINT_GROUPS`] one after another (every order) that clears; refused with the
/// closest approach when none does.
pub(crate) fn transit(
    cell: &CellModel<'_>,
    index: usize,
    stage: &str,
    from: &[f64; 6],
    to: &[f64; 6],
    limits: &carina_core::JointLimits,
) -> Result<Trajectory> {
    let ctx = |e: KinematicsError| PlannerError::motion(format!("{stage} (cut {index})"), e);
    let mut routes = vec![vec![from.to_vec(), to.to_vec()]];
    for order in [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ] {
        let mut q = *from;
        let mut route = vec![q.to_vec()];
        for g in order {
            for &j in JOINT_GROUPS[g] {
                q[j] = to[j];
            }
            if route.last().is_none_or(|l| l.as_slice() != q.as_slice()) {
                route.push(q.to_vec());
            }
        }
        if !routes.contains(&route) {
            routes.push(route);
        }
    }
    let Some(solids) = cell
        .arm_solids
        .filter(|_| !cell.standing_in_base.is_empty())
    else {
        return joint_trajectory(&routes[0], limits, TRANSIT_DT_S).map_err(ctx);
    };
    let mut closest: Option<crate::ArmCollision> = None;
    for route in &routes {
        let traj = joint_trajectory(route, limits, TRANSIT_DT_S).map_err(ctx)?;
        match crate::first_arm_collision(
            solids,
            cell.arm,
            &traj,
            cell.standing_in_base,
            crate::TRANSIT_CLEARANCE_M,
        )? {
            None => return Ok(traj),
            Some(c) => {
                if closest.as_ref().is_none_or(|b| c.distance_m > b.distance_m) {
                    closest = Some(c);
                }
            }
        }
    }
    let Some(c) = closest else {
        return Err(PlannerError::invalid(
            "transit",
            stage,
            "no route was tried",
        ));
    };
    Err(PlannerError::TransitCollision {
        index,
        stage: stage.to_string(),
        link: c.link,
        obstacle: c.obstacle,
        time_s: c.time_s,
        distance_m: c.distance_m,
        margin_m: crate::TRANSIT_CLEARANCE_M,
    })
}
