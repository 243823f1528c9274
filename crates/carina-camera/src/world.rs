//! The scene the camera sees: voxel volumes (tissue, retracted flap) and analytic objects
//! (grounding plate, black felt, gripper jaws, cautery tool), all placed in the world frame.

use crate::Result;
use crate::material::Surface;
use crate::primitives::{BoxSlab, CompiledPrimitive, Primitive};
use crate::voxel::{VoxelAccel, VoxelHit, VoxelVolume};
use carina_core::Pose;
use nalgebra::{Point3, Translation3, Vector3};

/// Sizes of the cell's fixed objects under the tissue (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellFixtures {
    /// Grounding plate, x × y.
    pub plate_size_m: [f64; 2],
    /// Plate thickness.
    pub plate_thickness_m: f64,
    /// Black felt sheet under the tissue, x × y (trachea frame).
    pub felt_size_m: [f64; 2],
    /// Felt thickness.
    pub felt_thickness_m: f64,
}

impl Default for CellFixtures {
    fn default() -> Self {
        Self {
            plate_size_m: [0.8, 0.8],
            plate_thickness_m: 0.01,
            felt_size_m: [0.14, 0.11],
            felt_thickness_m: 0.002,
        }
    }
}

/// A ray hit in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Hit {
    pub(crate) t: f32,
    pub(crate) surface: Surface,
    /// Geometric outward normal (world).
    pub(crate) face_normal: Vector3<f32>,
    /// Shading normal (world, unit).
    pub(crate) normal: Vector3<f32>,
    /// Texture coordinate: the hit in the object's own frame (m), so textures move with it.
    pub(crate) tex_m: [f32; 3],
    /// Voxel edge for voxel hits (their shadow bias is in voxels), 0 for primitives.
    pub(crate) voxel_size_m: f32,
    /// Index of the primitive hit (`usize::MAX` for voxel hits).
    pub(crate) primitive: usize,
}

impl Hit {
    /// How far along the normal the shadow ray starts (m): 1.5 voxels off a voxel surface,
    /// 10 µm off an analytic one.
    #[inline]
    pub(crate) fn shadow_bias_m(&self) -> f32 {
        if self.voxel_size_m > 0.0 {
            1.5 * self.voxel_size_m
        } else {
            PRIMITIVE_SHADOW_BIAS_M
        }
    }
}

/// How far off an analytic object's surface its shadow ray starts (m).
pub(crate) const PRIMITIVE_SHADOW_BIAS_M: f32 = 1e-5;

/// World-space bounding corners of some objects.
pub(crate) type Corners = Vec<[Point3<f64>; 8]>;

/// Bit `i` set: test object `i`. Objects beyond 64 are always tested.
pub(crate) type ObjectMask = u64;

#[inline]
pub(crate) fn tested(mask: ObjectMask, i: usize) -> bool {
    i >= 64 || mask & (1 << i) != 0
}

/// Everything the camera can see.
#[derive(Debug, Clone, Default)]
pub struct RenderScene {
    volumes: Vec<VoxelAccel>,
    primitives: Vec<Primitive>,
    compiled: Vec<CompiledPrimitive>,
}

impl RenderScene {
    /// An empty scene (a camera looking at it sees nothing).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a voxel volume placed by `world_from_volume`.
    pub fn add_volume(&mut self, volume: &dyn VoxelVolume, world_from_volume: &Pose) -> Result<()> {
        self.volumes
            .push(VoxelAccel::new(volume, world_from_volume)?);
        Ok(())
    }

    /// Adds an analytic object; `name` is used in the error for a bad size.
    pub fn add_primitive(&mut self, p: Primitive, name: &str) -> Result<()> {
        p.validate(name)?;
        self.compiled.push(CompiledPrimitive::new(&p));
        self.primitives.push(p);
        Ok(())
    }

    /// The voxel volumes.
    pub fn volumes(&self) -> &[VoxelAccel] {
        &self.volumes
    }

    /// The analytic objects.
    pub fn primitives(&self) -> &[Primitive] {
        &self.primitives
    }

    /// The tissue model (main grid + retracted flap) on black felt on the grounding plate.
    ///
    /// The felt's top face is the base block's bottom face (`Geometry::block_bottom_z_m` in
    /// the trachea frame); the plate lies under the felt. Both are axis-aligned with the
    /// trachea frame.
    pub fn from_tissue(
        model: &carina_tissue::TissueModel,
        fixtures: &CellFixtures,
    ) -> Result<Self> {
        let mut s = Self::new();
        let world_from_trachea = model.world_from_trachea();
        s.add_volume(model.grid(), &world_from_trachea)?;
        if let Some(flap) = model.flap() {
            s.add_volume(
                flap.grid(),
                &(world_from_trachea * flap.trachea_from_component()),
            )?;
        }
        let g = model.geometry();
        let felt_z = g.block_bottom_z_m - fixtures.felt_thickness_m / 2.0;
        let felt = world_from_trachea * Translation3::new(0.0, 0.0, felt_z);
        s.add_primitive(
            Primitive::cuboid(
                felt,
                [
                    fixtures.felt_size_m[0],
                    fixtures.felt_size_m[1],
                    fixtures.felt_thickness_m,
                ],
                Surface::Felt,
            ),
            "felt",
        )?;
        let plate_z =
            g.block_bottom_z_m - fixtures.felt_thickness_m - fixtures.plate_thickness_m / 2.0;
        let plate = world_from_trachea * Translation3::new(0.0, 0.0, plate_z);
        s.add_primitive(
            Primitive::cuboid(
                plate,
                [
                    fixtures.plate_size_m[0],
                    fixtures.plate_size_m[1],
                    fixtures.plate_thickness_m,
                ],
                Surface::Plate,
            ),
            "grounding plate",
        )?;
        Ok(s)
    }

    /// World-space bounding corners of the primitives, then of the volumes (for culling).
    pub(crate) fn object_corners(&self) -> (Corners, Corners) {
        (
            self.compiled
                .iter()
                .map(CompiledPrimitive::world_corners)
                .collect(),
            self.volumes.iter().map(VoxelAccel::world_corners).collect(),
        )
    }

    /// Nearest hit of `o + t·d`, `t` in `(t_min, t_max)`, over the primitives and volumes
    /// selected by the masks.
    #[inline]
    pub(crate) fn cast_masked(
        &self,
        o: &Vector3<f32>,
        d: &Vector3<f32>,
        t_min: f32,
        t_max: f32,
        prim_mask: ObjectMask,
        vol_mask: ObjectMask,
    ) -> Option<Hit> {
        let mut best_t = t_max;
        let mut prim: Option<(usize, Vector3<f32>)> = None;
        for (i, p) in self.compiled.iter().enumerate() {
            if !tested(prim_mask, i) {
                continue;
            }
            if let Some((t, n)) = p.intersect(o, d, t_min, best_t) {
                best_t = t;
                prim = Some((i, n));
            }
        }
        self.finish_cast(o, d, t_min, best_t, prim, vol_mask)
    }

    /// The analytic objects, prepared for ray casting.
    #[inline(always)]
    pub(crate) fn compiled(&self) -> &[CompiledPrimitive] {
        &self.compiled
    }

    /// Each primitive's [`BoxSlab`] for rays from `o` (`None`: not a box).
    pub(crate) fn box_slabs(&self, o: &Vector3<f32>) -> Vec<Option<BoxSlab>> {
        self.compiled.iter().map(|p| p.box_slab(o)).collect()
    }

    /// The volumes after the primitives (nearest primitive hit `prim` at `best_t`), and the
    /// hit record.
    #[inline]
    pub(crate) fn finish_cast(
        &self,
        o: &Vector3<f32>,
        d: &Vector3<f32>,
        t_min: f32,
        mut best_t: f32,
        prim: Option<(usize, Vector3<f32>)>,
        vol_mask: ObjectMask,
    ) -> Option<Hit> {
        let mut vox: Option<(usize, VoxelHit)> = None;
        for (i, v) in self.volumes.iter().enumerate() {
            if !tested(vol_mask, i) {
                continue;
            }
            if let Some(h) = v.cast(o, d, t_min, best_t) {
                best_t = h.t;
                vox = Some((i, h));
            }
        }
        if let Some((i, h)) = vox {
            let acc = &self.volumes[i];
            let p = acc.to_voxel_coords(&(o + d * h.t)) * acc.voxel_size_m() as f32;
            return Some(Hit {
                t: h.t,
                surface: h.surface,
                face_normal: h.face_normal,
                normal: acc.smooth_normal(&h),
                tex_m: [p.x, p.y, p.z],
                voxel_size_m: acc.voxel_size_m() as f32,
                primitive: usize::MAX,
            });
        }
        let (i, n) = prim?;
        Some(self.primitive_hit(o, d, best_t, i, n))
    }

    /// The hit record of the ray `o + t·d` entering primitive `i` at `t` with outward normal `n`.
    #[inline(always)]
    pub(crate) fn primitive_hit(
        &self,
        o: &Vector3<f32>,
        d: &Vector3<f32>,
        t: f32,
        i: usize,
        n: Vector3<f32>,
    ) -> Hit {
        let p = self.compiled[i].local_point(&(o + d * t));
        Hit {
            t,
            surface: self.compiled[i].surface,
            face_normal: n,
            normal: n,
            tex_m: [p.x, p.y, p.z],
            voxel_size_m: 0.0,
            primitive: i,
        }
    }

    /// Whether a ray with volume mask `vol_mask` tests some volume.
    #[inline(always)]
    pub(crate) fn tests_a_volume(&self, vol_mask: ObjectMask) -> bool {
        let all = if self.volumes.len() >= 64 {
            ObjectMask::MAX
        } else {
            (1 << self.volumes.len()) - 1
        };
        vol_mask & all != 0 || self.volumes.len() > 64
    }

    /// True when any selected object lies on `o + t·d` for `t` in `(t_min, t_max)`.
    ///
    /// Kept out of line: inlined into the per-pixel loop it made the whole render about 1.7×
    /// slower (`cargo bench -p carina-camera --bench render`), for a call that most shadow
    /// rays skip (the caller tests the masks first).
    #[inline(never)]
    pub(crate) fn occluded_masked(
        &self,
        o: &Vector3<f32>,
        d: &Vector3<f32>,
        t_min: f32,
        t_max: f32,
        prim_mask: ObjectMask,
        vol_mask: ObjectMask,
    ) -> bool {
        self.compiled
            .iter()
            .enumerate()
            .any(|(i, p)| tested(prim_mask, i) && p.intersect(o, d, t_min, t_max).is_some())
            || self
                .volumes
                .iter()
                .enumerate()
                .any(|(i, v)| tested(vol_mask, i) && v.cast(o, d, t_min, t_max).is_some())
    }
}

/// The two gripper jaws (steel boxes 4 × 10 × 16 mm) either side of `world_from_gripper`'s
/// origin along its y axis, `opening_m` apart, hanging down its −z axis from the origin.
pub fn gripper_jaws(world_from_gripper: &Pose, opening_m: f64) -> [Primitive; 2] {
    let size = [0.010, 0.004, 0.016];
    let off = opening_m / 2.0 + size[1] / 2.0;
    [-1.0, 1.0].map(|s| {
        Primitive::cuboid(
            world_from_gripper * Translation3::new(0.0, s * off, -size[2] / 2.0),
            size,
            Surface::Gripper,
        )
    })
}

/// The cautery tool: a 0.4 mm-radius, 20 mm electrode from `tip_m` along `toward_handle`,
/// then a 5 mm-radius, 100 mm handle.
pub fn cautery_tool(tip_m: Point3<f64>, toward_handle: Vector3<f64>) -> [Primitive; 2] {
    let u = toward_handle
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::z);
    let e_end = tip_m + u * 0.020;
    [
        Primitive::capsule_between(tip_m + u * 0.0004, e_end, 0.0004, Surface::Tool),
        Primitive::capsule_between(e_end + u * 0.005, e_end + u * 0.105, 0.005, Surface::Tool),
    ]
}

/// The cautery tool as its URDF draws it: every visual primitive (`tcp_from_shape`,
/// [`carina_kinematics::tool_visual_shapes`]) placed by `world_from_tcp`, with the tool's
/// look. Cylinders keep their flat ends; spheres are zero-length capsules.
pub fn tool_from_shapes(
    world_from_tcp: &Pose,
    tcp_shapes: &[carina_kinematics::LinkShape],
) -> Vec<Primitive> {
    use crate::primitives::Shape;
    use carina_kinematics::UrdfShape;
    tcp_shapes
        .iter()
        .map(|s| {
            let world_from_local = world_from_tcp * s.pose;
            let shape = match s.shape {
                UrdfShape::Box { size_m } => Shape::Box {
                    half_extents_m: size_m.map(|v| v / 2.0),
                },
                UrdfShape::Cylinder { radius_m, length_m } => Shape::Cylinder {
                    half_length_m: length_m / 2.0,
                    radius_m,
                },
                UrdfShape::Sphere { radius_m } => Shape::Capsule {
                    half_length_m: 0.0,
                    radius_m,
                },
            };
            Primitive {
                world_from_local,
                shape,
                surface: Surface::Tool,
            }
        })
        .collect()
}
