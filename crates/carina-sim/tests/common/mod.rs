//! Shared helpers of the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use carina_core::scene::Scene;
use std::path::PathBuf;

/// A shipped scene by name (`model_1`).
pub fn scene(name: &str) -> Scene {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml"));
    Scene::load(&p).unwrap()
}
