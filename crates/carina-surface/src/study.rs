//! The degree/time study: fit every model to every cloud, time it, find the Pareto front of
//! (fit time, RMSE) and choose a model.
//!
//! Per model the study averages over clouds the RMSE and the median-of-repeats fit time. A
//! model is on the front when no other model is at least as fast *and* at least as accurate
//! (one of them strictly). The choice is the fastest front model whose mean RMSE is within
//! `rmse_tolerance` (default 5 %) of the lowest mean RMSE of any model: past it, more
//! coefficients buy less than the tolerance (the paper's "RMSE stabilises past poly55").
//! Times are measurements, so the front may differ between machines and runs; the RMSEs are
//! deterministic.

use crate::fit::{FitOptions, fit_in_context};
use crate::robust::Robust;
use crate::{Result, SurfaceError, SurfaceModel};
use carina_core::PointCloud;
use nalgebra::Point3;
use std::time::Instant;

/// Study settings.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// Fits per (cloud, model); the median time is kept.
    pub repeats: usize,
    /// Robust fitting for every fit (None: least squares).
    pub robust: Option<Robust>,
    /// Relative RMSE tolerance of the choice rule.
    pub rmse_tolerance: f64,
}

impl Default for StudyOptions {
    fn default() -> Self {
        Self {
            repeats: 5,
            robust: None,
            rmse_tolerance: 0.05,
        }
    }
}

/// One (cloud, model) measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRow {
    /// Cloud name.
    pub cloud: String,
    /// Model.
    pub model: SurfaceModel,
    /// Valid points fitted.
    pub n_points: usize,
    /// RMSE of the fit over its (inlier) points (m); NaN when the fit failed.
    pub rmse_m: f64,
    /// Median fit time over the repeats (s); NaN when the fit failed.
    pub fit_time_s: f64,
    /// Why the fit failed, if it did.
    pub error: Option<String>,
}

/// Per-model aggregate over the clouds.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSummary {
    /// Model.
    pub model: SurfaceModel,
    /// Its coefficient count.
    pub n_coefficients: usize,
    /// Mean RMSE over the clouds (m); NaN if any fit failed.
    pub mean_rmse_m: f64,
    /// Mean of the per-cloud median fit times (s); NaN if any fit failed.
    pub mean_fit_time_s: f64,
    /// On the Pareto front of (time, RMSE).
    pub on_front: bool,
}

/// The chosen model and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// Index into [`StudyResult::models`].
    pub index: usize,
    /// The model.
    pub model: SurfaceModel,
    /// A sentence giving the reason.
    pub reason: String,
}

/// Everything the study measured.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyResult {
    /// One row per (cloud, model), clouds outer.
    pub rows: Vec<StudyRow>,
    /// One summary per model, in the order given.
    pub models: Vec<ModelSummary>,
    /// Indices into `models` of the front, fastest first.
    pub front: Vec<usize>,
    /// The chosen model (None when no model fitted every cloud).
    pub choice: Option<Choice>,
}

/// Runs the study with default options except `repeats`; clouds are named `cloud0`, `cloud1`, ….
pub fn fit_study(
    clouds: &[PointCloud],
    models: &[SurfaceModel],
    repeats: usize,
) -> Result<StudyResult> {
    let named: Vec<(String, &PointCloud)> = clouds
        .iter()
        .enumerate()
        .map(|(i, c)| (format!("cloud{i}"), c))
        .collect();
    fit_study_named(
        &named,
        models,
        &StudyOptions {
            repeats,
            ..StudyOptions::default()
        },
    )
}

/// Runs the study on named clouds.
pub fn fit_study_named(
    clouds: &[(String, &PointCloud)],
    models: &[SurfaceModel],
    opts: &StudyOptions,
) -> Result<StudyResult> {
    if opts.repeats == 0 {
        return Err(SurfaceError::InvalidOption {
            field: "repeats".into(),
            message: "must be at least 1".into(),
        });
    }
    if clouds.is_empty() || models.is_empty() {
        return Err(SurfaceError::InvalidOption {
            field: "clouds/models".into(),
            message: "the study needs at least one cloud and one model".into(),
        });
    }
    if !(opts.rmse_tolerance >= 0.0) {
        return Err(SurfaceError::InvalidOption {
            field: "rmse_tolerance".into(),
            message: "must be >= 0".into(),
        });
    }
    let fo = FitOptions {
        robust: opts.robust,
    };
    let mut rows = Vec::with_capacity(clouds.len() * models.len());
    for (name, cloud) in clouds {
        let pts: Vec<Point3<f64>> = cloud.valid_points().copied().collect();
        for &model in models {
            let mut times = Vec::with_capacity(opts.repeats);
            let mut last = None;
            for _ in 0..opts.repeats {
                let t0 = Instant::now();
                let r = fit_in_context(&pts, model, &fo, name);
                times.push(t0.elapsed().as_secs_f64());
                last = Some(r);
            }
            times.sort_by(f64::total_cmp);
            let (rmse_m, fit_time_s, error) = match last {
                Some(Ok(f)) => (f.fit_rmse_m, times[times.len() / 2], None),
                Some(Err(e)) => (f64::NAN, f64::NAN, Some(e.to_string())),
                None => (f64::NAN, f64::NAN, Some("not run".into())),
            };
            rows.push(StudyRow {
                cloud: name.clone(),
                model,
                n_points: pts.len(),
                rmse_m,
                fit_time_s,
                error,
            });
        }
    }
    let mut summaries: Vec<ModelSummary> = models
        .iter()
        .enumerate()
        .map(|(k, &model)| {
            let mine: Vec<&StudyRow> = rows.iter().skip(k).step_by(models.len()).collect();
            let n = mine.len() as f64;
            ModelSummary {
                model,
                n_coefficients: model.n_coefficients(),
                mean_rmse_m: mine.iter().map(|r| r.rmse_m).sum::<f64>() / n,
                mean_fit_time_s: mine.iter().map(|r| r.fit_time_s).sum::<f64>() / n,
                on_front: false,
            }
        })
        .collect();
    let front = pareto_front(&summaries);
    for &i in &front {
        summaries[i].on_front = true;
    }
    let choice = choose(&summaries, &front, opts.rmse_tolerance);
    Ok(StudyResult {
        rows,
        models: summaries,
        front,
        choice,
    })
}

/// Indices of the non-dominated (time, RMSE) pairs among the finite ones, fastest first.
pub fn pareto_front(models: &[ModelSummary]) -> Vec<usize> {
    let ok = |m: &ModelSummary| m.mean_rmse_m.is_finite() && m.mean_fit_time_s.is_finite();
    let mut front: Vec<usize> = (0..models.len())
        .filter(|&i| ok(&models[i]))
        .filter(|&i| {
            let a = &models[i];
            !models.iter().any(|b| {
                ok(b)
                    && b.mean_fit_time_s <= a.mean_fit_time_s
                    && b.mean_rmse_m <= a.mean_rmse_m
                    && (b.mean_fit_time_s < a.mean_fit_time_s || b.mean_rmse_m < a.mean_rmse_m)
            })
        })
        .collect();
    front.sort_by(|&a, &b| {
        models[a]
            .mean_fit_time_s
            .total_cmp(&models[b].mean_fit_time_s)
            .then(a.cmp(&b))
    });
    front
}

fn choose(models: &[ModelSummary], front: &[usize], tol: f64) -> Option<Choice> {
    let best = front
        .iter()
        .copied()
        .min_by(|&a, &b| models[a].mean_rmse_m.total_cmp(&models[b].mean_rmse_m))?;
    let best_rmse = models[best].mean_rmse_m;
    let index = front
        .iter()
        .copied()
        .find(|&i| models[i].mean_rmse_m <= best_rmse * (1.0 + tol))?;
    let m = &models[index];
    let reason = format!(
        "{} is the fastest model on the time/RMSE Pareto front whose mean RMSE ({:.4} mm, {:.3} ms per fit) is within {:.0} % \
         of the best mean RMSE ({:.4} mm, {}); the {} front models beyond it cost up to {:.3} ms for at most {:.1} % less RMSE",
        m.model,
        m.mean_rmse_m * 1e3,
        m.mean_fit_time_s * 1e3,
        tol * 100.0,
        best_rmse * 1e3,
        models[best].model,
        front
            .iter()
            .filter(|&&i| models[i].mean_fit_time_s > m.mean_fit_time_s)
            .count(),
        front
            .iter()
            .map(|&i| models[i].mean_fit_time_s)
            .fold(m.mean_fit_time_s, f64::max)
            * 1e3,
        (1.0 - best_rmse / m.mean_rmse_m) * 100.0,
    );
    Some(Choice {
        index,
        model: m.model,
        reason,
    })
}

impl StudyResult {
    /// CSV: one row per (cloud, model) and one `mean` row per model (mm and ms).
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "cloud,model,n_coefficients,n_points,rmse_mm,fit_time_ms,on_pareto_front,chosen,error\n",
        );
        let chosen = self.choice.as_ref().map(|c| c.model);
        for r in &self.rows {
            let err = r
                .error
                .as_deref()
                .unwrap_or("")
                .replace([',', '\n', '"'], ";");
            s.push_str(&format!(
                "{},{},{},{},{:.6},{:.6},,,{}\n",
                r.cloud.replace(',', ";"),
                r.model,
                r.model.n_coefficients(),
                r.n_points,
                r.rmse_m * 1e3,
                r.fit_time_s * 1e3,
                err
            ));
        }
        for m in &self.models {
            s.push_str(&format!(
                "mean,{},{},,{:.6},{:.6},{},{},\n",
                m.model,
                m.n_coefficients,
                m.mean_rmse_m * 1e3,
                m.mean_fit_time_s * 1e3,
                m.on_front,
                chosen == Some(m.model)
            ));
        }
        s
    }

    /// Writes [`StudyResult::to_csv`] to `path`.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<()> {
        std::fs::write(path, self.to_csv()).map_err(|source| SurfaceError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Writes the scatter plot with the front highlighted (see [`crate::plot`]) to `path`.
    pub fn write_svg(&self, path: &std::path::Path) -> Result<()> {
        std::fs::write(path, crate::plot::study_svg(self)).map_err(|source| SurfaceError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}
