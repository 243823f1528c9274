//! Criterion benches of the surface fits on a 100 000-point analytic trachea cloud.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use carina_core::nalgebra::Point3;
use carina_surface::synthetic::SyntheticTrachea;
use carina_surface::{FitOptions, Robust, SurfaceModel, fit};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn cloud() -> Vec<Point3<f64>> {
    let c = SyntheticTrachea {
        spacing_m: 0.000_105,
        ..SyntheticTrachea::default()
    }
    .generate();
    c.points_m.into_iter().take(100_000).collect()
}

fn bench(c: &mut Criterion) {
    let pts = cloud();
    for name in ["poly55", "poly1010"] {
        let m = SurfaceModel::parse(name).unwrap();
        c.bench_function(&format!("fit {name} 100k"), |b| {
            b.iter(|| fit(black_box(&pts), m, &FitOptions::default()).unwrap())
        });
    }
    let m = SurfaceModel::parse("poly55").unwrap();
    c.bench_function("fit poly55 100k robust tukey", |b| {
        b.iter(|| {
            fit(
                black_box(&pts),
                m,
                &FitOptions {
                    robust: Some(Robust::tukey()),
                },
            )
            .unwrap()
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
