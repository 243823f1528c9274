//! Rust vs numpy on the same 100 000-point cloud: median fit time and coefficient agreement.
//!
//! `cargo bench -p carina-surface --bench numpy_compare` writes the cloud as `.npy`, times the
//! Rust fits (one thread), runs `benches/numpy_lstsq.py` with the project venv's Python
//! (`$CARINA_PYTHON`, else `<workspace>/.venv/bin/python`; BLAS pinned to one thread) and prints
//! the speed ratio. Without numpy it says so and reports the Rust side only.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_core::nalgebra::Point3;
use carina_surface::synthetic::SyntheticTrachea;
use carina_surface::{FitOptions, Robust, SurfaceModel, fit};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const N: usize = 100_000;
const REPEATS: usize = 31;

fn cloud() -> Vec<Point3<f64>> {
    let c = SyntheticTrachea {
        spacing_m: 0.000_105,
        ..SyntheticTrachea::default()
    }
    .generate();
    let pts: Vec<Point3<f64>> = c.points_m.into_iter().take(N).collect();
    assert_eq!(pts.len(), N, "generator gave too few points");
    pts
}

fn write_npy(path: &Path, pts: &[Point3<f64>]) {
    let mut header = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, 3), }}",
        pts.len()
    );
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    b.extend_from_slice(header.as_bytes());
    for p in pts {
        for v in [p.x, p.y, p.z] {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, b).unwrap();
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn python() -> PathBuf {
    if let Ok(p) = std::env::var("CARINA_PYTHON") {
        return PathBuf::from(p);
    }
    carina_core::fixtures::workspace_root().join(".venv/bin/python")
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing: then just smoke-run.
    let full = std::env::args().any(|a| a == "--bench");
    let pts = cloud();
    let models: Vec<SurfaceModel> = ["poly55", "poly11", "poly33", "poly1010"]
        .iter()
        .map(|m| SurfaceModel::parse(m).unwrap())
        .collect();
    let repeats = if full { REPEATS } else { 3 };
    println!(
        "cloud: {} points (analytic trachea half-pipe with hole, sigma 0.2 mm), {repeats} repeats, one thread",
        pts.len()
    );
    let mut rust = Vec::new();
    for &m in &models {
        let mut t = Vec::new();
        let mut f = None;
        for _ in 0..repeats {
            let t0 = Instant::now();
            let r = fit(&pts, m, &FitOptions::default()).unwrap();
            t.push(t0.elapsed().as_secs_f64());
            f = Some(r);
        }
        let f = f.unwrap();
        println!(
            "rust  {m:>8}: median {:8.3} ms  RMSE {:.4} mm",
            median(t.clone()) * 1e3,
            f.fit_rmse_m * 1e3
        );
        rust.push((m, median(t), f));
    }
    let mut t = Vec::new();
    for _ in 0..repeats.min(9) {
        let t0 = Instant::now();
        let _ = fit(
            &pts,
            models[0],
            &FitOptions {
                robust: Some(Robust::tukey()),
            },
        )
        .unwrap();
        t.push(t0.elapsed().as_secs_f64());
    }
    println!(
        "rust  poly55 robust (Tukey IRLS): median {:.3} ms",
        median(t) * 1e3
    );

    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("cloud.npy");
    write_npy(&npy, &pts);
    let spec = dir.path().join("spec.json");
    let ms: Vec<String> = models
        .iter()
        .map(|m| {
            let e: Vec<String> = m
                .monomials()
                .iter()
                .map(|(i, j)| format!("[{i},{j}]"))
                .collect();
            format!("{{\"name\":\"{m}\",\"exponents\":[{}]}}", e.join(","))
        })
        .collect();
    std::fs::write(
        &spec,
        format!("{{\"repeats\":{repeats},\"models\":[{}]}}", ms.join(",")),
    )
    .unwrap();
    let py = python();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/numpy_lstsq.py");
    let out = Command::new(&py)
        .arg(&script)
        .arg(&npy)
        .arg(&spec)
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("OMP_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .output();
    let out = match out {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            println!(
                "numpy baseline NOT RUN: {} failed ({}); install it with `python3 -m venv .venv && .venv/bin/pip install numpy` \
                 at the workspace root. Reporting the Rust side only; no ratio.",
                py.display(),
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            );
            return;
        }
        Err(e) => {
            println!(
                "numpy baseline NOT RUN: cannot start {} ({e}); install it with `python3 -m venv .venv && .venv/bin/pip install numpy` \
                 at the workspace root. Reporting the Rust side only; no ratio.",
                py.display()
            );
            return;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let v = parse_json(&text);
    println!(
        "numpy {} (OPENBLAS_NUM_THREADS=1), numpy.linalg.lstsq on the same cloud:",
        v.numpy
    );
    for ((m, rt, f), (name, total, lstsq, coef)) in rust.iter().zip(&v.models) {
        assert_eq!(&m.name(), name);
        let ours = f.normalized_coefficients();
        let scale = coef.iter().fold(0.0f64, |a, c| a.max(c.abs()));
        let diff = ours
            .iter()
            .zip(coef)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
            / scale;
        println!(
            "{m:>8}: numpy {:8.3} ms (lstsq alone {:8.3} ms)  rust {:7.3} ms  speed-up {:6.1}x (vs lstsq alone {:6.1}x)  \
             max coefficient diff {diff:.1e} (relative to the largest)",
            total * 1e3,
            lstsq * 1e3,
            rt * 1e3,
            total / rt,
            lstsq / rt
        );
        assert!(
            diff < 1e-8,
            "{m}: coefficients differ from numpy by {diff:e}"
        );
    }
}

struct NumpyOut {
    numpy: String,
    models: Vec<(String, f64, f64, Vec<f64>)>,
}

/// Minimal parser for the script's fixed JSON shape (no serde dependency in this crate).
fn parse_json(s: &str) -> NumpyOut {
    let field = |obj: &str, key: &str| -> String {
        let k = format!("\"{key}\": ");
        let i = obj.find(&k).unwrap_or_else(|| panic!("no {key} in {obj}")) + k.len();
        let rest = &obj[i..];
        let end = if rest.starts_with('[') {
            rest.find(']').unwrap() + 1
        } else {
            rest.find([',', '}']).unwrap()
        };
        rest[..end].trim().trim_matches('"').to_string()
    };
    let numpy = field(s, "numpy");
    let mut models = Vec::new();
    for chunk in s.split("{\"name\": ").skip(1) {
        let obj = format!("{{\"name\": {chunk}");
        let coef: Vec<f64> = field(&obj, "coefficients")
            .trim_matches(['[', ']'])
            .split(',')
            .map(|t| t.trim().parse().unwrap())
            .collect();
        models.push((
            field(&obj, "name"),
            field(&obj, "median_s").parse().unwrap(),
            field(&obj, "lstsq_median_s").parse().unwrap(),
            coef,
        ));
    }
    NumpyOut { numpy, models }
}
