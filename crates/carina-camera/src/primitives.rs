//! Analytic objects of the cell: boxes (plate, felt, gripper jaws), capsules and flat-ended
//! cylinders (the cautery tool's URDF visuals).
//!
//! Rays are `o + t·d` with `d` not normalized (the renderer scales `d` so that `t` is the depth
//! along the optical axis); intersections return the smallest `t` in `(t_min, t_max)` where the
//! ray enters the object from outside. Rays starting inside an object do not hit it.

use crate::material::Surface;
use carina_core::Pose;
use nalgebra::{Matrix3, Point3, Vector3};

/// The shape of an analytic object in its local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box centred on the local origin.
    Box {
        /// Half extents along local x, y, z (m).
        half_extents_m: [f64; 3],
    },
    /// A capsule along local z from `-half_length_m` to `+half_length_m`.
    Capsule {
        /// Half length of the axis segment (m).
        half_length_m: f64,
        /// Radius (m).
        radius_m: f64,
    },
    /// A flat-ended cylinder along local z from `-half_length_m` to `+half_length_m`.
    Cylinder {
        /// Half length (m).
        half_length_m: f64,
        /// Radius (m).
        radius_m: f64,
    },
}

/// An analytic object placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    /// `world_from_local`.
    pub world_from_local: Pose,
    /// Shape.
    pub shape: Shape,
    /// What it looks like and which label it gets.
    pub surface: Surface,
}

impl Primitive {
    /// A box of full size `size_m` centred at `world_from_local`.
    pub fn cuboid(world_from_local: Pose, size_m: [f64; 3], surface: Surface) -> Self {
        Self {
            world_from_local,
            shape: Shape::Box {
                half_extents_m: [size_m[0] / 2.0, size_m[1] / 2.0, size_m[2] / 2.0],
            },
            surface,
        }
    }

    /// A capsule between two world points.
    pub fn capsule_between(
        a_m: Point3<f64>,
        b_m: Point3<f64>,
        radius_m: f64,
        surface: Surface,
    ) -> Self {
        let axis = b_m - a_m;
        let len = axis.norm();
        let rot =
            nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let mid = nalgebra::center(&a_m, &b_m);
        Self {
            world_from_local: Pose::from_parts(mid.coords.into(), rot),
            shape: Shape::Capsule {
                half_length_m: len / 2.0,
                radius_m,
            },
            surface,
        }
    }

    /// Checks the shape's sizes are finite and positive; `context` names the object.
    pub fn validate(&self, context: &str) -> crate::Result<()> {
        let ok = match self.shape {
            Shape::Box { half_extents_m } => {
                half_extents_m.iter().all(|v| v.is_finite() && *v > 0.0)
            }
            Shape::Capsule {
                half_length_m,
                radius_m,
            }
            | Shape::Cylinder {
                half_length_m,
                radius_m,
            } => {
                half_length_m.is_finite()
                    && half_length_m >= 0.0
                    && radius_m.is_finite()
                    && radius_m > 0.0
            }
        };
        let t = self.world_from_local.translation.vector;
        if !ok || !t.iter().all(|v| v.is_finite()) {
            return Err(crate::CameraError::invalid(
                context,
                "shape",
                "sizes must be finite and > 0 and the pose finite",
            ));
        }
        Ok(())
    }
}

/// A primitive prepared for f32 ray casting.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CompiledPrimitive {
    /// `local_from_world` rotation.
    local_from_world: Matrix3<f32>,
    /// `world_from_local` rotation.
    world_from_local: Matrix3<f32>,
    center: Vector3<f32>,
    kind: Kind,
    /// A box's world outward normals, by face ([`BoxSlab::enter_lanes`] numbers them).
    box_normals: [Vector3<f32>; 6],
    pub(crate) surface: Surface,
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Box {
        half: Vector3<f32>,
    },
    Capsule {
        a: Vector3<f32>,
        b: Vector3<f32>,
        r: f32,
    },
    Cylinder {
        a: Vector3<f32>,
        b: Vector3<f32>,
        r: f32,
    },
}

impl CompiledPrimitive {
    pub(crate) fn new(p: &Primitive) -> Self {
        let rot: Matrix3<f32> = p
            .world_from_local
            .rotation
            .to_rotation_matrix()
            .matrix()
            .cast();
        let center: Vector3<f32> = p.world_from_local.translation.vector.cast();
        let kind = match p.shape {
            Shape::Box { half_extents_m } => Kind::Box {
                half: Vector3::new(half_extents_m[0], half_extents_m[1], half_extents_m[2]).cast(),
            },
            Shape::Capsule {
                half_length_m,
                radius_m,
            }
            | Shape::Cylinder {
                half_length_m,
                radius_m,
            } => {
                let axis = (p.world_from_local.rotation * Vector3::z()) * half_length_m;
                let c = p.world_from_local.translation.vector;
                let (a, b, r) = ((c - axis).cast(), (c + axis).cast(), radius_m as f32);
                if matches!(p.shape, Shape::Cylinder { .. }) {
                    Kind::Cylinder { a, b, r }
                } else {
                    Kind::Capsule { a, b, r }
                }
            }
        };
        let mut box_normals = [Vector3::zeros(); 6];
        for (f, nrm) in box_normals.iter_mut().enumerate() {
            let mut n = Vector3::zeros();
            n[f / 2] = if f % 2 == 1 { -1.0 } else { 1.0 };
            *nrm = rot * n;
        }
        Self {
            local_from_world: rot.transpose(),
            world_from_local: rot,
            center,
            kind,
            box_normals,
            surface: p.surface,
        }
    }

    /// World point `p` in the object's local frame (texture coordinates).
    #[inline(always)]
    pub(crate) fn local_point(&self, p: &Vector3<f32>) -> Vector3<f32> {
        self.frame().local_point([p.x, p.y, p.z]).into()
    }

    /// `local_from_world` as plain numbers, for loops over many points.
    #[inline(always)]
    pub(crate) fn frame(&self) -> LocalFrame {
        let m = &self.local_from_world;
        LocalFrame {
            rows: [
                [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
            ],
            center: [self.center.x, self.center.y, self.center.z],
        }
    }

    /// A box's six world outward normals, by face (as [`BoxSlab::enter_lanes`] numbers them).
    #[inline(always)]
    pub(crate) fn box_normals(&self) -> [[f32; 3]; 6] {
        self.box_normals.map(|n| [n.x, n.y, n.z])
    }

    /// The 8 world corners of a box bounding the object.
    pub(crate) fn world_corners(&self) -> [Point3<f64>; 8] {
        let (center, half): (Vector3<f64>, Vector3<f64>) = match self.kind {
            Kind::Box { half } => (self.center.cast(), half.cast()),
            Kind::Capsule { a, b, r } | Kind::Cylinder { a, b, r } => {
                let c = (a + b) / 2.0;
                let h = (b - a).norm() / 2.0 + r;
                // Local frame of the capsule: z along the axis (the rotation built in `new`).
                (c.cast(), Vector3::new(r, r, h).cast())
            }
        };
        let rot: Matrix3<f64> = self.world_from_local.cast();
        let mut out = [Point3::origin(); 8];
        for (i, o) in out.iter_mut().enumerate() {
            let l = Vector3::new(
                if i & 1 != 0 { half.x } else { -half.x },
                if i & 2 != 0 { half.y } else { -half.y },
                if i & 4 != 0 { half.z } else { -half.z },
            );
            *o = Point3::from(center + rot * l);
        }
        out
    }

    /// A box's slab test prepared for rays from `o` (`None` for the other shapes): the
    /// constants [`BoxSlab::enter_lanes`] runs over many rays at once.
    #[inline]
    pub(crate) fn box_slab(&self, o: &Vector3<f32>) -> Option<BoxSlab> {
        let Kind::Box { half } = self.kind else {
            return None;
        };
        let frame = self.frame();
        let lo = frame.local_point([o.x, o.y, o.z]);
        Some(BoxSlab {
            rows: frame.rows,
            near_m: [-half[0] - lo[0], -half[1] - lo[1], -half[2] - lo[2]],
            far_m: [half[0] - lo[0], half[1] - lo[1], half[2] - lo[2]],
        })
    }

    /// A box's world outward normal of face `face` (as [`BoxSlab::enter_lanes`] numbers them).
    #[inline(always)]
    pub(crate) fn box_normal(&self, face: u32) -> Vector3<f32> {
        self.box_normals[face as usize % 6]
    }

    /// Nearest entry `(t, outward normal)` in `(t_min, t_max)`.
    #[inline]
    pub(crate) fn intersect(
        &self,
        o: &Vector3<f32>,
        d: &Vector3<f32>,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, Vector3<f32>)> {
        match self.kind {
            Kind::Box { .. } => {
                let slab = self.box_slab(o)?;
                let (mut t, mut prim, mut face) = ([t_max], [u32::MAX], [0]);
                slab.enter_lanes(
                    0,
                    &[true],
                    &[[d.x], [d.y], [d.z]],
                    t_min,
                    &mut t,
                    &mut prim,
                    &mut face,
                );
                (prim[0] == 0).then(|| (t[0], self.box_normal(face[0])))
            }
            Kind::Capsule { a, b, r } => capsule(o, d, &a, &b, r, t_min, t_max),
            Kind::Cylinder { a, b, r } => cylinder(o, d, &a, &b, r, t_min, t_max),
        }
    }
}

/// An object's `local_from_world`: its rows and the object's centre (world).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LocalFrame {
    pub(crate) rows: [[f32; 3]; 3],
    center: [f32; 3],
}

impl LocalFrame {
    /// World point `p` in the local frame: `R·(p − c)` ([`rotate`]).
    #[inline(always)]
    pub(crate) fn local_point(&self, p: [f32; 3]) -> [f32; 3] {
        let c = &self.center;
        rotate(&self.rows, [p[0] - c[0], p[1] - c[1], p[2] - c[2]])
    }
}

/// `R·v` for the rotation with rows `rows`, summed left to right as `nalgebra`'s
/// matrix-vector product.
#[inline(always)]
fn rotate(rows: &[[f32; 3]; 3], v: [f32; 3]) -> [f32; 3] {
    let row = |a: usize| rows[a][0] * v[0] + rows[a][1] * v[1] + rows[a][2] * v[2];
    [row(0), row(1), row(2)]
}

/// One box's slab test prepared for the rays from one origin, in a form that a loop over many
/// rays vectorizes ([`BoxSlab::enter_lanes`]); a single ray is a loop of one
/// ([`CompiledPrimitive::intersect`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxSlab {
    /// Rows of `local_from_world`.
    rows: [[f32; 3]; 3],
    /// `−half − lo` per local axis (`lo`: the origin in the box's frame).
    near_m: [f32; 3],
    /// `half − lo` per local axis.
    far_m: [f32; 3],
}

impl BoxSlab {
    /// The slab test of every lane `j` whose `tested[j]` is set, for the ray along
    /// `(dx[j], dy[j], dz[j])`: where the ray enters the box in `(t_min, best_t[j])`, sets
    /// `best_t[j]`, `prim[j] = id` and `face[j]` (`2·axis + 1` when the ray runs along +axis,
    /// so the outward normal points along −axis). Branch-free, so that it vectorizes.
    // Lane loops index several arrays by one lane index: the form the vectorizer reads.
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    #[inline(always)]
    pub(crate) fn enter_lanes<const N: usize>(
        &self,
        id: u32,
        tested: &[bool; N],
        d: &[[f32; N]; 3],
        t_min: f32,
        best_t: &mut [f32; N],
        prim: &mut [u32; N],
        face: &mut [u32; N],
    ) {
        for j in 0..N {
            let ld = rotate(&self.rows, [d[0][j], d[1][j], d[2][j]]);
            let (mut t_near, mut t_far, mut axis, mut along) =
                (f32::NEG_INFINITY, f32::INFINITY, 0u32, ld[0]);
            for a in 0..3 {
                let inv = 1.0 / ld[a];
                let t1 = self.near_m[a] * inv;
                let t2 = self.far_m[a] * inv;
                let (n, f) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
                if n > t_near {
                    t_near = n;
                    axis = a as u32;
                    along = ld[a];
                }
                t_far = t_far.min(f);
            }
            let ok = tested[j] & (t_near <= t_far) & (t_near > t_min) & (t_near < best_t[j]);
            if ok {
                best_t[j] = t_near;
                prim[j] = id;
                face[j] = 2 * axis + u32::from(along > 0.0);
            }
        }
    }
}

/// Entry into the flat-ended cylinder from `a` to `b` (radius `r`): the side where the axial
/// coordinate of the hit lies between the ends, else the end disc the ray crosses inside the
/// infinite cylinder.
#[inline]
fn cylinder(
    o: &Vector3<f32>,
    d: &Vector3<f32>,
    a: &Vector3<f32>,
    b: &Vector3<f32>,
    r: f32,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, Vector3<f32>)> {
    let ba = b - a;
    let oc = o - a;
    let baba = ba.dot(&ba);
    let bard = ba.dot(d);
    let baoc = ba.dot(&oc);
    let k2 = baba * d.dot(d) - bard * bard;
    let k1 = baba * oc.dot(d) - baoc * bard;
    let k0 = baba * oc.dot(&oc) - baoc * baoc - r * r * baba;
    let h = k1 * k1 - k2 * k0;
    if h < 0.0 || baba <= 0.0 {
        return None;
    }
    let h = h.sqrt();
    if k2 > 1e-12 {
        let t = (-k1 - h) / k2;
        let y = baoc + t * bard;
        if y > 0.0 && y < baba {
            return (t > t_min && t < t_max).then(|| (t, (oc + d * t - ba * (y / baba)) / r));
        }
        // The side entry lies beyond an end: the ray may come in through that end's disc.
        if bard.abs() > 1e-12 {
            let cap = if y <= 0.0 { 0.0 } else { baba };
            let tc = (cap - baoc) / bard;
            if (k1 + k2 * tc).abs() < h && tc > t_min && tc < t_max {
                let n = ba / baba.sqrt();
                return Some((tc, if y <= 0.0 { -n } else { n }));
            }
        }
        return None;
    }
    // Along the axis: only the end discs.
    if bard.abs() <= 1e-12 || k0 > 0.0 {
        return None;
    }
    let cap = if bard > 0.0 { 0.0 } else { baba };
    let tc = (cap - baoc) / bard;
    let n = ba / baba.sqrt();
    (tc > t_min && tc < t_max).then(|| (tc, if bard > 0.0 { -n } else { n }))
}

#[inline]
fn capsule(
    o: &Vector3<f32>,
    d: &Vector3<f32>,
    a: &Vector3<f32>,
    b: &Vector3<f32>,
    r: f32,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, Vector3<f32>)> {
    let ba = b - a;
    let oa = o - a;
    let baba = ba.dot(&ba);
    let bard = ba.dot(d);
    let baoa = ba.dot(&oa);
    let rdoa = d.dot(&oa);
    let oaoa = oa.dot(&oa);
    let rdrd = d.dot(d);
    let qa = baba * rdrd - bard * bard;
    let qb = baba * rdoa - baoa * bard;
    let qc = baba * oaoa - baoa * baoa - r * r * baba;
    let h = qb * qb - qa * qc;
    if h < 0.0 {
        return None;
    }
    if qa > 1e-12 {
        let t = (-qb - h.sqrt()) / qa;
        let y = baoa + t * bard;
        if y > 0.0 && y < baba {
            if t > t_min && t < t_max {
                let p = o + d * t;
                let n = (p - a - ba * (y / baba)) / r;
                return Some((t, n));
            }
            return None;
        }
    }
    // End caps: spheres at a and b; take the nearer valid one.
    let mut best: Option<(f32, Vector3<f32>)> = None;
    for c in [a, b] {
        let oc = o - c;
        let hb = d.dot(&oc);
        let hc = oc.dot(&oc) - r * r;
        let hh = hb * hb - rdrd * hc;
        if hh >= 0.0 {
            let t = (-hb - hh.sqrt()) / rdrd;
            if t > t_min && t < t_max && best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, (o + d * t - c) / r));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_core::pose::pose_from_xyz_rpy;

    #[test]
    fn box_and_capsule_hits() {
        let b = CompiledPrimitive::new(&Primitive::cuboid(
            pose_from_xyz_rpy([0.0, 0.0, -0.01], [0.0, 0.0, 0.3]),
            [0.2, 0.2, 0.02],
            Surface::Plate,
        ));
        let o = Vector3::new(0.01, 0.02, 0.5);
        let d = Vector3::new(0.0, 0.0, -1.0);
        let (t, n) = b.intersect(&o, &d, 0.0, 10.0).unwrap();
        assert!((t - 0.5).abs() < 1e-6 && (n.z - 1.0).abs() < 1e-6);
        // Starting inside: no hit.
        assert!(
            b.intersect(&Vector3::new(0.0, 0.0, -0.01), &d, 0.0, 10.0)
                .is_none()
        );
        let c = CompiledPrimitive::new(&Primitive::capsule_between(
            Point3::new(-0.1, 0.0, 0.1),
            Point3::new(0.1, 0.0, 0.1),
            0.01,
            Surface::Tool,
        ));
        // y = 0.02 > r: misses the body.
        assert!(c.intersect(&o, &d, 0.0, 10.0).is_none());
        let (t0, n0) = c
            .intersect(&Vector3::new(0.0, 0.0, 0.5), &d, 0.0, 10.0)
            .unwrap();
        assert!(
            (t0 - 0.39).abs() < 1e-5 && (n0.z - 1.0).abs() < 1e-4,
            "{t0}"
        );
        // End cap from the side.
        let (tc, _) = c
            .intersect(
                &Vector3::new(0.5, 0.0, 0.1),
                &Vector3::new(-1.0, 0.0, 0.0),
                0.0,
                10.0,
            )
            .unwrap();
        assert!((tc - 0.39).abs() < 1e-5, "{tc}");
    }

    #[test]
    fn cylinder_hits_its_side_and_its_flat_ends() {
        let c = CompiledPrimitive::new(&Primitive {
            world_from_local: Pose::translation(0.0, 0.0, 0.1),
            shape: Shape::Cylinder {
                half_length_m: 0.05,
                radius_m: 0.01,
            },
            surface: Surface::Tool,
        });
        let down = Vector3::new(0.0, 0.0, -1.0);
        // Straight down the axis: the top disc at z = 0.15, normal +z.
        let (t, n) = c
            .intersect(&Vector3::new(0.003, 0.0, 0.5), &down, 0.0, 10.0)
            .unwrap();
        assert!(
            (t - 0.35).abs() < 1e-5 && (n.z - 1.0).abs() < 1e-3,
            "{t} {n}"
        );
        // From the side: the wall at x = 0.01.
        let side = Vector3::new(-1.0, 0.0, 0.0);
        let (t, n) = c
            .intersect(&Vector3::new(0.5, 0.0, 0.12), &side, 0.0, 10.0)
            .unwrap();
        assert!(
            (t - 0.49).abs() < 1e-5 && (n.x - 1.0).abs() < 1e-3,
            "{t} {n}"
        );
        // Beyond the flat end, where a capsule's round cap would still be hit.
        assert!(
            c.intersect(&Vector3::new(0.5, 0.0, 0.155), &side, 0.0, 10.0)
                .is_none()
        );
        // Slanted into the bottom disc (z = 0.05).
        let d = Vector3::new(-0.1, 0.0, 1.0);
        let (t, n) = c
            .intersect(&Vector3::new(0.005, 0.0, 0.0), &d, 0.0, 10.0)
            .unwrap();
        assert!(
            (t - 0.05).abs() < 1e-5 && (n.z + 1.0).abs() < 1e-3,
            "{t} {n}"
        );
    }
}
