//! Static parts of the physics world: collision groups, the grounding plate and the tissue
//! heightfield collider.

use crate::convert::pose_to_rapier;
use carina_core::Pose;
use carina_tissue::TissueModel;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rapier3d::parry::utils::Array2;
use rapier3d::prelude::*;

/// Collision group of the grounding plate.
pub const G_PLATE: Group = Group::GROUP_1;
/// Collision group of the UR10e links.
pub const G_UR10E: Group = Group::GROUP_2;
/// Collision group of the cautery tool's holder and shaft.
pub const G_TOOL: Group = Group::GROUP_3;
/// Collision group of the UR5 links and the camera.
pub const G_UR5: Group = Group::GROUP_4;
/// Collision group of the gripper.
pub const G_GRIPPER: Group = Group::GROUP_5;
/// Collision group of the tissue.
pub const G_TISSUE: Group = Group::GROUP_6;
/// Collision group of the electrode (the tool link that is meant to touch tissue).
pub const G_ELECTRODE: Group = Group::GROUP_7;

/// The interaction groups of a collider in group `g`: who may touch whom.
///
/// Arms, tool and electrode meet the plate, the gripper and the other arm; arm links and the
/// tool shaft/holder also meet the tissue (a fault), the electrode does not (it cuts). The
/// gripper is a fixture of the cell: only its contacts with the arms matter.
pub fn groups_of(g: Group) -> InteractionGroups {
    let filter = if g == G_PLATE {
        G_UR10E | G_TOOL | G_ELECTRODE | G_UR5
    } else if g == G_UR10E || g == G_TOOL {
        G_PLATE | G_GRIPPER | G_UR5 | G_TISSUE | G_UR10E | G_TOOL | G_ELECTRODE
    } else if g == G_ELECTRODE {
        G_PLATE | G_GRIPPER | G_UR5 | G_UR10E | G_TOOL
    } else if g == G_UR5 {
        G_PLATE | G_GRIPPER | G_UR10E | G_TOOL | G_ELECTRODE | G_TISSUE | G_UR5
    } else if g == G_GRIPPER {
        G_UR10E | G_TOOL | G_ELECTRODE | G_UR5
    } else if g == G_TISSUE {
        G_UR10E | G_TOOL | G_UR5
    } else {
        Group::NONE
    };
    InteractionGroups::new(g, filter, InteractionTestMode::And)
}

/// Half thickness of the grounding plate (m).
pub const PLATE_HALF_THICKNESS_M: f64 = 0.005;
/// Felt sheet between the tissue's base block and the plate (m), as the camera renders it
/// (`carina_camera::CellFixtures::default().felt_thickness_m`).
pub const FELT_THICKNESS_M: f64 = 0.002;

/// Height (world z) of the plate's top face: under the felt under the tissue's base block,
/// where the camera renders it.
pub fn plate_top_z(tissue: &TissueModel) -> f64 {
    let bottom = tissue.geometry().block_bottom_z_m - FELT_THICKNESS_M;
    (tissue.world_from_trachea() * nalgebra::Point3::new(0.0, 0.0, bottom)).z
}
/// Half extents of the plate in x and y (m).
pub const PLATE_HALF_EXTENT_M: [f64; 2] = [1.5, 1.5];

/// Inserts the grounding plate (a fixed, world-axis-aligned box with its top face at
/// `top_z_m`).
pub fn insert_plate(world: &mut PhysicsWorld, top_z_m: f64) -> ColliderHandle {
    let body = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(
        0.0,
        0.0,
        (top_z_m - PLATE_HALF_THICKNESS_M) as f32,
    )));
    let collider = ColliderBuilder::cuboid(
        PLATE_HALF_EXTENT_M[0] as f32,
        PLATE_HALF_EXTENT_M[1] as f32,
        PLATE_HALF_THICKNESS_M as f32,
    )
    .collision_groups(groups_of(G_PLATE))
    .build();
    world.insert_collider(collider, Some(body))
}

/// Heightfield cell size in voxels (the collider is coarser than the voxel grid and takes the
/// highest voxel top of each block, so it never lies below the tissue).
pub const HEIGHTFIELD_BLOCK_VOXELS: usize = 4;

/// The tissue as a heightfield: heights (m, trachea frame z) at block centres, plus the
/// `trachea_from_field` pose where the field's centre sits.
pub struct TissueField {
    /// Heights, row = y block (from +y to −y), column = x block.
    pub heights: Array2<Real>,
    /// Field extent (m) along x and y.
    pub extent_m: [f64; 2],
    /// Centre of the field in the trachea frame (x, y) and its base height (z).
    pub center_m: [f64; 3],
}

/// Samples the tissue's column tops into a heightfield (empty columns sit at the grid floor).
pub fn tissue_field(tissue: &mut TissueModel) -> TissueField {
    let [nx, ny, _] = tissue.grid().dims();
    let s = tissue.grid().voxel_size_m();
    let o = tissue.grid().origin_m();
    let b = HEIGHTFIELD_BLOCK_VOXELS;
    let (bx, by) = (nx.div_ceil(b).max(1), ny.div_ceil(b).max(1));
    // Top voxel index + 1 per column (0 = empty), recomputed only where the grid changed.
    let tops = tissue.column_tops();
    // Heights at the (bx + 1) × (by + 1) block corners: the max over the blocks touching a
    // corner, so the surface is conservative.
    let mut block_top = vec![0usize; bx * by];
    for j in 0..ny {
        for i in 0..nx {
            let t = &mut block_top[i / b + bx * (j / b)];
            *t = (*t).max(tops[i + nx * j] as usize);
        }
    }
    let (rows, cols) = (by + 1, bx + 1);
    let mut heights = Array2::repeat(rows, cols, 0.0_f32);
    for r in 0..rows {
        // Row 0 is at +y (the field's local z maps to −y).
        let cj = by - r;
        for c in 0..cols {
            let mut top = 0usize;
            for dj in [cj.wrapping_sub(1), cj] {
                for di in [c.wrapping_sub(1), c] {
                    if di < bx && dj < by {
                        top = top.max(block_top[di + bx * dj]);
                    }
                }
            }
            heights[(r, c)] = (top as f64 * s) as Real;
        }
    }
    let extent_m = [(bx * b) as f64 * s, (by * b) as f64 * s];
    TissueField {
        heights,
        extent_m,
        center_m: [o.x + extent_m[0] / 2.0, o.y + extent_m[1] / 2.0, o.z],
    }
}

/// `world_from_collider` of a tissue field: trachea pose, then the field centre, then the
/// rotation that turns the field's +y (height) into +z.
pub fn field_pose(world_from_trachea: &Pose, f: &TissueField) -> Pose {
    let t = Translation3::new(f.center_m[0], f.center_m[1], f.center_m[2]);
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    world_from_trachea * Pose::from_parts(t, r)
}

/// Builds the tissue collider from a field.
pub fn tissue_collider(world_from_trachea: &Pose, f: TissueField) -> Collider {
    let pose = field_pose(world_from_trachea, &f);
    let scale = Vector::new(f.extent_m[0] as f32, 1.0, f.extent_m[1] as f32);
    ColliderBuilder::heightfield(f.heights, scale)
        .position(pose_to_rapier(&pose))
        .collision_groups(groups_of(G_TISSUE))
        .build()
}
