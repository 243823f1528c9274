//! Each main-grid column's highest tissue voxel, kept current as the grid changes: a change
//! marks a box of columns stale, and reading recomputes only the stale columns.

use crate::grid::VoxelGrid;

/// An inclusive box of grid columns, `lo..=hi` in (i, j).
pub(crate) type ColumnBox = ([usize; 2], [usize; 2]);

/// Per column (`i + nx·j`): the layer index + 1 of its highest tissue voxel (0: no tissue).
#[derive(Debug, Clone, Default)]
pub(crate) struct ColumnTops {
    tops: Vec<u32>,
    stale: Option<ColumnBox>,
    all_stale: bool,
}

/// A cache is no part of its model's state: any two are equal, so that the model's equality
/// (derived) compares the grid, not how much of the cache has been computed.
impl PartialEq for ColumnTops {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl ColumnTops {
    /// A record to be computed in full on first read.
    pub(crate) fn unknown() -> Self {
        Self {
            all_stale: true,
            ..Self::default()
        }
    }

    /// Columns `b` may have changed.
    pub(crate) fn mark(&mut self, b: ColumnBox) {
        self.stale = Some(match self.stale {
            None => b,
            Some((lo, hi)) => (
                [lo[0].min(b.0[0]), lo[1].min(b.0[1])],
                [hi[0].max(b.1[0]), hi[1].max(b.1[1])],
            ),
        });
    }

    /// The tops of `grid`, recomputing the stale columns first.
    pub(crate) fn read(&mut self, grid: &VoxelGrid) -> &[u32] {
        let [nx, ny, _] = grid.dims();
        if self.all_stale || self.tops.len() != nx * ny {
            self.tops = vec![0; nx * ny];
            self.all_stale = false;
            self.stale = None;
            scan(grid, &mut self.tops, ([0, 0], [nx - 1, ny - 1]));
        } else if let Some(b) = self.stale.take() {
            let b = ([b.0[0], b.0[1]], [b.1[0].min(nx - 1), b.1[1].min(ny - 1)]);
            for j in b.0[1]..=b.1[1] {
                self.tops[nx * j + b.0[0]..=nx * j + b.1[0]].fill(0);
            }
            scan(grid, &mut self.tops, b);
        }
        &self.tops
    }
}

/// Fills the zeroed tops of box `b`: the first tissue voxel met scanning the z slices downward
/// (rows contiguous in storage, unlike a column), stopping once every column has its top.
fn scan(grid: &VoxelGrid, tops: &mut [u32], b: ColumnBox) {
    let [nx, ny, nz] = grid.dims();
    let voxels = grid.voxels();
    let (w, h) = (b.1[0] + 1 - b.0[0], b.1[1] + 1 - b.0[1]);
    let mut open = w * h;
    for k in (0..nz).rev() {
        if open == 0 {
            break;
        }
        for j in b.0[1]..=b.1[1] {
            let at = nx * j + b.0[0];
            let row = &voxels[nx * ny * k + at..][..w];
            for (t, v) in tops[at..at + w].iter_mut().zip(row) {
                if *t == 0 && v.material().is_tissue() {
                    *t = k as u32 + 1;
                    open -= 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Material, Voxel};
    use nalgebra::Point3;

    fn full(grid: &VoxelGrid) -> Vec<u32> {
        let [nx, ny, nz] = grid.dims();
        let mut out = vec![0; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                out[i + nx * j] = (0..nz)
                    .rev()
                    .find(|&k| grid.voxel(i, j, k).unwrap().material().is_tissue())
                    .map_or(0, |k| k as u32 + 1);
            }
        }
        out
    }

    #[test]
    fn marked_boxes_track_the_grid_as_voxels_go() {
        let mut g = VoxelGrid::new([13, 9, 7], Point3::origin(), 0.001);
        for (n, v) in g.voxels_mut().iter_mut().enumerate() {
            if n % 5 != 0 {
                *v = Voxel::pristine(Material::Tumor);
            }
        }
        let mut tops = ColumnTops::unknown();
        assert_eq!(tops.read(&g), full(&g));
        let mut state = 99u64;
        for _ in 0..300 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let (i, j) = ((state >> 20) as usize % 13, (state >> 40) as usize % 9);
            let (i1, j1) = ((i + 2).min(12), (j + 1).min(8));
            // Clear a box's columns from some layer up (whole columns emptied at times).
            let k0 = (state >> 8) as usize % 8;
            for jj in j..=j1 {
                for ii in i..=i1 {
                    for k in k0..7 {
                        g.set_voxel(ii, jj, k, Voxel::AIR);
                    }
                }
            }
            tops.mark(([i, j], [i1, j1]));
            if state.is_multiple_of(3) {
                assert_eq!(tops.read(&g), full(&g));
            }
        }
        assert_eq!(tops.read(&g), full(&g));
        assert!(full(&g).contains(&0));
    }
}
