//! Shared helpers of the integration tests.
#![allow(dead_code)]

use carina_kinematics::ArmModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// The repository's `urdf/` folder.
pub fn urdf_dir() -> PathBuf {
    carina_core::fixtures::urdf_dir()
}

pub fn ur10e() -> ArmModel {
    ArmModel::ur10e_from_urdf(urdf_dir().join("ur10e.urdf"), None).unwrap()
}

pub fn ur5() -> ArmModel {
    ArmModel::ur5_from_urdf(urdf_dir().join("ur5.urdf"), None).unwrap()
}

pub fn ur10e_with_cautery() -> ArmModel {
    ArmModel::ur10e_from_urdf(
        urdf_dir().join("ur10e.urdf"),
        Some(&urdf_dir().join("cautery_tool.urdf")),
    )
    .unwrap()
}

/// Uniform random joints within the arm's limits.
pub fn random_q(rng: &mut ChaCha8Rng, arm: &ArmModel) -> [f64; 6] {
    let l = arm.limits();
    std::array::from_fn(|i| rng.random_range(l.lower_rad[i]..l.upper_rad[i]))
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Largest |a_i − b_i| modulo 2π.
pub fn max_angle_diff(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| carina_kinematics::ur_ik::wrap_to_pi(x - y).abs())
        .fold(0.0, f64::max)
}
