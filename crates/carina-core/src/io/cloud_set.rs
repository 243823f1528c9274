//! A set of point-cloud files named on a command line: files, or folders of `.pcd` / `.ply`.

use super::{ReadOptions, parse_err, read_point_cloud_with};
use crate::{CoreError, PointCloud, Result};
use std::path::{Path, PathBuf};

/// The cloud files of `paths`: each file as given, each folder's `.pcd` and `.ply` files
/// (any case) sorted by name. A folder holding none is an error naming it.
pub fn cloud_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if !p.is_dir() {
            out.push(p.clone());
            continue;
        }
        let mut found: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|source| CoreError::Io {
                path: p.clone(),
                source,
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|f| {
                f.extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| e.eq_ignore_ascii_case("pcd") || e.eq_ignore_ascii_case("ply"))
            })
            .collect();
        found.sort();
        if found.is_empty() {
            return Err(parse_err(p, "folder", "holds no .pcd or .ply file"));
        }
        out.extend(found);
    }
    Ok(out)
}

/// Reads every cloud of [`cloud_files`]`(paths)`, each named by its file stem.
pub fn read_cloud_set(paths: &[PathBuf], opts: &ReadOptions) -> Result<Vec<(String, PointCloud)>> {
    cloud_files(paths)?
        .iter()
        .map(|f| Ok((stem(f), read_point_cloud_with(f, opts)?)))
        .collect()
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}
