//! Compact binary save/load of a tissue state (exact round trip).
//!
//! Layout (little endian): magic `CARTISS\0`, version `u32`, seed, the tissue config, the
//! pre-procedure material counts, the main grid (dims, origin, voxel size, run-length encoded
//! voxel bytes as `(byte, LEB128 run)` pairs), an optional flap (grid, pose as translation and
//! quaternion, the gripper's pull on it), and the cut log. Floats are stored bit-exactly.

use crate::ablation::PendingSweep;
use crate::build::Geometry;
use crate::grid::VoxelGrid;
use crate::material::Voxel;
use crate::model::{CutRecord, Flap, TissueModel};
use crate::{Result, TissueError};
use carina_core::Pose;
use carina_core::scene::{
    BaseBlockConfig, CauteryConfig, PoseConfig, TissueConfig, TracheaConfig, TumorConfig,
};
use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"CARTISS\0";
const VERSION: u32 = 4;

struct W(Vec<u8>);

impl W {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        v.iter().for_each(|x| self.f64(*x));
    }
    fn leb(&mut self, mut v: u64) {
        loop {
            let b = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.u8(b);
                return;
            }
            self.u8(b | 0x80);
        }
    }
    fn grid(&mut self, g: &VoxelGrid) {
        g.dims().iter().for_each(|d| self.u64(*d as u64));
        self.f64s(g.origin_m().coords.as_slice());
        self.f64(g.voxel_size_m());
        let data = g.voxels();
        let mut n = 0;
        while n < data.len() {
            let v = data[n];
            let run = data[n..].iter().take_while(|x| **x == v).count();
            self.u8(v.0);
            self.leb(run as u64);
            n += run;
        }
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl R<'_> {
    fn err(&self, m: impl Into<String>) -> TissueError {
        TissueError::Format {
            path: self.path.to_path_buf(),
            message: format!("{} (at byte {})", m.into(), self.at),
        }
    }
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        let end = self.at.checked_add(n).filter(|e| *e <= self.b.len());
        let Some(end) = end else {
            return Err(self.err("truncated"));
        };
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn arr<const N: usize>(&mut self) -> Result<[u8; N]> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.arr()?))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.arr()?))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.arr()?))
    }
    fn f3(&mut self) -> Result<[f64; 3]> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    fn leb(&mut self) -> Result<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = self.u8()?;
            v |= ((b & 0x7f) as u64) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(self.err("bad run length"))
    }
    fn grid(&mut self) -> Result<VoxelGrid> {
        let d = [self.u64()?, self.u64()?, self.u64()?];
        let total = d
            .iter()
            .try_fold(1u64, |a, x| a.checked_mul(*x))
            .filter(|t| *t <= 400_000_000)
            .ok_or_else(|| self.err("grid dimensions too large"))?;
        let o = self.f3()?;
        let s = self.f64()?;
        if !(s.is_finite() && s > 0.0) || o.iter().any(|c| !c.is_finite()) {
            return Err(self.err("bad grid origin or voxel size"));
        }
        let mut data = Vec::new();
        while (data.len() as u64) < total {
            let v = Voxel(self.u8()?);
            let run = self.leb()?;
            if run == 0 || data.len() as u64 + run > total {
                return Err(self.err("voxel runs overflow the grid"));
            }
            data.extend(std::iter::repeat_n(v, run as usize));
        }
        let dims = d.map(|x| x as usize);
        VoxelGrid::from_voxels(dims, Point3::from(o), s, data)
            .ok_or_else(|| self.err("grid size mismatch"))
    }
}

impl TissueModel {
    /// Serializes the full state (see the module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = W(Vec::new());
        w.0.extend_from_slice(MAGIC);
        w.u32(VERSION);
        w.u64(self.seed);
        let c = &self.config;
        w.f64(c.voxel_size_m);
        w.f64s(&c.pose.xyz_m);
        w.f64s(&c.pose.rpy_rad);
        w.f64s(&[c.base.length_m, c.base.width_m, c.base.thickness_m]);
        let t = &c.trachea;
        w.f64s(&[
            t.length_m,
            t.inner_radius_m,
            t.wall_thickness_m,
            t.hole_radius_m,
            t.ring_period_m,
            t.ring_relief_m,
            t.ring_phase_m,
        ]);
        w.f64s(&t.bend_per_m);
        let u = &c.tumor;
        w.f64s(&[u.diameter_m, u.height_m, u.eccentricity]);
        w.u32(u.lobes);
        w.f64s(&[u.lobe_amplitude, u.noise_amplitude]);
        w.u64(u.shape_seed);
        w.f64(u.offset_y_m);
        w.f64(c.tensile_strength_pa);
        self.initial_counts.iter().for_each(|n| w.u64(*n));
        w.grid(&self.grid);
        match &self.flap {
            None => w.u8(0),
            Some(f) => {
                w.u8(1);
                w.grid(&f.grid);
                let p = &f.trachea_from_component;
                w.f64s(p.translation.vector.as_slice());
                w.f64s(p.rotation.quaternion().coords.as_slice());
                w.f64(f.tension_force_n);
            }
        }
        w.u64(self.cuts.len() as u64);
        for k in &self.cuts {
            w.u64(k.index as u64);
            w.f64s(&[
                k.removed_tumor_mm3,
                k.removed_healthy_mm3,
                k.removed_trachea_mm3,
                k.charred_mm3,
                k.path_length_mm,
                k.energy_j,
            ]);
            w.u8(k.min_kerf_clearance_mm.is_some() as u8);
            w.f64(k.min_kerf_clearance_mm.unwrap_or(0.0));
            w.f64(k.tumor_severed_mm3);
        }
        // The columns a kerf passed over, sparse: (column, lowest layer).
        let cut: Vec<(usize, u16)> = self
            .kerf_bottom
            .iter()
            .enumerate()
            .filter(|(_, b)| **b != u16::MAX)
            .map(|(c, b)| (c, *b))
            .collect();
        w.u64(cut.len() as u64);
        for (c, b) in cut {
            w.u32(c as u32);
            w.u32(u32::from(b));
        }
        match &self.pending {
            None => w.u8(0),
            Some(p) => {
                w.u8(1);
                w.f64s(p.from.coords.as_slice());
                w.f64s(p.to.coords.as_slice());
                w.f64s(p.axis.as_slice());
                w.f64s(&[p.power_w, p.speed_m_per_s]);
                let c = &p.cautery;
                w.f64s(&[
                    c.power_w,
                    c.speed_m_per_s,
                    c.electrode_radius_m,
                    c.vaporization_energy_j_per_m3,
                    c.efficiency,
                    c.char_m_per_j_per_m,
                    c.active_length_m,
                ]);
            }
        }
        w.0
    }

    /// Restores a state written by [`TissueModel::to_bytes`]; `path` names the source in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<TissueModel> {
        let mut r = R {
            b: bytes,
            at: 0,
            path,
        };
        if r.take(8)? != MAGIC {
            return Err(r.err("bad magic (not a Carina tissue state)"));
        }
        let version = r.u32()?;
        if version != VERSION {
            return Err(r.err(format!("unsupported version {version}")));
        }
        let seed = r.u64()?;
        let voxel_size_m = r.f64()?;
        let pose = PoseConfig {
            xyz_m: r.f3()?,
            rpy_rad: r.f3()?,
        };
        let base = BaseBlockConfig {
            length_m: r.f64()?,
            width_m: r.f64()?,
            thickness_m: r.f64()?,
        };
        let trachea = TracheaConfig {
            length_m: r.f64()?,
            inner_radius_m: r.f64()?,
            wall_thickness_m: r.f64()?,
            hole_radius_m: r.f64()?,
            ring_period_m: r.f64()?,
            ring_relief_m: r.f64()?,
            ring_phase_m: r.f64()?,
            bend_per_m: [r.f64()?, r.f64()?],
        };
        let tumor = TumorConfig {
            diameter_m: r.f64()?,
            height_m: r.f64()?,
            eccentricity: r.f64()?,
            lobes: r.u32()?,
            lobe_amplitude: r.f64()?,
            noise_amplitude: r.f64()?,
            shape_seed: r.u64()?,
            offset_y_m: r.f64()?,
        };
        let config = TissueConfig {
            voxel_size_m,
            pose,
            base,
            trachea,
            tumor,
            tensile_strength_pa: r.f64()?,
        };
        config.validate(&path.display().to_string())?;
        let mut initial_counts = [0u64; 5];
        for c in &mut initial_counts {
            *c = r.u64()?;
        }
        let grid = r.grid()?;
        let flap = match r.u8()? {
            0 => None,
            1 => {
                let g = r.grid()?;
                let t = r.f3()?;
                let q = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
                let rot = UnitQuaternion::new_unchecked(Quaternion::new(q[3], q[0], q[1], q[2]));
                let pose: Pose = Pose::from_parts(Translation3::new(t[0], t[1], t[2]), rot);
                Some(Flap {
                    grid: g,
                    trachea_from_component: pose,
                    tension_force_n: r.f64()?,
                })
            }
            _ => return Err(r.err("bad flap flag")),
        };
        let n = r.u64()?;
        if n > 10_000 {
            return Err(r.err("too many cuts"));
        }
        let mut cuts = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let index = r.u64()? as usize;
            let f = [r.f64()?, r.f64()?, r.f64()?, r.f64()?, r.f64()?, r.f64()?];
            let has = r.u8()? != 0;
            let clearance = r.f64()?;
            cuts.push(CutRecord {
                index,
                removed_tumor_mm3: f[0],
                removed_healthy_mm3: f[1],
                removed_trachea_mm3: f[2],
                charred_mm3: f[3],
                path_length_mm: f[4],
                energy_j: f[5],
                min_kerf_clearance_mm: has.then_some(clearance),
                tumor_severed_mm3: r.f64()?,
            });
        }
        let [nx, ny, nz] = grid.dims();
        let mut kerf_bottom = vec![u16::MAX; nx * ny];
        let n = r.u64()?;
        if n > (nx * ny) as u64 {
            return Err(r.err("more cut columns than columns"));
        }
        for _ in 0..n {
            let (c, b) = (r.u32()? as usize, r.u32()?);
            if c >= nx * ny || b as usize >= nz {
                return Err(r.err("cut column outside the grid"));
            }
            kerf_bottom[c] = b as u16;
        }
        let pending = match r.u8()? {
            0 => None,
            1 => {
                let from = Point3::from(r.f3()?);
                let to = Point3::from(r.f3()?);
                let axis = Vector3::from(r.f3()?);
                let (power_w, speed_m_per_s) = (r.f64()?, r.f64()?);
                let f = [
                    r.f64()?,
                    r.f64()?,
                    r.f64()?,
                    r.f64()?,
                    r.f64()?,
                    r.f64()?,
                    r.f64()?,
                ];
                let cautery = CauteryConfig {
                    power_w: f[0],
                    speed_m_per_s: f[1],
                    electrode_radius_m: f[2],
                    vaporization_energy_j_per_m3: f[3],
                    efficiency: f[4],
                    char_m_per_j_per_m: f[5],
                    active_length_m: f[6],
                };
                cautery.validate(&path.display().to_string())?;
                Some(PendingSweep {
                    from,
                    to,
                    axis,
                    power_w,
                    speed_m_per_s,
                    cautery,
                })
            }
            _ => return Err(r.err("bad pending flag")),
        };
        if r.at != bytes.len() {
            return Err(r.err("trailing bytes"));
        }
        Ok(TissueModel {
            geometry: Geometry::of(&config),
            config,
            seed,
            grid,
            flap,
            initial_counts,
            cuts,
            pending,
            kerf_bottom,
            tops: crate::tops::ColumnTops::unknown(),
        })
    }

    /// Writes the state to a file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_bytes()).map_err(|source| TissueError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a state written by [`TissueModel::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<TissueModel> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| TissueError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }
}

/// The placeholder path used in errors for in-memory states.
pub fn bytes_path() -> PathBuf {
    PathBuf::from("<bytes>")
}
