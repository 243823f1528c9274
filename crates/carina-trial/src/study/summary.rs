//! `study_summary.json` and `study_summary.md`: the success rate, percentiles of every metric
//! and the worst cases with their seeds, computed from the rows alone (so a merged study
//! summarizes exactly as the unsplit one).

use super::row::{Row, SUCCESS_RULE};
use serde::Serialize;
use std::fmt::Write as _;

/// The metrics summarized, in order, with a short description.
pub const METRICS: &[(&str, &str)] = &[
    (
        "tumor_volume_removed_pct",
        "removal, paper-style: all tissue removed / tumor (%)",
    ),
    ("tumor_only_removed_pct", "tumor removed / tumor (%)"),
    (
        "planned_tumor_removal_pct",
        "tumor the plan removes, replayed exactly on the true tissue (%)",
    ),
    (
        "resectable_tumor_removed_pct",
        "removed of the tumor above the goal surface (%)",
    ),
    (
        "achieved_minus_planned_pp",
        "tumor-only minus planned removal (pp)",
    ),
    ("healthy_volume_removed_mm3", "healthy tissue removed (mm³)"),
    ("lumen_reopening_pct", "lumen reopened (% of nominal)"),
    (
        "cut_surface_rmse_mm",
        "cut surface vs goal surface RMSE (mm)",
    ),
    ("min_wall_thickness_mm", "thinnest remaining wall (mm)"),
    ("wall_thinning_mm", "nominal minus thinnest wall (mm)"),
    ("max_path_error_mm", "worst tip distance from the path (mm)"),
    ("tool_offset_mm", "tip offset the tool check measured (mm)"),
    (
        "tool_offset_error_mm",
        "tool check: measured minus true tip offset (mm)",
    ),
    (
        "executed_cut_rmse_max_mm",
        "worst re-imaged cut vs its planned kerf surface, RMSE (mm)",
    ),
    ("interventions", "supervisor interventions"),
    ("cuts", "cuts made"),
    ("sim_time_s", "simulated procedure time (s)"),
];

/// A metric's value in a row (the derived `achieved_minus_planned_pp` included).
pub fn metric(row: &Row, name: &str) -> Option<f64> {
    match name {
        "achieved_minus_planned_pp" => {
            Some(row.num("tumor_only_removed_pct")? - row.num("planned_tumor_removal_pct")?)
        }
        _ => row.num(name),
    }
}

/// Percentiles of one metric over the runs that have it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Metric (a `study.csv` column, or derived from two).
    pub metric: String,
    /// What it is.
    pub description: String,
    /// Runs with a value.
    pub n: usize,
    /// Smallest.
    pub min: f64,
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

/// The `q`-quantile (0..=1) of sorted values, linear between order statistics.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

impl Stats {
    fn of(metric: &str, description: &str, rows: &[Row]) -> Option<Stats> {
        let mut v: Vec<f64> = rows
            .iter()
            .filter_map(|r| self::metric(r, metric))
            .collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let r3 = |x: f64| (x * 1e3).round() / 1e3;
        Some(Stats {
            metric: metric.into(),
            description: description.into(),
            n: v.len(),
            min: v[0],
            p5: r3(quantile(&v, 0.05)),
            p50: r3(quantile(&v, 0.5)),
            p95: r3(quantile(&v, 0.95)),
            max: v[v.len() - 1],
            mean: r3(v.iter().sum::<f64>() / v.len() as f64),
        })
    }
}

/// One of the worst runs by some criterion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worst {
    /// Why it is listed.
    pub criterion: String,
    /// Model index.
    pub index: usize,
    /// The scene's seed.
    pub seed: String,
    /// The scene's name.
    pub name: String,
    /// The value that put it here (empty for a failure).
    pub value: String,
    /// How it ended, and the detail of a failure.
    pub ended: String,
    /// The scene file that re-runs it.
    pub scene_file: String,
}

/// The study's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudySummary {
    /// Models in the study.
    pub models: usize,
    /// Runs that ran to their end (all cuts or the tumor came off).
    pub completed: usize,
    /// Runs that faulted (a collision, a limit, a refused plan mid-run).
    pub faulted: usize,
    /// Runs that stopped on the supervisor.
    pub stopped: usize,
    /// Runs that could not run (an error or a panic).
    pub failed_to_run: usize,
    /// Runs that perforated the wall.
    pub perforated: usize,
    /// Successful runs (see `success_rule`).
    pub successes: usize,
    /// `successes / models` (%).
    pub success_rate_pct: f64,
    /// What counts as a success.
    pub success_rule: String,
    /// Percentiles per metric (over the runs that have the metric).
    pub metrics: Vec<Stats>,
    /// The worst runs, with what re-runs each.
    pub worst: Vec<Worst>,
}

/// How many runs each "worst" list names.
const WORST_N: usize = 5;

fn worst_by(rows: &[Row], metric: &str, lowest: bool, criterion: &str) -> Vec<Worst> {
    let mut v: Vec<(f64, &Row)> = rows
        .iter()
        .filter_map(|r| self::metric(r, metric).map(|x| (x, r)))
        .collect();
    v.sort_by(|a, b| {
        let o = a.0.total_cmp(&b.0);
        (if lowest { o } else { o.reverse() }).then(a.1.index().cmp(&b.1.index()))
    });
    v.into_iter()
        .take(WORST_N)
        .map(|(x, r)| worst(r, criterion, format!("{x:.3}")))
        .collect()
}

fn worst(r: &Row, criterion: &str, value: String) -> Worst {
    let detail = r.get("detail");
    Worst {
        criterion: criterion.into(),
        index: r.index(),
        seed: r.get("seed").into(),
        name: r.get("name").into(),
        value,
        ended: if detail.is_empty() {
            r.get("ended").into()
        } else {
            format!("{}: {detail}", r.get("ended"))
        },
        scene_file: r.get("scene_file").into(),
    }
}

impl StudySummary {
    /// The summary of `rows` (in index order).
    pub fn of(rows: &[Row]) -> StudySummary {
        let count = |p: &dyn Fn(&Row) -> bool| rows.iter().filter(|r| p(r)).count();
        let successes = count(&|r| r.flag("success"));
        let metrics = METRICS
            .iter()
            .filter_map(|(m, d)| Stats::of(m, d, rows))
            .collect();
        let mut worst: Vec<Worst> = rows
            .iter()
            .filter(|r| !r.flag("completed") || r.flag("perforated"))
            .take(4 * WORST_N)
            .map(|r| {
                let what = if r.flag("completed") {
                    "perforated"
                } else {
                    "did not complete"
                };
                worst(r, what, String::new())
            })
            .collect();
        worst.extend(worst_by(
            rows,
            "tumor_only_removed_pct",
            true,
            "least tumor removed (%)",
        ));
        if rows
            .iter()
            .any(|r| r.num("resectable_tumor_removed_pct").is_some())
        {
            worst.extend(worst_by(
                rows,
                "resectable_tumor_removed_pct",
                true,
                "least resectable tumor removed (%)",
            ));
        }
        worst.extend(worst_by(
            rows,
            "min_wall_thickness_mm",
            true,
            "thinnest remaining wall (mm)",
        ));
        worst.extend(worst_by(
            rows,
            "cut_surface_rmse_mm",
            false,
            "largest cut-surface RMSE (mm)",
        ));
        StudySummary {
            models: rows.len(),
            completed: count(&|r| r.flag("completed")),
            faulted: count(&|r| r.flag("faulted")),
            stopped: count(&|r| r.get("ended") == "stopped"),
            failed_to_run: count(&|r| matches!(r.get("ended"), "error" | "panicked")),
            perforated: count(&|r| r.flag("perforated")),
            successes,
            success_rate_pct: if rows.is_empty() {
                0.0
            } else {
                (1e3 * successes as f64 / rows.len() as f64).round() / 10.0
            },
            success_rule: SUCCESS_RULE.into(),
            metrics,
            worst,
        }
    }

    /// The Markdown page: the headline, the percentile table, the worst cases (each with the
    /// `carina trial` command, plus `trial_flags`, that re-runs it from the study folder) and
    /// the plots.
    pub fn markdown(&self, title: &str, trial_flags: &str, plots: &[String]) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# {title}\n");
        let _ = writeln!(
            s,
            "{} models: {} completed, {} faulted, {} stopped, {} failed to run; {} perforated.\n",
            self.models,
            self.completed,
            self.faulted,
            self.stopped,
            self.failed_to_run,
            self.perforated
        );
        let _ = writeln!(
            s,
            "**Success rate {:.1} %** ({} of {}; success = {}).\n",
            self.success_rate_pct, self.successes, self.models, self.success_rule
        );
        let _ = writeln!(s, "| metric | n | p5 | p50 | p95 | min | max | mean |");
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|");
        for m in &self.metrics {
            let _ = writeln!(
                s,
                "| {} (`{}`) | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                m.description, m.metric, m.n, m.p5, m.p50, m.p95, m.min, m.max, m.mean
            );
        }
        if !self.worst.is_empty() {
            let _ = writeln!(s, "\n## Worst cases\n");
            let _ = writeln!(s, "| why | index | seed | value | ended | re-run |");
            let _ = writeln!(s, "|---|---:|---:|---:|---|---|");
            for w in &self.worst {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | `carina trial {}{trial_flags}` |",
                    w.criterion,
                    w.index,
                    w.seed,
                    w.value,
                    w.ended.replace('|', "/"),
                    w.scene_file
                );
            }
        }
        if !plots.is_empty() {
            let _ = writeln!(s, "\n## Plots\n");
            for p in plots {
                let _ = writeln!(s, "![{p}]({p})");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert!((quantile(&v, 0.05) - 1.2).abs() < 1e-12);
        assert!((quantile(&[7.0], 0.95) - 7.0).abs() < 1e-12);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
