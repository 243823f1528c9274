//! The degree/time study on analytic trachea clouds: front, choice, CSV and SVG.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use carina_surface::synthetic::SyntheticTrachea;
use carina_surface::{
    ModelSummary, StudyOptions, SurfaceModel, fit_study, fit_study_named, pareto_front,
};

fn summary(name: &str, t: f64, e: f64) -> ModelSummary {
    let model = SurfaceModel::parse(name).unwrap();
    ModelSummary {
        model,
        n_coefficients: model.n_coefficients(),
        mean_rmse_m: e,
        mean_fit_time_s: t,
        on_front: false,
    }
}

#[test]
fn pareto_front_keeps_only_non_dominated_models() {
    let ms = vec![
        summary("poly11", 1.0, 10.0),
        summary("poly22", 2.0, 5.0),
        summary("poly33", 2.5, 6.0), // dominated by poly22
        summary("poly44", 4.0, 1.0),
        summary("poly55", 5.0, 1.0), // dominated by poly44 (same RMSE, slower)
        summary("poly66", 0.5, f64::NAN), // failed: excluded
    ];
    assert_eq!(pareto_front(&ms), vec![0, 1, 3]);
}

#[test]
fn study_on_synthetic_trachea_clouds() {
    let clouds: Vec<_> = [(1u64, 0.010, 0.007), (2, 0.0115, 0.009)]
        .iter()
        .map(|&(seed, r, hole)| {
            SyntheticTrachea {
                inner_radius_m: r,
                hole_radius_m: hole,
                spacing_m: 0.0008,
                seed,
                ..SyntheticTrachea::default()
            }
            .generate()
        })
        .collect();
    let models: Vec<SurfaceModel> = [
        "poly11", "poly22", "poly33", "poly44", "poly55", "poly77", "poly1010", "poly15",
    ]
    .iter()
    .map(|m| SurfaceModel::parse(m).unwrap())
    .collect();
    let r = fit_study(&clouds, &models, 3).unwrap();
    assert_eq!(r.rows.len(), 16);
    assert!(
        r.rows
            .iter()
            .all(|row| row.error.is_none() && row.rmse_m > 0.0 && row.fit_time_s > 0.0)
    );
    assert!(!r.front.is_empty());
    // Every model off the front is dominated by one on it; the front trades time for RMSE.
    for (i, m) in r.models.iter().enumerate() {
        assert_eq!(m.on_front, r.front.contains(&i));
        if !m.on_front {
            assert!(r.front.iter().any(|&f| {
                let b = &r.models[f];
                b.mean_fit_time_s <= m.mean_fit_time_s && b.mean_rmse_m <= m.mean_rmse_m
            }));
        }
    }
    for w in r.front.windows(2) {
        assert!(r.models[w[0]].mean_fit_time_s <= r.models[w[1]].mean_fit_time_s);
        assert!(r.models[w[0]].mean_rmse_m > r.models[w[1]].mean_rmse_m);
    }
    // RMSE falls with degree towards the 0.2 mm noise (the surface is not a polynomial).
    let rmse = |n: &str| {
        r.models
            .iter()
            .find(|m| m.model.name() == n)
            .unwrap()
            .mean_rmse_m
    };
    assert!(rmse("poly11") > rmse("poly33") && rmse("poly33") > rmse("poly55"));
    assert!(
        rmse("poly1010") > 0.18e-3 && rmse("poly1010") < 0.25e-3,
        "{}",
        rmse("poly1010")
    );
    let c = r.choice.as_ref().unwrap();
    assert!(r.front.contains(&c.index));
    let best = r
        .models
        .iter()
        .map(|m| m.mean_rmse_m)
        .fold(f64::INFINITY, f64::min);
    assert!(r.models[c.index].mean_rmse_m <= best * 1.05);
    println!("chosen {}: {}", c.model, c.reason);
    let csv = r.to_csv();
    assert_eq!(csv.lines().count(), 1 + 16 + 8);
    assert!(csv.lines().next().unwrap().starts_with("cloud,model,"));
    let dir = tempfile::tempdir().unwrap();
    r.write_csv(&dir.path().join("s.csv")).unwrap();
    r.write_svg(&dir.path().join("s.svg")).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("s.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for &f in &r.front {
        assert!(svg.contains(&format!(">{}</text>", r.models[f].model)));
    }
    assert!(svg.contains(&format!("chosen: {}", c.model)));
}

#[test]
fn study_reports_failed_fits_and_rejects_bad_options() {
    let tiny = SyntheticTrachea {
        spacing_m: 0.01,
        hole_radius_m: 0.0,
        ..SyntheticTrachea::default()
    }
    .generate();
    assert!(tiny.len() < 66);
    let models = [
        SurfaceModel::parse("poly11").unwrap(),
        SurfaceModel::parse("poly1010").unwrap(),
    ];
    let r = fit_study_named(&[("tiny".into(), &tiny)], &models, &StudyOptions::default()).unwrap();
    assert!(
        r.rows[1]
            .error
            .as_deref()
            .unwrap()
            .contains("cannot determine the 66 coefficients")
    );
    assert_eq!(r.front, vec![0]);
    assert!(fit_study(std::slice::from_ref(&tiny), &models, 0).is_err());
    assert!(fit_study(&[], &models, 1).is_err());
}
