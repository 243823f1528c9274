//! The cell's robots in a recording: the two arms from their URDFs, the cautery tool and the
//! camera mount on their flanges, and the gripper on its rail, each drawn from its URDF's
//! primitive visuals and posed from joint positions.

use carina_core::{CellPose, Pose};
use carina_kinematics::{ArmModel, q6};
use carina_viz::{RecordedRobot, Recorder};
use std::path::Path;

/// The URDFs a recording draws the cell from.
#[derive(Debug, Clone, Copy)]
pub struct CellUrdfs<'a> {
    /// The UR10e.
    pub ur10e: &'a Path,
    /// The UR5.
    pub ur5: &'a Path,
    /// The cautery tool (root `flange`, tip `tcp`).
    pub tool: &'a Path,
    /// The camera mount (root `flange`), when the cell describes one.
    pub camera_mount: Option<&'a Path>,
    /// The gripper (root `gripper_base`) and `world_from_gripper_base`, when the cell
    /// describes one.
    pub gripper: Option<(&'a Path, Pose)>,
}

/// The cell's robots, ready to be drawn.
#[derive(Debug, Clone)]
pub struct CellRobots {
    ur10e: RecordedRobot,
    ur5: RecordedRobot,
    tool: RecordedRobot,
    camera_mount: Option<RecordedRobot>,
    gripper: Option<(RecordedRobot, Pose)>,
    world_from_ur10e_base: Pose,
    world_from_ur10e_root: Pose,
    world_from_ur5_base: Pose,
    world_from_ur5_root: Pose,
    /// The UR5's model, for its flange (where the camera mount sits).
    ur5_model: ArmModel,
}

impl CellRobots {
    /// Reads the robots' URDFs; the arms' bases stand where given (`world_from_base`; the
    /// arms' models give the root links and the UR5's flange).
    pub fn load(
        urdfs: CellUrdfs<'_>,
        ur10e: (&ArmModel, Pose),
        ur5: (&ArmModel, Pose),
    ) -> carina_viz::Result<Self> {
        // The URDFs are drawn from their roots (REP-103's `base_link` in UR's ROS layout),
        // which stand at `world_from_base · base_from_root`.
        let root = |a: &ArmModel| {
            a.frames().map_or_else(
                || a.chain().link_names()[0].to_owned(),
                |f| f.root_link.clone(),
            )
        };
        let tool_shapes = carina_kinematics::tool_visual_shapes(urdfs.tool).map_err(|e| {
            carina_viz::VizError::Robot {
                path: urdfs.tool.to_path_buf(),
                message: e.to_string(),
            }
        })?;
        Ok(Self {
            ur10e: RecordedRobot::from_urdf("ur10e", urdfs.ur10e, &root(ur10e.0))?,
            ur5: RecordedRobot::from_urdf("ur5", urdfs.ur5, &root(ur5.0))?,
            tool: RecordedRobot::rigid("cautery_tool", "tcp", &tool_shapes),
            camera_mount: urdfs
                .camera_mount
                .map(|p| RecordedRobot::from_urdf("camera_mount", p, "flange"))
                .transpose()?,
            gripper: urdfs
                .gripper
                .map(|(p, pose)| {
                    RecordedRobot::from_urdf("gripper", p, "gripper_base").map(|r| (r, pose))
                })
                .transpose()?,
            world_from_ur10e_base: ur10e.1,
            world_from_ur10e_root: ur10e.1 * ur10e.0.base_from_root(),
            world_from_ur5_base: ur5.1,
            world_from_ur5_root: ur5.1 * ur5.0.base_from_root(),
            ur5_model: ur5.0.clone(),
        })
    }

    fn all(&self) -> impl Iterator<Item = &RecordedRobot> {
        [&self.ur10e, &self.ur5, &self.tool]
            .into_iter()
            .chain(self.camera_mount.as_ref())
            .chain(self.gripper.as_ref().map(|(g, _)| g))
    }

    /// Logs every robot's shapes (static).
    pub fn log_geometry(&self, recorder: &Recorder) {
        for r in self.all() {
            recorder.log_recorded_robot(r);
        }
    }

    /// Logs every robot's link poses at the recorder's current time (rate-limited).
    pub fn log_pose(&self, recorder: &Recorder, pose: &CellPose) {
        let world_from_ur5_flange =
            self.world_from_ur5_base * self.ur5_model.fk_flange(&q6(&pose.ur5_q_rad));
        recorder.log_robot_pose(&self.ur10e, &self.world_from_ur10e_root, &pose.ur10e_q_rad);
        recorder.log_robot_pose(&self.ur5, &self.world_from_ur5_root, &pose.ur5_q_rad);
        recorder.log_robot_pose(&self.tool, &pose.world_from_tool_tip, &[]);
        if let Some(m) = &self.camera_mount {
            recorder.log_robot_pose(m, &world_from_ur5_flange, &[]);
        }
        if let Some((g, world_from_gripper_base)) = &self.gripper {
            recorder.log_robot_pose(g, world_from_gripper_base, &[pose.gripper_q_m]);
        }
    }
}

/// An observer drawing the robots at each workflow event from the arms' reported joint
/// states, for a backend that has no per-step samples (the real cell): the electrode as the
/// UR10e's model places it, no gripper stage.
pub struct RobotsAtEvents<'a> {
    recorder: Recorder,
    robots: CellRobots,
    ur10e: &'a dyn carina_hal::Arm,
    ur5: &'a dyn carina_hal::Arm,
    /// The UR10e with its tool: `base_from_tcp`.
    ur10e_model: ArmModel,
    clock: &'a dyn carina_hal::Clock,
}

impl<'a> RobotsAtEvents<'a> {
    /// Logs the robots' shapes now; their poses at every event from then on.
    pub fn new(
        recorder: &Recorder,
        robots: CellRobots,
        arms: (&'a dyn carina_hal::Arm, &'a dyn carina_hal::Arm),
        ur10e_model: ArmModel,
        clock: &'a dyn carina_hal::Clock,
    ) -> Self {
        robots.log_geometry(recorder);
        let r = Self {
            recorder: recorder.clone(),
            robots,
            ur10e: arms.0,
            ur5: arms.1,
            ur10e_model,
            clock,
        };
        r.log();
        r
    }

    fn log(&self) {
        let (Ok(a), Ok(b)) = (self.ur10e.joint_state(), self.ur5.joint_state()) else {
            self.recorder
                .log_warning("robots not drawn: an arm's joint state could not be read");
            return;
        };
        self.recorder.set_sim_time_s(self.clock.now().as_secs_f64());
        let pose = CellPose {
            world_from_tool_tip: self.robots.world_from_ur10e_base
                * self.ur10e_model.fk(&q6(&a.positions_rad)),
            ur10e_q_rad: a.positions_rad,
            ur5_q_rad: b.positions_rad,
            gripper_q_m: 0.0,
        };
        self.robots.log_pose(&self.recorder, &pose);
    }
}

impl carina_workflow::Observer for RobotsAtEvents<'_> {
    fn stage(&mut self, _cycle: u32, _stage: carina_workflow::Stage) {
        self.log();
    }
    fn captured(&mut self, _cycle: u32, _image: u32, _frame: &carina_core::RgbdFrame) {
        self.log();
    }
    fn cycle_done(&mut self, _record: &carina_workflow::CycleRecord) {
        self.log();
    }
}
