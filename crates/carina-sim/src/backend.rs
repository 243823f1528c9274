//! The whole simulated backend: one cell, the hal handles, the safety guards.

use crate::Result;
use crate::camera::SimCamera;
use crate::cell::{ArmId, Calibration, SimCell, SimOptions};
use crate::hal::{SharedCell, SimArm, SimCautery, SimClock, SimGripper, lock};
use carina_core::scene::Scene;
use carina_hal::guard::{self, CutSpeedLimit, GuardLimits, WorkspaceBox};
use carina_hal::{Arm, Cautery};
use carina_kinematics::ArmModel;
use std::sync::{Arc, Mutex};

/// An arm behind hal's guard stack, in the UR cell's order: joint limits outside, then the
/// workspace box (and for the UR10e a tool speed cap), then the cut speed while the cautery
/// is on.
pub type GuardedArm = guard::GuardedArm<SimArm, ArmModel>;

/// The default cut speed cap: this much above the scene's cut speed (the UR cell's
/// example caps 2 mm/s at 2.1 mm/s).
pub const CUT_SPEED_CAP_FACTOR: f64 = 1.05;

/// Backend-level settings that are not in the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackendOptions {
    /// Simulator options.
    pub sim: SimOptions,
    /// The box (world frame) every tool point must stay inside; `None`: ±1.4 m in x and y,
    /// from 2 mm above the plate's top face to 1.6 m above it (the floor keeps tools off the
    /// plate).
    pub workspace: Option<WorkspaceBox>,
    /// The UR10e tool speed cap (m/s).
    pub ur10e_max_tool_speed_m_per_s: f64,
    /// The tool speed cap of both arms while the cautery is on (m/s); `None`:
    /// [`CUT_SPEED_CAP_FACTOR`] × the scene's `cautery.speed_m_per_s`.
    pub max_cut_speed_m_per_s: Option<f64>,
}

impl Default for BackendOptions {
    fn default() -> Self {
        Self {
            sim: SimOptions::default(),
            workspace: None,
            ur10e_max_tool_speed_m_per_s: 0.5,
            max_cut_speed_m_per_s: None,
        }
    }
}

/// The simulated backend: the cell plus every hal handle.
pub struct SimBackend {
    cell: SharedCell,
    /// The UR10e (cautery), guarded.
    pub ur10e: GuardedArm,
    /// The UR5 (camera), guarded.
    pub ur5: GuardedArm,
    /// The electrocautery.
    pub cautery: SimCautery,
    /// The gripper stage.
    pub gripper: SimGripper,
    /// The sim clock.
    pub clock: SimClock,
    /// The camera on the UR5.
    pub camera: SimCamera,
}

impl SimBackend {
    /// Builds the cell of `scene` and its handles with default options.
    pub fn from_scene(scene: &Scene) -> Result<SimBackend> {
        Self::with_options(scene, BackendOptions::default())
    }

    /// Builds the cell of `scene` and its handles.
    pub fn with_options(scene: &Scene, options: BackendOptions) -> Result<SimBackend> {
        let cell = SimCell::with_options(scene, options.sim)?;
        let calib = cell.estimated_calibration();
        let top = cell.plate_top_z_m();
        let workspace = options.workspace.unwrap_or(WorkspaceBox {
            min_m: [-1.4, -1.4, top + 0.002],
            max_m: [1.4, 1.4, top + 1.6],
        });
        let k10 = cell.kinematics(ArmId::Ur10e).clone();
        let k5 = cell.kinematics(ArmId::Ur5).clone();
        let cell: SharedCell = Arc::new(Mutex::new(cell));
        let cautery: Arc<dyn Cautery> = Arc::new(SimCautery::new(cell.clone()));
        let cut_speed = Some(CutSpeedLimit {
            cautery,
            max_cut_speed_m_per_s: options
                .max_cut_speed_m_per_s
                .unwrap_or(CUT_SPEED_CAP_FACTOR * scene.cautery.speed_m_per_s),
        });
        let arm = |id: ArmId, kinematics: ArmModel, world_from_base, tool_speed| {
            let arm = SimArm::new(cell.clone(), id);
            let limits = GuardLimits {
                joints: arm.joint_limits(),
                world_from_base,
                workspace,
                max_tool_speed_m_per_s: tool_speed,
                cut_speed: cut_speed.clone(),
            };
            guard::guard_arm(arm, kinematics, limits)
        };
        let ur10e = arm(
            ArmId::Ur10e,
            k10,
            calib.world_from_ur10e_base,
            Some(options.ur10e_max_tool_speed_m_per_s),
        );
        let ur5 = arm(ArmId::Ur5, k5, calib.world_from_ur5_base, None);
        Ok(SimBackend {
            cautery: SimCautery::new(cell.clone()),
            gripper: SimGripper::new(cell.clone()),
            clock: SimClock::new(cell.clone()),
            camera: SimCamera::new(cell.clone()),
            ur10e,
            ur5,
            cell,
        })
    }

    /// The shared cell (ground truth, tissue, events).
    pub fn cell(&self) -> SharedCell {
        self.cell.clone()
    }

    /// The calibration the workflow may use (estimated, with the injected errors).
    pub fn calibration(&self) -> Calibration {
        lock(&self.cell).estimated_calibration()
    }

    /// Runs `f` with the locked cell.
    pub fn with_cell<T>(&self, f: impl FnOnce(&mut SimCell) -> T) -> T {
        f(&mut lock(&self.cell))
    }
}
