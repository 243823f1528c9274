//! The trachea frame, the fitted surface as a mesh, the planned/predicted/executed paths.

use crate::convert::{p3, transform};
use crate::paths;
use crate::recorder::Recorder;
use carina_core::Pose;
use carina_planner::PlannedPath;
use carina_surface::FittedSurface;
use nalgebra::Point3;
use re_sdk_types::archetypes::{LineStrips3D, Mesh3D};
use re_sdk_types::datatypes::Rgba32;

/// Colour of the planned cut.
const PLANNED: Rgba32 = Rgba32::from_rgb(255, 140, 0);
/// Colour of the predicted next cut.
const PREDICTED: Rgba32 = Rgba32::from_rgb(160, 90, 255);
/// Colour of the executed path.
const EXECUTED: Rgba32 = Rgba32::from_rgb(40, 220, 90);

/// The surface `z = P(x, y)` on an `n × n` grid over its fitted domain (centre ± half-extent):
/// vertex positions (row-major, x fastest) and two triangles per cell. Non-finite heights are
/// kept out (their triangles are dropped).
pub fn surface_mesh(surface: &FittedSurface, n: usize) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let n = n.max(2);
    let [cx, cy] = surface.centre();
    let [sx, sy] = surface.half_extent();
    let mut vertices = Vec::with_capacity(n * n);
    let mut ok = Vec::with_capacity(n * n);
    for j in 0..n {
        let y = cy - sy + 2.0 * sy * j as f64 / (n - 1) as f64;
        for i in 0..n {
            let x = cx - sx + 2.0 * sx * i as f64 / (n - 1) as f64;
            let z = surface.eval(x, y);
            ok.push(z.is_finite());
            vertices.push(p3(&Point3::new(x, y, if z.is_finite() { z } else { 0.0 })));
        }
    }
    let mut triangles = Vec::with_capacity(2 * (n - 1) * (n - 1));
    let idx = |i: usize, j: usize| (j * n + i) as u32;
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1));
            for t in [[a, b, d], [a, d, c]] {
                if t.iter().all(|&v| ok[v as usize]) {
                    triangles.push(t);
                }
            }
        }
    }
    (vertices, triangles)
}

fn strip(points: &[Point3<f64>], color: Rgba32, label: &str) -> LineStrips3D {
    LineStrips3D::new([points.iter().map(p3).collect::<Vec<_>>()])
        .with_colors([color])
        .with_radii([0.0003_f32])
        .with_labels([label.to_owned()])
}

impl Recorder {
    /// Sets the trachea frame (`world/trachea`, static): the surfaces and the planned paths,
    /// which are in trachea coordinates, then show in the world. Call once before the run.
    pub fn set_world_from_trachea(&self, world_from_trachea: &Pose) {
        self.with(|st, rec| {
            st.log_static(rec, paths::TRACHEA, &transform(world_from_trachea));
            st.world_from_trachea = Some(*world_from_trachea);
        });
    }

    /// Logs the fitted surface (trachea frame) as a mesh at `world/trachea/surface`.
    pub fn log_surface(&self, surface: &FittedSurface) {
        let n = self.with(|st, _| st.options.surface_grid);
        let (v, t) = surface_mesh(surface, n);
        let mesh = Mesh3D::new(v)
            .with_triangle_indices(t)
            .with_albedo_factor(Rgba32::from_unmultiplied_rgba(80, 160, 255, 140));
        self.with(|st, rec| st.log(rec, paths::SURFACE, &mesh));
        self.warn_without_trachea();
    }

    /// Logs the planned cut and, when there is one, the prediction of the next (trachea frame).
    pub fn log_paths(&self, planned: &PlannedPath, predicted_next: Option<&PlannedPath>) {
        let p = strip(
            &planned.points_in_trachea,
            PLANNED,
            &format!("cut {}", planned.index + 1),
        );
        let q = predicted_next.map(|q| {
            strip(
                &q.points_in_trachea,
                PREDICTED,
                &format!("cut {} predicted", q.index + 1),
            )
        });
        self.with(|st, rec| {
            st.log(rec, paths::PATH_PLANNED, &p);
            if let Some(q) = &q {
                st.log(rec, paths::PATH_PREDICTED, q);
            }
        });
        self.warn_without_trachea();
    }

    /// Logs a path the tool tip actually followed (world frame), e.g. one cycle's cut.
    pub fn log_executed_path(&self, points_in_world: &[Point3<f64>]) {
        let s = strip(points_in_world, EXECUTED, "executed");
        self.with(|st, rec| st.log(rec, paths::PATH_EXECUTED, &s));
    }

    /// Surfaces and paths without a trachea frame would show at the world origin: say so once.
    fn warn_without_trachea(&self) {
        let warn = self.with(|st, _| {
            let w = st.world_from_trachea.is_none() && !st.warned_no_trachea;
            st.warned_no_trachea |= w;
            w
        });
        if warn {
            self.log_warning(
                "carina-viz: set_world_from_trachea was not called; surfaces and paths are drawn with world = trachea",
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_surface::SurfaceModel;

    #[test]
    fn mesh_follows_the_surface_over_its_domain() {
        // z = 0.01 + 0.5 x on x ∈ [0, 0.02], y ∈ [-0.01, 0.01].
        let pts: Vec<Point3<f64>> = (0..11)
            .flat_map(|i| {
                (0..11).map(move |j| {
                    let (x, y) = (0.002 * i as f64, -0.01 + 0.002 * j as f64);
                    Point3::new(x, y, 0.01 + 0.5 * x)
                })
            })
            .collect();
        let model = SurfaceModel::new(1, 1).unwrap();
        let s = carina_surface::fit(&pts, model, &carina_surface::FitOptions::default()).unwrap();
        let (v, t) = surface_mesh(&s, 5);
        assert_eq!(v.len(), 25);
        assert_eq!(t.len(), 2 * 4 * 4);
        for p in &v {
            assert!((p[2] - (0.01 + 0.5 * p[0])).abs() < 1e-5, "{p:?}");
        }
        assert!((v[0][0] - 0.0).abs() < 1e-6 && (v[24][0] - 0.02).abs() < 1e-6);
        assert!((v[0][1] + 0.01).abs() < 1e-6 && (v[24][1] - 0.01).abs() < 1e-6);
        assert!(t.iter().flatten().all(|&i| (i as usize) < v.len()));
    }
}
