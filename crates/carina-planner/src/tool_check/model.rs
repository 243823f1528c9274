//! The electrode as the camera sees it: the tool URDF's visual primitives posed from the tip,
//! with their signed distance (what the tip fit minimizes) and their colour.

use carina_core::Pose;
use carina_kinematics::{LinkShape, UrdfShape};
use nalgebra::{Point3, Vector3};

/// The tool's visual primitives in the tcp frame, and the colour of the electrode.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolModel {
    /// `tcp_from_shape` and the primitive.
    pub parts: Vec<(Pose, UrdfShape)>,
    /// Linear RGB chromaticity (r, g, b summing to 1) of the part nearest the tip.
    pub chroma: [f64; 3],
}

impl ToolModel {
    /// Every part, and the colour of the one whose centre lies nearest the tip (the
    /// electrode). `None` when there is no part or that one has no colour.
    pub fn from_shapes(tcp_shapes: &[LinkShape]) -> Option<Self> {
        let tip_part = tcp_shapes.iter().min_by(|a, b| {
            a.pose
                .translation
                .vector
                .norm()
                .total_cmp(&b.pose.translation.vector.norm())
        })?;
        let [r, g, b, _] = tip_part.rgba?;
        let sum = r + g + b;
        if sum <= 0.0 {
            return None;
        }
        Some(Self {
            parts: tcp_shapes.iter().map(|s| (s.pose, s.shape)).collect(),
            chroma: [r / sum, g / sum, b / sum],
        })
    }

    /// Signed distance (m) of a point in the tcp frame to the tool's surface (negative
    /// inside): the smallest over the parts.
    pub fn sdf_m(&self, p_in_tcp: &Point3<f64>) -> f64 {
        self.parts
            .iter()
            .map(|(tcp_from_shape, shape)| {
                shape_sdf(shape, &tcp_from_shape.inverse_transform_point(p_in_tcp))
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The gradient of [`Self::sdf_m`] by central differences (step 10 µm, far below the
    /// parts' sizes).
    pub fn sdf_gradient(&self, p_in_tcp: &Point3<f64>) -> Vector3<f64> {
        const H: f64 = 1e-5;
        Vector3::from_fn(|a, _| {
            let mut e = Vector3::zeros();
            e[a] = H;
            (self.sdf_m(&(p_in_tcp + e)) - self.sdf_m(&(p_in_tcp - e))) / (2.0 * H)
        })
    }

    /// Points on the cylinders' sides and ends (tcp frame) with their outward normals, about
    /// `spacing_m` apart: the model side of the coarse alignment.
    pub fn surface_samples(&self, spacing_m: f64) -> Vec<(Point3<f64>, Vector3<f64>)> {
        let mut out = Vec::new();
        for (pose, shape) in &self.parts {
            if let UrdfShape::Cylinder { radius_m, length_m } = *shape {
                let na = (length_m / spacing_m).ceil().max(1.0) as usize;
                let nc = ((std::f64::consts::TAU * radius_m) / spacing_m)
                    .ceil()
                    .max(6.0) as usize;
                for i in 0..na {
                    let z = -length_m / 2.0 + (i as f64 + 0.5) * length_m / na as f64;
                    for k in 0..nc {
                        let a = k as f64 / nc as f64 * std::f64::consts::TAU;
                        let n = Vector3::new(a.cos(), a.sin(), 0.0);
                        let p = Point3::new(0.0, 0.0, z) + n * radius_m;
                        out.push((pose * p, pose.rotation * n));
                    }
                }
                let nr = (radius_m / spacing_m).ceil().max(1.0) as usize;
                for end in [-1.0, 1.0] {
                    let n = Vector3::new(0.0, 0.0, end);
                    for i in 0..nr {
                        let rho = (i as f64 + 0.5) * radius_m / nr as f64;
                        let nk =
                            ((std::f64::consts::TAU * rho) / spacing_m).ceil().max(3.0) as usize;
                        for k in 0..nk {
                            let a = k as f64 / nk as f64 * std::f64::consts::TAU;
                            let p = Point3::new(rho * a.cos(), rho * a.sin(), end * length_m / 2.0);
                            out.push((pose * p, pose.rotation * n));
                        }
                    }
                }
            }
        }
        out
    }
}

/// Signed distance to one primitive centred on its own frame.
fn shape_sdf(shape: &UrdfShape, p: &Point3<f64>) -> f64 {
    match *shape {
        UrdfShape::Cylinder { radius_m, length_m } => {
            let d = nalgebra::Vector2::new(
                (p.x * p.x + p.y * p.y).sqrt() - radius_m,
                p.z.abs() - length_m / 2.0,
            );
            d.sup(&nalgebra::Vector2::zeros()).norm() + d.x.max(d.y).min(0.0)
        }
        UrdfShape::Box { size_m } => {
            let q = Vector3::new(
                p.x.abs() - size_m[0] / 2.0,
                p.y.abs() - size_m[1] / 2.0,
                p.z.abs() - size_m[2] / 2.0,
            );
            q.sup(&Vector3::zeros()).norm() + q.x.max(q.y).max(q.z).min(0.0)
        }
        UrdfShape::Sphere { radius_m } => p.coords.norm() - radius_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_distance_at_the_side_the_end_and_the_rim() {
        let c = UrdfShape::Cylinder {
            radius_m: 0.002,
            length_m: 0.02,
        };
        assert!((shape_sdf(&c, &Point3::new(0.005, 0.0, 0.0)) - 0.003).abs() < 1e-12);
        assert!((shape_sdf(&c, &Point3::new(0.0, 0.0, 0.013)) - 0.003).abs() < 1e-12);
        assert!((shape_sdf(&c, &Point3::new(0.0, 0.0, 0.0)) + 0.002).abs() < 1e-12);
        let rim = shape_sdf(&c, &Point3::new(0.005, 0.0, 0.014));
        assert!((rim - 0.005).abs() < 1e-12, "{rim}");
    }
}
