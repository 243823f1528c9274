//! The simulated cell: physics world, arms, gripper, tissue, cautery and injected errors.

mod build;
mod hooks;
pub mod jaws;
pub mod motion;
pub mod samples;
mod step;
pub mod world;

pub use build::{
    CAUTERY_URDF, ELECTRODE_LINK, GRIP_POINT_IN_GRIPPER_BASE, GRIPPER_JOINT, GRIPPER_URDF,
    default_gripper_base,
};
pub use hooks::{PairFilter, adjacent_links};
pub use samples::CellSample;

use crate::robot::{PhysRobot, ServoGains};
use carina_core::kerf::FootprintSpeed;
use carina_core::scene::{CauteryConfig, InjectedErrors};
use carina_core::{JointLimits, JointState, Pose};
use carina_kinematics::{ArmModel, q6};
use carina_tissue::{GripperPull, JawHold, TissueModel};
use motion::ArmMotion;
use nalgebra::{Point3, Vector3};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;
use std::collections::HashMap;

/// Which arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ArmId {
    /// The UR10e carrying the cautery.
    Ur10e,
    /// The UR5 carrying the camera.
    Ur5,
}

impl ArmId {
    /// `ur10e` / `ur5`.
    pub fn name(self) -> &'static str {
        match self {
            ArmId::Ur10e => "ur10e",
            ArmId::Ur5 => "ur5",
        }
    }

    fn index(self) -> usize {
        match self {
            ArmId::Ur10e => 0,
            ArmId::Ur5 => 1,
        }
    }
}

/// What a collider belongs to (link names are URDF names; tool links carry `tool/`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Owner {
    /// The grounding plate.
    Plate,
    /// The tissue heightfield.
    Tissue,
    /// A UR10e link or its tool.
    Ur10e(String),
    /// A UR5 link or its camera.
    Ur5(String),
    /// A gripper link.
    Gripper(String),
}

impl Owner {
    fn describe(&self) -> String {
        match self {
            Owner::Plate => "the grounding plate".into(),
            Owner::Tissue => "the tissue".into(),
            Owner::Ur10e(l) => format!("ur10e link `{l}`"),
            Owner::Ur5(l) => format!("ur5 link `{l}`"),
            Owner::Gripper(l) => format!("gripper link `{l}`"),
        }
    }

    fn arm(&self) -> Option<ArmId> {
        match self {
            Owner::Ur10e(_) => Some(ArmId::Ur10e),
            Owner::Ur5(_) => Some(ArmId::Ur5),
            _ => None,
        }
    }
}

/// Options of the simulator that are not part of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Joint servo gains (the `dynamic` joint model only: kinematic joints take their
    /// set-points).
    pub gains: ServoGains,
    /// Lateral drag of tissue on the electrode per metre of electrode inside tissue (N/m);
    /// with `errors.tool_compliance_m_per_n` it bends the tip.
    pub cut_drag_n_per_m: f64,
    /// Minimum sim time (s) between two refreshes of the tissue collider after cuts.
    pub tissue_refresh_s: f64,
    /// Maximum cautery power accepted (W).
    pub max_power_w: f64,
    /// Tolerance (rad) between a trajectory's first sample and the arm's actual joints.
    pub start_tolerance_rad: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            gains: ServoGains::default(),
            cut_drag_n_per_m: 100.0,
            tissue_refresh_s: 0.25,
            max_power_w: 300.0,
            start_tolerance_rad: 1e-3,
        }
    }
}

/// Something the simulation reports (in time order).
#[derive(Debug, Clone, PartialEq)]
pub enum SimEvent {
    /// An arm faulted and was stopped (collision, limit, failed settle).
    Fault {
        /// Sim time (s).
        time_s: f64,
        /// The arm.
        arm: ArmId,
        /// Why.
        reason: String,
    },
    /// The actual electrode tip entered trachea wall tissue.
    TipInTracheaWall {
        /// Sim time (s).
        time_s: f64,
        /// Tip position (world, m).
        tip_in_world_m: [f64; 3],
    },
}

/// The calibrated transforms of the cell: the truth lives in the sim, the workflow gets the
/// estimate (true ⊕ injected error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// `world_from_ur10e_base` (the world is registered to the UR10e: exact).
    pub world_from_ur10e_base: Pose,
    /// `world_from_ur5_base`.
    pub world_from_ur5_base: Pose,
    /// Hand-eye: `ur5_flange_from_camera` (optical frame).
    pub ur5_flange_from_camera: Pose,
}

struct SimArmState {
    id: ArmId,
    kin: ArmModel,
    limits: JointLimits,
    world_from_base: Pose,
    phys: PhysRobot,
    motion: ArmMotion,
    /// Actual joint positions after the last step.
    q: Vec<f64>,
    /// Actual joint velocities after the last step.
    qd: Vec<f64>,
}

/// The simulated cell. Time advances only by [`SimCell::step`].
pub struct SimCell {
    world: PhysicsWorld,
    filter: PairFilter,
    owners: HashMap<ColliderHandle, Owner>,
    dt_s: f64,
    /// How the joints follow their set-points (`scene.sim.joints`).
    joint_model: carina_core::scene::JointModel,
    step: u64,
    arms: Vec<SimArmState>,
    gripper: PhysRobot,
    gripper_travel_m: f64,
    gripper_q_m: f64,
    world_from_gripper_base: Pose,
    /// The box between the jaws in the gripper's base frame at stage 0: centre, half extents.
    jaw_hold_in_gripper_base: (Point3<f64>, Vector3<f64>),
    /// The cautery tool's visual primitives, `tcp_from_shape` (cautery_tool.urdf).
    tool_shapes: Vec<carina_kinematics::LinkShape>,
    tissue: TissueModel,
    plate_top_z_m: f64,
    scene: carina_core::scene::Scene,
    captures: u64,
    tissue_handle: ColliderHandle,
    tissue_dirty_since: Option<u64>,
    cautery_cfg: CauteryConfig,
    power_w: f64,
    errors: InjectedErrors,
    options: SimOptions,
    rng: ChaCha8Rng,
    events: Vec<SimEvent>,
    last_tip_world: Option<Point3<f64>>,
    last_energized_tip_in_trachea: Option<Point3<f64>>,
    /// How long the energized tip has been slower than the kerf model's clamp (s).
    slow_energized_s: f64,
    /// The energized tip's speed over its electrode's footprint, for the kerf model.
    footprint: FootprintSpeed,
    tip_track: Option<Vec<(f64, Point3<f64>)>>,
    /// Configuration samples for a recording ([`SimCell::record_samples`]).
    samples: Option<samples::SampleTrack>,
    lateral_load_n: f64,
    /// Warnings of the build (links left collision-free), as printed on stderr.
    load_warnings: Vec<String>,
}

impl SimCell {
    /// The warnings printed on stderr while the cell was built: each link of an arm's URDF
    /// left collision-free because its mesh could not be loaded and the scene lists it in
    /// `collision_free_links` (naming the URDF, the link and the mesh file).
    pub fn load_warnings(&self) -> &[String] {
        &self.load_warnings
    }

    /// Physics step (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Sim time (s) = steps × dt.
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.dt_s
    }

    fn arm(&self, id: ArmId) -> &SimArmState {
        &self.arms[id.index()]
    }

    fn arm_mut(&mut self, id: ArmId) -> &mut SimArmState {
        &mut self.arms[id.index()]
    }

    /// Actual (true) joint positions (rad).
    pub fn actual_q(&self, id: ArmId) -> &[f64] {
        &self.arm(id).q
    }

    /// Actual joint velocities (rad/s).
    pub fn actual_qd(&self, id: ArmId) -> &[f64] {
        &self.arm(id).qd
    }

    /// The joint limits of an arm (URDF).
    pub fn joint_limits(&self, id: ArmId) -> &JointLimits {
        &self.arm(id).limits
    }

    /// The kinematic model of an arm (with its tool / camera mount as tcp).
    pub fn kinematics(&self, id: ArmId) -> &ArmModel {
        &self.arm(id).kin
    }

    /// `world_from_base` of an arm (true).
    pub fn world_from_base(&self, id: ArmId) -> Pose {
        self.arm(id).world_from_base
    }

    /// Joint state as the encoders report it (actual + seeded noise when injected).
    pub fn measured_state(&mut self, id: ArmId) -> JointState {
        let sigma = self.errors.encoder_noise_rad;
        let t = self.time_s();
        let arm = &self.arms[id.index()];
        let mut q = arm.q.clone();
        let qd = arm.qd.clone();
        if sigma > 0.0
            && let Ok(normal) = rand_distr::Normal::new(0.0, sigma)
        {
            use rand::Rng;
            for v in &mut q {
                *v += self.rng.sample(normal);
            }
        }
        JointState {
            positions_rad: q,
            velocities_rad_per_s: qd,
            timestamp_s: t,
        }
    }

    /// The active fault of an arm.
    pub fn fault(&self, id: ArmId) -> Option<&str> {
        self.arm(id).motion.fault.as_deref()
    }

    /// Clears an arm's fault (as "unlock protective stop"); the arm keeps holding still.
    pub fn clear_fault(&mut self, id: ArmId) {
        self.arm_mut(id).motion.fault = None;
    }

    /// Events so far.
    pub fn events(&self) -> &[SimEvent] {
        &self.events
    }

    /// The tissue model.
    pub fn tissue(&self) -> &TissueModel {
        &self.tissue
    }

    /// Mutable tissue model (e.g. to begin a new cut record).
    pub fn tissue_mut(&mut self) -> &mut TissueModel {
        &mut self.tissue
    }

    /// The physics world (read-only).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Cautery power currently commanded (W).
    pub fn power_w(&self) -> f64 {
        self.power_w
    }

    /// Commanded cautery parameters.
    pub fn cautery_config(&self) -> &CauteryConfig {
        &self.cautery_cfg
    }

    /// Options in use.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// Records the actual tip position (world) after every step from now on.
    pub fn record_tip_track(&mut self, on: bool) {
        self.tip_track = on.then(Vec::new);
    }

    /// The recorded `(time_s, tip_in_world)` samples.
    pub fn tip_track(&self) -> &[(f64, Point3<f64>)] {
        self.tip_track.as_deref().unwrap_or(&[])
    }

    /// The lateral load on the electrode at the last step (N).
    pub fn lateral_load_n(&self) -> f64 {
        self.lateral_load_n
    }

    /// The true calibration.
    pub fn true_calibration(&self) -> Calibration {
        let ur5 = self.arm(ArmId::Ur5);
        Calibration {
            world_from_ur10e_base: self.arm(ArmId::Ur10e).world_from_base,
            world_from_ur5_base: ur5.world_from_base,
            ur5_flange_from_camera: ur5.kin.flange_from_tcp(),
        }
    }

    /// The calibration the workflow sees. Each injected error `E = PoseError::to_pose()` is
    /// read as `true_frame_from_estimated_frame`: estimated UR5 base = true base · E_reg
    /// (`errors.ur5_from_ur10e`), estimated hand-eye = true hand-eye · E_he
    /// (`errors.hand_eye`). A point the camera sees at `p_cam` is then placed by the workflow
    /// at `world_from_ur5_est · ur5_from_flange · flange_from_cam_est · p_cam`, i.e. off by
    /// the error translation expressed in the UR5 base (registration) or camera (hand-eye)
    /// frame.
    pub fn estimated_calibration(&self) -> Calibration {
        let t = self.true_calibration();
        Calibration {
            world_from_ur10e_base: t.world_from_ur10e_base,
            world_from_ur5_base: t.world_from_ur5_base * self.errors.ur5_from_ur10e.to_pose(),
            ur5_flange_from_camera: t.ur5_flange_from_camera * self.errors.hand_eye.to_pose(),
        }
    }

    /// True `world_from_camera` (optical frame) from the UR5's actual joints.
    pub fn actual_world_from_camera(&self) -> Pose {
        let ur5 = self.arm(ArmId::Ur5);
        let q = q6(&ur5.q);
        ur5.world_from_base * ur5.kin.fk(&q)
    }

    /// `world_from_camera` as the workflow would compute it: estimated calibration and the
    /// UR5's measured joints.
    pub fn estimated_world_from_camera(&mut self) -> Pose {
        let q = q6(&self.measured_state(ArmId::Ur5).positions_rad);
        let c = self.estimated_calibration();
        let ur5 = self.arm(ArmId::Ur5);
        c.world_from_ur5_base * ur5.kin.fk_flange(&q) * c.ur5_flange_from_camera
    }

    /// Height of the grounding plate's top face (world z, m).
    pub fn plate_top_z_m(&self) -> f64 {
        self.plate_top_z_m
    }

    /// The scene the cell was built from.
    pub fn scene(&self) -> &carina_core::scene::Scene {
        &self.scene
    }

    /// Counts a camera capture and returns its index (seeds the capture noise).
    pub fn next_capture_index(&mut self) -> u64 {
        self.captures += 1;
        self.captures - 1
    }

    /// The gripper stage position (m from the gripping position).
    pub fn gripper_retraction_m(&self) -> f64 {
        self.gripper_q_m
    }

    /// The gripper stage travel (m).
    pub fn gripper_travel_m(&self) -> f64 {
        self.gripper_travel_m
    }

    /// `world_from_gripper_base`.
    pub fn world_from_gripper_base(&self) -> Pose {
        self.world_from_gripper_base
    }

    /// Where the jaws hold the tissue and how hard they pull it (trachea frame, where they
    /// closed: stage 0): the grip point, the box between the jaws (`gripper.urdf`) and the
    /// scene's `planner.tension_force_n`.
    pub fn gripper_pull(&self) -> GripperPull {
        let trachea_from_base =
            self.tissue.world_from_trachea().inverse() * self.world_from_gripper_base;
        let [gx, gy, gz] = GRIP_POINT_IN_GRIPPER_BASE;
        let (c, h) = self.jaw_hold_in_gripper_base;
        GripperPull {
            grip_in_trachea: trachea_from_base * Point3::new(gx, gy, gz),
            hold: Some(JawHold {
                center_in_trachea: trachea_from_base * c,
                half_extents_m: h,
            }),
            tension_force_n: self.scene.planner.tension_force_n,
        }
    }

    /// The cautery tool's visual primitives posed from the tip (`cautery_tool.urdf`).
    pub fn tool_shapes(&self) -> &[carina_kinematics::LinkShape] {
        &self.tool_shapes
    }

    /// Electrode axis in the world (from the tip toward the handle) for the UR10e's actual
    /// joints.
    pub fn electrode_axis_world(&self) -> Vector3<f64> {
        let a = self.arm(ArmId::Ur10e);
        let p = a.world_from_base * a.kin.fk(&q6(&a.q));
        -(p.rotation * Vector3::z())
    }
}
