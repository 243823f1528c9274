//! Exports of the voxel state for rerun and plots: surface points and a boundary-face mesh.

use crate::grid::{NEIGHBOURS_6, VoxelGrid, offset};
use crate::material::Material;
use crate::model::TissueModel;
use carina_core::Pose;
use nalgebra::{Point3, Vector3};
use std::collections::HashMap;

/// A surface voxel: its centre in the trachea frame and its material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Voxel centre (trachea frame, m).
    pub point_in_trachea: Point3<f64>,
    /// Current material.
    pub material: Material,
}

/// A triangle mesh of the tissue/air boundary (voxel faces, trachea frame, m).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VoxelMesh {
    /// Shared vertices (m).
    pub vertices_m: Vec<Point3<f64>>,
    /// Triangles (counter-clockwise seen from the air side).
    pub triangles: Vec<[u32; 3]>,
    /// The material of the voxel each triangle bounds.
    pub triangle_materials: Vec<Material>,
}

impl TissueModel {
    /// Centres of all surface voxels (tissue with an air face neighbour) of the main grid and
    /// the flap (moved to its current pose), in storage order, main grid first (pending
    /// ablation included).
    pub fn surface_points(&self) -> Vec<SurfacePoint> {
        if self.pending.is_some() {
            let mut applied = self.clone();
            applied.flush_ablation();
            return applied.surface_points();
        }
        let mut out = grid_surface(&self.grid, &Pose::identity());
        if let Some(f) = &self.flap {
            out.extend(grid_surface(&f.grid, &f.trachea_from_component));
        }
        out
    }

    /// The boundary mesh of the main grid and the flap (a "cuberille" surface: every tissue
    /// voxel face that borders air becomes two triangles; vertices are shared per grid).
    pub fn surface_mesh(&self) -> VoxelMesh {
        if self.pending.is_some() {
            let mut applied = self.clone();
            applied.flush_ablation();
            return applied.surface_mesh();
        }
        let mut mesh = VoxelMesh::default();
        grid_mesh(&self.grid, &Pose::identity(), &mut mesh);
        if let Some(f) = &self.flap {
            grid_mesh(&f.grid, &f.trachea_from_component, &mut mesh);
        }
        mesh
    }
}

fn grid_surface(grid: &VoxelGrid, pose: &Pose) -> Vec<SurfacePoint> {
    grid.surface_voxels()
        .into_iter()
        .map(|[i, j, k]| SurfacePoint {
            point_in_trachea: pose * grid.center_of(i, j, k),
            material: grid.material_at_index(i, j, k),
        })
        .collect()
}

fn grid_mesh(grid: &VoxelGrid, pose: &Pose, mesh: &mut VoxelMesh) {
    let [nx, ny, nz] = grid.dims();
    let s = grid.voxel_size_m();
    let o = grid.origin_m();
    // Vertex lookup only (insertion order defines the output order).
    let mut ids: HashMap<[usize; 3], u32> = HashMap::new();
    let mut vertex = |c: [usize; 3], mesh: &mut VoxelMesh| -> u32 {
        *ids.entry(c).or_insert_with(|| {
            let p = o + Vector3::new(c[0] as f64, c[1] as f64, c[2] as f64) * s;
            mesh.vertices_m.push(pose * p);
            (mesh.vertices_m.len() - 1) as u32
        })
    };
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let m = grid.material_at_index(i, j, k);
                if !m.is_tissue() {
                    continue;
                }
                for (f, d) in NEIGHBOURS_6.iter().enumerate() {
                    let open =
                        offset(i, j, k, *d).is_none_or(|[a, b, c]| !grid.is_occupied(a, b, c));
                    if !open {
                        continue;
                    }
                    let quad = face_corners(i, j, k, f);
                    let q = quad.map(|c| vertex(c, mesh));
                    mesh.triangles.push([q[0], q[1], q[2]]);
                    mesh.triangles.push([q[0], q[2], q[3]]);
                    mesh.triangle_materials.extend([m, m]);
                }
            }
        }
    }
}

/// Lattice corners of face `f` (in `NEIGHBOURS_6` order) of voxel `(i, j, k)`, ordered
/// counter-clockwise seen from outside.
fn face_corners(i: usize, j: usize, k: usize, f: usize) -> [[usize; 3]; 4] {
    let (a, b, c) = (i + 1, j + 1, k + 1);
    match f {
        0 => [[i, j, k], [i, j, c], [i, b, c], [i, b, k]],
        1 => [[a, j, k], [a, b, k], [a, b, c], [a, j, c]],
        2 => [[i, j, k], [a, j, k], [a, j, c], [i, j, c]],
        3 => [[i, b, k], [i, b, c], [a, b, c], [a, b, k]],
        4 => [[i, j, k], [i, b, k], [a, b, k], [a, j, k]],
        _ => [[i, j, c], [a, j, c], [a, b, c], [i, b, c]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Voxel;

    #[test]
    fn single_voxel_mesh_is_a_closed_outward_cube() {
        let mut g = VoxelGrid::new([3, 3, 3], Point3::origin(), 1.0);
        g.set_voxel(1, 1, 1, Voxel::pristine(Material::Tumor));
        let mut m = VoxelMesh::default();
        grid_mesh(&g, &Pose::identity(), &mut m);
        assert_eq!(m.vertices_m.len(), 8);
        assert_eq!(m.triangles.len(), 12);
        let c = Point3::new(1.5, 1.5, 1.5);
        for t in &m.triangles {
            let [a, b, d] = t.map(|v| m.vertices_m[v as usize]);
            let n = (b - a).cross(&(d - a));
            assert!(n.dot(&(a - c)) > 0.0, "inward-facing triangle");
        }
    }
}
