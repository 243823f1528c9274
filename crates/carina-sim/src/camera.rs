//! The simulated RGBD camera: `carina-camera`'s ray caster over the current tissue (main grid
//! and retracted flap), felt, plate, gripper jaws and cautery tool, seen from the UR5's
//! *actual* flange pose; the frame carries the *estimated* `world_from_camera` (estimated
//! calibration, measured UR5 joints), which is all the workflow gets.

use crate::cell::SimCell;
use crate::hal::{SharedCell, lock};
use carina_camera::{
    CameraView, CellFixtures, RenderOptions, RenderScene, SensorModel, SyntheticFrame,
    gripper_jaws, tool_from_shapes, zivid,
};
use carina_core::RgbdFrame;
use carina_hal::{HalError, Result, RgbdCamera};

/// Opening of the rendered gripper jaws (m), as in `gripper.urdf` (jaws 8 mm apart).
const JAW_OPENING_M: f64 = 0.008;

/// The camera on the UR5.
#[derive(Clone)]
pub struct SimCamera {
    cell: SharedCell,
    threads: usize,
}

impl SimCamera {
    /// The camera of `cell`, rendering on one thread.
    pub fn new(cell: SharedCell) -> Self {
        Self { cell, threads: 1 }
    }

    /// Renders with `threads` worker threads (the image does not depend on it).
    pub fn with_threads(mut self, threads: usize) -> Self {
        self.threads = threads.max(1);
        self
    }

    /// One synthetic frame (with exact depth and labels) of the cell as it is now.
    pub fn render(&self) -> Result<SyntheticFrame> {
        let mut cell = lock(&self.cell);
        render_cell(&mut cell, self.threads)
    }
}

fn backend(e: impl std::fmt::Display) -> HalError {
    HalError::Backend(format!("camera: {e}"))
}

/// Renders the cell: tissue, fixtures, gripper jaws at the stage position, the tool at the
/// actual tip.
pub fn render_cell(cell: &mut SimCell, threads: usize) -> Result<SyntheticFrame> {
    let mut world =
        RenderScene::from_tissue(cell.tissue(), &CellFixtures::default()).map_err(backend)?;
    let grip = cell.world_from_gripper_base()
        * nalgebra::Translation3::new(-0.03 + cell.gripper_retraction_m(), 0.0, -0.005 + 0.016);
    for (i, jaw) in gripper_jaws(&grip, JAW_OPENING_M).into_iter().enumerate() {
        world
            .add_primitive(jaw, &format!("gripper jaw {i}"))
            .map_err(backend)?;
    }
    // The whole tool where the tip actually is (the injected bend moves the tip frame).
    for (i, p) in tool_from_shapes(&cell.tip_world(), cell.tool_shapes())
        .into_iter()
        .enumerate()
    {
        world
            .add_primitive(p, &format!("cautery tool {i}"))
            .map_err(backend)?;
    }
    let (camera, seed) = (&cell.scene().camera, cell.scene().seed);
    let view = CameraView {
        intrinsics: zivid::intrinsics(camera.resolution),
        world_from_camera: cell.actual_world_from_camera(),
    };
    let sensor = SensorModel::from_config(camera);
    let index = cell.next_capture_index();
    let opts = RenderOptions {
        threads,
        seed: seed ^ 0xCA3E_0000_0000_0000 ^ index,
    };
    carina_camera::render(&world, &view, &sensor, &opts).map_err(backend)
}

impl SimCamera {
    /// A capture, as [`RgbdCamera::capture`] returns it, with the ground-truth label image of
    /// the same render (row-major class ids, see `carina_core::label`). The labels are for
    /// checking the workflow in simulation; the workflow itself never sees them.
    pub fn capture_with_labels(&self) -> Result<(RgbdFrame, Vec<u8>)> {
        let mut cell = lock(&self.cell);
        let frame = render_cell(&mut cell, self.threads)?;
        let estimate = cell.estimated_world_from_camera();
        // The frame's buffers move into the capture (no copies of colour or depth).
        let rgbd = RgbdFrame::new(
            frame.color,
            frame.depth_m,
            frame.intrinsics,
            estimate,
            cell.time_s(),
        )
        .map_err(backend)?;
        Ok((rgbd, frame.label))
    }
}

impl RgbdCamera for SimCamera {
    fn capture(&self) -> Result<RgbdFrame> {
        Ok(self.capture_with_labels()?.0)
    }
}
