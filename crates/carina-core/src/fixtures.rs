//! Where the repository's shipped files are, for the tests, examples and benches of every crate
//! (one place instead of a `../../scenes` join per test folder). The paths are those of the
//! workspace this crate was built in.

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped `urdf/` folder.
pub fn urdf_dir() -> PathBuf {
    workspace_root().join("urdf")
}

/// A shipped URDF by file name (`ur10e.urdf`).
pub fn urdf_path(file: &str) -> PathBuf {
    urdf_dir().join(file)
}

/// A shipped scene by name (`model_1` → `scenes/model_1.toml`).
pub fn scene_path(name: &str) -> PathBuf {
    workspace_root().join("scenes").join(format!("{name}.toml"))
}
