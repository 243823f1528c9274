//! Where a URDF `<mesh filename>` is on disk: `package://`, `file://`, absolute or relative.

use std::path::{Path, PathBuf};

/// The environment variable read as the fallback package search path (as ROS does).
pub const ROS_PACKAGE_PATH: &str = "ROS_PACKAGE_PATH";

/// The directories searched for `package://pkg/…` mesh references.
///
/// A directory `d` of the list provides package `pkg` when `d/pkg` is a directory (`d` holds
/// packages, as a `ROS_PACKAGE_PATH` entry does) or when `d` itself is named `pkg` (`d` is
/// the package). The first directory, in list order, in which the file exists wins. There is
/// no recursive crawl below a directory (rospack's): name the directory that holds the
/// package.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MeshSearch {
    /// The directories, in search order.
    pub package_dirs: Vec<PathBuf>,
}

impl MeshSearch {
    /// Searches `package_dirs`, then the entries of `ROS_PACKAGE_PATH` (when set), in order.
    pub fn with_ros_package_path(package_dirs: Vec<PathBuf>) -> Self {
        let mut dirs = package_dirs;
        if let Some(v) = std::env::var_os(ROS_PACKAGE_PATH) {
            dirs.extend(std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()));
        }
        Self { package_dirs: dirs }
    }

    /// The file a `<mesh filename>` of the URDF at `urdf_path` names: `package://pkg/rel`
    /// through [`Self::package_dirs`], `file:///abs`, an absolute path, or a path relative to
    /// the URDF's own directory. `Err` says why not (and, for `package://`, every path tried).
    pub fn resolve(&self, filename: &str, urdf_path: &Path) -> Result<PathBuf, String> {
        let urdf_dir = urdf_path.parent().unwrap_or(Path::new("."));
        if let Some(rest) = filename.strip_prefix("package://") {
            return self.resolve_package(rest);
        }
        let plain = match filename.strip_prefix("file://") {
            Some(rest) => rest,
            None if filename.contains("://") => {
                return Err("unsupported URL scheme (package://, file:// or a path)".into());
            }
            None => filename,
        };
        if plain.is_empty() {
            return Err("empty file name".into());
        }
        let p = Path::new(plain);
        let file = if p.is_absolute() {
            p.to_path_buf()
        } else {
            urdf_dir.join(p)
        };
        if file.is_file() {
            Ok(file)
        } else {
            Err(format!("file {} does not exist", file.display()))
        }
    }

    fn resolve_package(&self, rest: &str) -> Result<PathBuf, String> {
        let Some((pkg, rel)) = rest.split_once('/') else {
            return Err(
                "a package:// reference needs a package and a path (package://pkg/path)".into(),
            );
        };
        if pkg.is_empty() || rel.is_empty() {
            return Err(
                "a package:// reference needs a package and a path (package://pkg/path)".into(),
            );
        }
        if self.package_dirs.is_empty() {
            return Err(format!(
                "package `{pkg}` cannot be found: no mesh search path (the scene's \
                 robots.mesh_search_path, or {ROS_PACKAGE_PATH})"
            ));
        }
        let mut tried = Vec::new();
        for d in &self.package_dirs {
            let mut candidates = vec![d.join(pkg).join(rel)];
            if d.file_name().is_some_and(|n| n == pkg) {
                candidates.push(d.join(rel));
            }
            for c in candidates {
                if c.is_file() {
                    return Ok(c);
                }
                tried.push(c.display().to_string());
            }
        }
        Err(format!(
            "package `{pkg}`: not found in the mesh search path (tried {})",
            tried.join(", ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("ws/my_pkg/meshes")).unwrap();
        std::fs::write(d.path().join("ws/my_pkg/meshes/a.stl"), b"x").unwrap();
        std::fs::create_dir_all(d.path().join("urdf/meshes")).unwrap();
        std::fs::write(d.path().join("urdf/meshes/b.obj"), b"x").unwrap();
        d
    }

    #[test]
    fn package_urls_resolve_in_a_dir_holding_the_package_or_being_it() {
        let d = tree();
        let urdf = d.path().join("urdf/robot.urdf");
        let want = d.path().join("ws/my_pkg/meshes/a.stl");
        for dir in [d.path().join("ws"), d.path().join("ws/my_pkg")] {
            let s = MeshSearch {
                package_dirs: vec![d.path().join("nowhere"), dir],
            };
            assert_eq!(
                s.resolve("package://my_pkg/meshes/a.stl", &urdf).unwrap(),
                want
            );
        }
    }

    #[test]
    fn a_missing_package_file_names_every_path_tried() {
        let d = tree();
        let urdf = d.path().join("urdf/robot.urdf");
        let s = MeshSearch {
            package_dirs: vec![d.path().join("ws"), d.path().join("other")],
        };
        let e = s
            .resolve("package://my_pkg/meshes/gone.stl", &urdf)
            .unwrap_err();
        assert!(e.contains("package `my_pkg`"), "{e}");
        for tried in ["ws/my_pkg/meshes/gone.stl", "other/my_pkg/meshes/gone.stl"] {
            assert!(e.contains(tried), "{e}");
        }
        let none = MeshSearch::default().resolve("package://my_pkg/meshes/a.stl", &urdf);
        assert!(none.unwrap_err().contains("no mesh search path"));
    }

    #[test]
    fn relative_absolute_and_file_urls_resolve() {
        let d = tree();
        let urdf = d.path().join("urdf/robot.urdf");
        let s = MeshSearch::default();
        let want = d.path().join("urdf/meshes/b.obj");
        assert_eq!(s.resolve("meshes/b.obj", &urdf).unwrap(), want);
        let abs = want.display().to_string();
        assert_eq!(s.resolve(&abs, &urdf).unwrap(), want);
        assert_eq!(s.resolve(&format!("file://{abs}"), &urdf).unwrap(), want);
        let e = s.resolve("meshes/c.obj", &urdf).unwrap_err();
        assert!(
            e.contains("urdf/meshes/c.obj") && e.contains("does not exist"),
            "{e}"
        );
        assert!(
            s.resolve("http://x/y.stl", &urdf)
                .unwrap_err()
                .contains("scheme")
        );
    }
}
