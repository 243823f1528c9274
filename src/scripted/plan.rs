//! Cut-path planning for the scripted resection (ground-truth surface).

use anyhow::{Context, Result, bail};
use carina_core::Pose;
use carina_core::scene::Scene;
use carina_hal::sequence::CutPlan;
use carina_kinematics::{Arm, CartesianLineSpec, joint_trajectory};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Height of the approach point above the path start/end (m).
const APPROACH_HEIGHT_M: f64 = 0.02;
/// Tool speed while approaching and leaving the tissue (m/s).
const APPROACH_SPEED_M_PER_S: f64 = 0.01;
/// Spacing of the path polyline along the airway cross-section (m).
const PATH_STEP_M: f64 = 0.001;
/// Distance of the first cut from the tumor's gripper-side end: the jaws hold the tumor there
/// (grip point 1 mm outside, jaws 6 mm thick) and the kerf is ~1 mm in radius (m).
const JAW_CLEARANCE_M: f64 = 0.004;
/// Margin of the cut beyond the tumor's side (m).
const SIDE_MARGIN_M: f64 = 0.002;
/// Fraction of the joint velocity limits used for transit moves (keeps the tool well under the
/// backend's tool-speed cap).
const TRANSIT_VELOCITY_SCALE: f64 = 0.25;
/// Joint continuity tolerance when chaining trajectories (rad).
const CHAIN_TOL_RAD: f64 = 1e-6;

/// A cut path in the trachea frame (tip positions) with its orientation.
#[derive(Debug, Clone)]
pub struct PlannedPath {
    /// Position along the airway (m).
    pub x_m: f64,
    /// Tip positions, left to right (trachea frame, m).
    pub points_in_trachea: Vec<Point3<f64>>,
}

/// Where the cuts go: `cuts` paths across the airway, evenly spaced along the tumor from next to
/// the gripper's jaws (+x) to the far side, each following `surface_z + offset`.
pub fn plan_paths(
    scene: &Scene,
    surface_z: &dyn Fn(f64, f64) -> Option<f64>,
) -> Result<Vec<PlannedPath>> {
    let t = &scene.tissue;
    let n = scene.planner.cuts as usize;
    let d = t.tumor.diameter_m;
    let half_width = (0.5 * d * (1.0 - t.tumor.eccentricity.powi(2)).sqrt() + SIDE_MARGIN_M)
        .min(0.85 * t.trachea.inner_radius_m);
    let steps = ((2.0 * half_width) / PATH_STEP_M).ceil() as usize;
    let mut paths = Vec::with_capacity(n);
    // From next to the gripper's jaws (they hold the tumor's +x end) to the far edge.
    let x_max = 0.5 * d - JAW_CLEARANCE_M;
    let x_min = -0.5 * d + 0.5 * d / n as f64;
    for i in 0..n {
        let x_m = if n == 1 {
            x_max
        } else {
            x_max - (x_max - x_min) * i as f64 / (n - 1) as f64
        };
        let mut points = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let y = -half_width + 2.0 * half_width * k as f64 / steps as f64;
            let z = surface_z(x_m, y)
                .with_context(|| format!("no trachea surface under ({x_m:.4}, {y:.4}) m"))?;
            points.push(Point3::new(x_m, y, z + scene.planner.offset_m));
        }
        paths.push(PlannedPath {
            x_m,
            points_in_trachea: points,
        });
    }
    Ok(paths)
}

/// Tool orientation in the trachea frame: electrode (+z of tcp, pointing out of the tip) down
/// into the tissue, pitched by `pitch_rad` along the airway so the handle leans away from the
/// gripper (toward −x) and clears it; tcp +x runs across the airway (+y).
pub fn trachea_from_tool_rotation(pitch_rad: f64) -> UnitQuaternion<f64> {
    let z = Vector3::new(pitch_rad.sin(), 0.0, -pitch_rad.cos());
    let x = Vector3::y();
    let y = z.cross(&x);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

/// Everything the motion planner needs about the cell, as the workflow believes it.
pub struct CellModel<'a> {
    /// UR10e kinematics with the cautery tool (tcp = electrode tip).
    pub arm: &'a Arm,
    /// Estimated `world_from_ur10e_base`.
    pub world_from_base: Pose,
    /// `world_from_trachea` (the tissue pose).
    pub world_from_trachea: Pose,
    /// The UR10e home joints.
    pub home_q_rad: [f64; 6],
}

impl CellModel<'_> {
    fn base_from_tcp(&self, p_in_trachea: &Point3<f64>, rot: &UnitQuaternion<f64>) -> Pose {
        let trachea_from_tcp = Isometry3::from_parts(Translation3::from(p_in_trachea.coords), *rot);
        self.world_from_base.inverse() * self.world_from_trachea * trachea_from_tcp
    }
}

fn last_q(t: &carina_core::Trajectory) -> Result<[f64; 6]> {
    let p = t.points.last().context("empty trajectory")?;
    p.positions_rad
        .as_slice()
        .try_into()
        .context("trajectory is not 6-dof")
}

/// Turns a path into the reach-in / cut (left→right, then retrace right→left) / retract
/// trajectories of one cycle.
pub fn plan_cycle(
    cell: &CellModel<'_>,
    path: &PlannedPath,
    pitch_rad: f64,
    speed_m_per_s: f64,
    power_w: f64,
) -> Result<CutPlan> {
    let rot = trachea_from_tool_rotation(pitch_rad);
    let Some(first) = path.points_in_trachea.first() else {
        bail!("cut path at x = {:.4} m is empty", path.x_m);
    };
    let up = Vector3::new(0.0, 0.0, APPROACH_HEIGHT_M);
    let above_start = cell.base_from_tcp(&(first + up), &rot);
    let start = cell.base_from_tcp(first, &rot);
    let mut limits = cell.arm.limits().clone();
    for v in &mut limits.max_velocity_rad_per_s {
        *v *= TRANSIT_VELOCITY_SCALE;
    }
    let limits = &limits;

    let q_above = cell
        .arm
        .ik_nearest(&above_start, &cell.home_q_rad)
        .context("approach point unreachable")?;
    let mut reach_in =
        joint_trajectory(&[cell.home_q_rad.to_vec(), q_above.to_vec()], limits, 0.008)?;
    let approach = CartesianLineSpec {
        speed_m_per_s: APPROACH_SPEED_M_PER_S,
        ..CartesianLineSpec::default()
    };
    reach_in.append(
        &cell
            .arm
            .cartesian_line(&above_start, &start, &q_above, &approach)?,
        CHAIN_TOL_RAD,
    )?;

    let cut_spec = CartesianLineSpec {
        speed_m_per_s,
        ..CartesianLineSpec::default()
    };
    let mut cut = carina_core::Trajectory::default();
    let mut q = last_q(&reach_in)?;
    let forward = path.points_in_trachea.windows(2);
    let backward = path.points_in_trachea.windows(2).rev();
    for w in forward
        .map(|w| (w[0], w[1]))
        .chain(backward.map(|w| (w[1], w[0])))
    {
        let seg = cell
            .arm
            .cartesian_line(
                &cell.base_from_tcp(&w.0, &rot),
                &cell.base_from_tcp(&w.1, &rot),
                &q,
                &cut_spec,
            )
            .with_context(|| format!("cut at x = {:.1} mm not executable", path.x_m * 1e3))?;
        cut.append(&seg, CHAIN_TOL_RAD)?;
        q = last_q(&cut)?;
    }

    // The retrace ends where the cut began: leave straight up, then go home.
    let mut retract = cell
        .arm
        .cartesian_line(&start, &above_start, &q, &approach)?;
    let q_up = last_q(&retract)?;
    retract.append(
        &joint_trajectory(&[q_up.to_vec(), cell.home_q_rad.to_vec()], limits, 0.008)?,
        CHAIN_TOL_RAD,
    )?;
    Ok(CutPlan {
        reach_in,
        cut,
        retract,
        power_w,
    })
}
