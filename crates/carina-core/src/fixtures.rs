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

/// The project venv's python (`make venv`) when it can import `module`, else an error saying
/// how to get it: the tests that read results back with Python tools fail with it, never skip.
pub fn venv_python_with(module: &str) -> Result<PathBuf, String> {
    let py = workspace_root().join(".venv/bin/python");
    let ok = py.exists()
        && std::process::Command::new(&py)
            .args(["-c", &format!("import {module}")])
            .status()
            .is_ok_and(|s| s.success());
    if ok {
        Ok(py)
    } else {
        Err(format!(
            "{} with `{module}` importable is needed: run `make venv` (it installs \
             requirements-dev.txt)",
            py.display()
        ))
    }
}
