//! `carina-camera`: the synthetic Zivid 2+ M60 structured-light RGBD camera of the Carina twin,
//! and the labeled-dataset generator.
//!
//! * [`zivid`]: resolution modes (full 2448 × 2048, 2 × 2 → 1224 × 1024, 4 × 4 → 612 × 512) and
//!   pinhole intrinsics derived from the datasheet optics.
//! * [`mount`]: `world_from_camera` from the UR5's joints and the camera-mount URDF.
//! * [`world`]: what the camera sees — the tissue voxel grid (and the retracted flap), the
//!   grounding plate, the black felt, gripper jaws and the cautery tool.
//! * [`voxel`]: the two-level DDA (8³ brick occupancy, exact voxel traversal) behind the
//!   [`VoxelVolume`] trait.
//! * [`mod@render`]: per-pixel exact depth, colour (textured albedo, projector-lit Lambert +
//!   Blinn-Phong on wet tissue, char dark) and the exact label image; row bands over threads.
//! * [`simd`]: the instruction sets the staged shader is compiled for (baseline, AVX2,
//!   AVX-512), chosen at run time; every copy renders the same bits.
//! * [`sensor`]: the structured-light noise model (formulas there); `noise = "none"` gives
//!   exact depth.
//! * [`capture`]: one snapshot of a scene and the shared capture-folder files
//!   ([`carina_core::io::capture`]).
//! * [`dataset`]: seeded random tissue models at random mid-procedure states, COCO boxes and
//!   PNG masks.
//!
//! Placement: the felt's top face is the tissue base block's bottom face and the grounding plate
//! lies under the felt (both axis-aligned with the trachea frame), wherever `tissue.pose` puts
//! the model. The scenes' UR5 home joints put the camera 0.42 m straight above the tissue origin.
//!
//! Label ids are listed in [`carina_core::label`]. Depth is along the optical axis (m); the organized
//! PCD/PLY are in the camera optical frame, metres, NaN where no point.

pub mod bench;
pub mod capture;
pub mod dataset;
pub mod error;
mod hash;
pub mod material;
pub mod mount;
pub mod primitives;
pub mod render;
pub mod sensor;
mod shade;
mod shade_reference;
pub mod simd;
pub mod voxel;
pub mod world;
pub mod zivid;

pub use capture::{SyntheticCamera, scene_world, write_frame};
pub use error::{CameraError, Result};
pub use material::{CLASS_NAMES, LabelClass, Surface};
pub use mount::{CameraMount, looking_down};
pub use primitives::{Primitive, Shape};
pub use render::{
    CameraView, RenderOptions, RenderStats, SyntheticFrame, render, render_per_pixel, render_staged,
};
pub use sensor::SensorModel;
pub use simd::Simd;
pub use voxel::{VoxelAccel, VoxelVolume};
pub use world::{CellFixtures, RenderScene, cautery_tool, gripper_jaws, tool_from_shapes};
