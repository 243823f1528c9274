//! Reading an STL (binary or ASCII), Wavefront OBJ or COLLADA (DAE) file into one triangle
//! mesh (mesh-loader), within a size bound.

use std::io::Read;
use std::path::Path;

/// Largest mesh file accepted (bytes): 64 MiB (a vendor arm's collision STL is ~1 MB).
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// A triangle mesh in the URDF element's frame, in metres (`<mesh scale>` applied).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshData {
    /// Vertex positions (m).
    pub vertices_m: Vec<[f64; 3]>,
    /// Triangles, as indices into [`Self::vertices_m`].
    pub triangles: Vec<[u32; 3]>,
}

/// Reads the mesh file `file` (format from its extension, else its first bytes) and scales
/// it by `scale` per axis. Every sub-mesh of the file is merged into one. `Err` says why the
/// file cannot be used: unreadable, too large, unknown format, malformed, no triangles, or a
/// vertex that is not finite. OBJ material libraries are not read (collision needs none).
pub fn load_mesh_file(file: &Path, scale: [f64; 3]) -> Result<MeshData, String> {
    let f = std::fs::File::open(file).map_err(|e| format!("cannot read: {e}"))?;
    let mut bytes = Vec::new();
    f.take(MAX_MESH_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > MAX_MESH_BYTES {
        return Err(format!(
            "file larger than {MAX_MESH_BYTES} bytes (MAX_MESH_BYTES)"
        ));
    }
    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
        return Err(format!(
            "<mesh scale> {scale:?} must be finite and non-zero"
        ));
    }
    let loader = mesh_loader::Loader::default()
        .custom_reader(|_| Err(std::io::Error::other("material files are not read")));
    let scene = loader
        .load_from_slice(&bytes, file)
        .map_err(|e| format!("not a readable STL, OBJ or COLLADA mesh: {e}"))?;
    let mut out = MeshData::default();
    for m in &scene.meshes {
        let base = out.vertices_m.len();
        let n = m.vertices.len();
        for v in &m.vertices {
            let p = [0, 1, 2].map(|i| f64::from(v[i]) * scale[i]);
            if !p.iter().all(|c| c.is_finite()) {
                return Err(format!(
                    "vertex {} is not finite: {v:?}",
                    out.vertices_m.len()
                ));
            }
            out.vertices_m.push(p);
        }
        for t in &m.faces {
            if t.iter().any(|&i| i as usize >= n) {
                return Err(format!(
                    "a triangle {t:?} indexes past the {n} vertices of its mesh"
                ));
            }
            let off = |i: u32| (base + i as usize) as u32;
            out.triangles.push([off(t[0]), off(t[1]), off(t[2])]);
        }
    }
    if out.triangles.is_empty() {
        return Err("the file holds no triangles".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit tetrahedron's faces (vertex indices, 1-based as OBJ writes them).
    const TET: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
    const FACES: [[usize; 3]; 4] = [[1, 3, 2], [1, 2, 4], [1, 4, 3], [2, 3, 4]];

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn ascii_stl() -> String {
        let mut s = String::from("solid tet\n");
        for f in FACES {
            s.push_str(" facet normal 0 0 0\n  outer loop\n");
            for i in f {
                let v = TET[i - 1];
                s.push_str(&format!("   vertex {} {} {}\n", v[0], v[1], v[2]));
            }
            s.push_str("  endloop\n endfacet\n");
        }
        s + "endsolid tet\n"
    }

    fn binary_stl() -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&(FACES.len() as u32).to_le_bytes());
        for f in FACES {
            b.extend_from_slice(&[0u8; 12]);
            for i in f {
                for c in TET[i - 1] {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
        b
    }

    fn max_abs(m: &MeshData, axis: usize) -> f64 {
        m.vertices_m
            .iter()
            .map(|v| v[axis].abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn binary_and_ascii_stl_load_scaled() {
        let d = tempfile::tempdir().unwrap();
        for p in [
            write(d.path(), "a.stl", ascii_stl().as_bytes()),
            write(d.path(), "b.stl", &binary_stl()),
        ] {
            let m = load_mesh_file(&p, [0.001, 0.002, 0.003]).unwrap();
            assert_eq!(m.triangles.len(), 4, "{}", p.display());
            assert!((max_abs(&m, 0) - 0.001).abs() < 1e-9);
            assert!((max_abs(&m, 2) - 0.003).abs() < 1e-9);
        }
    }

    #[test]
    fn obj_loads_and_its_material_library_is_not_read() {
        let d = tempfile::tempdir().unwrap();
        let mut s = String::from("mtllib /etc/passwd\no tet\n");
        for v in TET {
            s.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
        }
        for f in FACES {
            s.push_str(&format!("f {} {} {}\n", f[0], f[1], f[2]));
        }
        let m = load_mesh_file(&write(d.path(), "t.obj", s.as_bytes()), [1.0; 3]).unwrap();
        // mesh-loader writes each face's corners as vertices of their own.
        assert_eq!(m.triangles.len(), 4);
        assert!(
            m.triangles
                .iter()
                .flatten()
                .all(|&i| (i as usize) < m.vertices_m.len())
        );
        assert!((max_abs(&m, 2) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn collada_loads_with_its_unit() {
        let d = tempfile::tempdir().unwrap();
        let pos: Vec<String> = TET.iter().flatten().map(|c| c.to_string()).collect();
        let idx: Vec<String> = FACES
            .iter()
            .flatten()
            .map(|i| (i - 1).to_string())
            .collect();
        let dae = format!(
            r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
 <asset><unit meter="0.01" name="centimeter"/><up_axis>Z_UP</up_axis></asset>
 <library_geometries><geometry id="g"><mesh>
  <source id="p"><float_array id="pa" count="12">{}</float_array>
   <technique_common><accessor source="#pa" count="4" stride="3">
    <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
   </accessor></technique_common></source>
  <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
  <triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/><p>{}</p></triangles>
 </mesh></geometry></library_geometries>
 <library_visual_scenes><visual_scene id="s"><node id="n">
  <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
 <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##,
            pos.join(" "),
            idx.join(" ")
        );
        let m = load_mesh_file(&write(d.path(), "t.dae", dae.as_bytes()), [1.0; 3]).unwrap();
        assert_eq!(m.triangles.len(), 4);
        assert!((max_abs(&m, 1) - 0.01).abs() < 1e-7, "{m:?}");
    }

    #[test]
    fn a_broken_or_empty_mesh_is_an_error() {
        let d = tempfile::tempdir().unwrap();
        let e = load_mesh_file(&write(d.path(), "x.ply", b"ply\n"), [1.0; 3]).unwrap_err();
        assert!(e.contains("not a readable"), "{e}");
        let e = load_mesh_file(&write(d.path(), "e.obj", b"# nothing\n"), [1.0; 3]).unwrap_err();
        assert!(e.contains("no triangles"), "{e}");
        let e = load_mesh_file(&d.path().join("gone.stl"), [1.0; 3]).unwrap_err();
        assert!(e.contains("cannot read"), "{e}");
    }
}
