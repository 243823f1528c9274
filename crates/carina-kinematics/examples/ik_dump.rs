//! Dumps seeded random joint vectors, Carina's FK of them and all of Carina's IK solutions, one
//! line per sample, for `tests/oracle_ur_analytic_ik.py`:
//! `cargo run -p carina-kinematics --example ik_dump -- ur10e 2000 > ur10e.txt`
//!
//! Line format: `q(6) T(16, row-major base_from_flange) n solutions(6 n)`, whitespace-separated.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_kinematics::ArmModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = args.get(1).map_or("ur10e", String::as_str);
    let n: usize = args.get(2).map_or(1000, |s| s.parse().unwrap());
    let dir = carina_core::fixtures::urdf_dir();
    let arm = match model {
        "ur5" => ArmModel::ur5_from_urdf(dir.join("ur5.urdf"), None).unwrap(),
        _ => ArmModel::ur10e_from_urdf(dir.join("ur10e.urdf"), None).unwrap(),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let l = arm.limits().clone();
    for _ in 0..n {
        let q: [f64; 6] = std::array::from_fn(|i| rng.random_range(l.lower_rad[i]..l.upper_rad[i]));
        let t = arm.fk_flange(&q).to_homogeneous();
        let sols = arm.ik_all_flange(&arm.fk_flange(&q));
        let mut line: Vec<String> = q.iter().map(|v| format!("{v:.17e}")).collect();
        line.extend(t.transpose().iter().map(|v| format!("{v:.17e}")));
        line.push(sols.len().to_string());
        line.extend(sols.iter().flatten().map(|v| format!("{v:.17e}")));
        println!("{}", line.join(" "));
    }
}
