//! One `study.csv` row per model: who it is (index, seed, the drawn parameters) and how its
//! trial went (the paper's outcome metrics on the voxel ground truth).
//!
//! A row is kept as the text it is written as, so a study read back from disk (a shard, a
//! merge) summarizes to exactly what the run that wrote it summarized.

use super::sample::Params;
use crate::sim::SimTrial;

/// The columns of `study.csv`, in order. `planned_tumor_removal_pct` and
/// `resectable_tumor_removed_pct` are empty while the outcome does not report them.
pub const COLUMNS: &[&str] = &[
    "index",
    "name",
    "seed",
    "scene_file",
    "tumor_diameter_mm",
    "tumor_height_mm",
    "eccentricity",
    "lobes",
    "lobe_amplitude",
    "noise_amplitude",
    "inner_radius_mm",
    "wall_thickness_mm",
    "hole_radius_mm",
    "tilt_deg",
    "roll_deg",
    "pitch_deg",
    "shift_x_mm",
    "tumor_offset_y_mm",
    "ring_period_mm",
    "ring_relief_mm",
    "bend_per_m",
    "completed",
    "ended",
    "faulted",
    "perforated",
    "success",
    "cuts",
    "images",
    "interventions",
    "tumor_volume_removed_pct",
    "tumor_only_removed_pct",
    "planned_tumor_removal_pct",
    "resectable_tumor_removed_pct",
    "healthy_volume_removed_mm3",
    "lumen_reopening_pct",
    "cut_surface_rmse_mm",
    "min_wall_thickness_mm",
    "nominal_wall_thickness_mm",
    "wall_thinning_mm",
    "flap_detached",
    "max_path_error_mm",
    "tool_offset_mm",
    "tool_offset_error_mm",
    "executed_cut_rmse_max_mm",
    "executed_cut_flags",
    "sim_time_s",
    "wall_time_s",
    "detail",
];

/// The columns that change from run to run of the same study (the machine's timing).
pub const TIMING_COLUMNS: &[&str] = &["wall_time_s"];

/// What a run counts as a success: the paper's clinical success (Mudambi et al.: the lumen
/// reopened to over 50 % of the nominal diameter), reached without a fault and without
/// perforating the wall.
pub const SUCCESS_RULE: &str = "completed (no fault, not stopped), not perforated, lumen reopened > 50 % (the paper's clinical success)";

/// Who a model is, before its trial runs.
#[derive(Debug, Clone)]
pub struct Model {
    /// Index in the study (0-based); the shard and the seed derive from it.
    pub index: usize,
    /// The scene's name (also the run folder's).
    pub name: String,
    /// The scene's master seed.
    pub seed: u64,
    /// The scene file that re-runs it (relative to the study folder for random models).
    pub scene_file: String,
    /// The drawn tissue parameters.
    pub params: Params,
}

/// Why a trial gave no result.
#[derive(Debug, Clone)]
pub enum Failure {
    /// The trial could not start or write its results.
    Error(String),
    /// The trial panicked (a bug; the study goes on).
    Panic(String),
}

/// One row of `study.csv`, as text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Row {
    /// One cell per column of [`COLUMNS`].
    pub cells: Vec<String>,
}

fn pos(col: &str) -> Option<usize> {
    COLUMNS.iter().position(|c| *c == col)
}

impl Row {
    /// The cell of `col` ("" for an unknown column).
    pub fn get(&self, col: &str) -> &str {
        pos(col)
            .and_then(|i| self.cells.get(i))
            .map_or("", String::as_str)
    }

    /// The cell of `col` as a number, `None` when empty or not a number.
    pub fn num(&self, col: &str) -> Option<f64> {
        self.get(col).parse().ok()
    }

    /// True when the cell of `col` is `true`.
    pub fn flag(&self, col: &str) -> bool {
        self.get(col) == "true"
    }

    /// The model's index.
    pub fn index(&self) -> usize {
        self.get("index").parse().unwrap_or(usize::MAX)
    }

    /// The row with its timing columns blanked (to compare two runs of one study).
    pub fn without_timing(&self) -> Row {
        let mut r = self.clone();
        for c in TIMING_COLUMNS {
            if let Some(i) = pos(c) {
                r.cells[i].clear();
            }
        }
        r
    }

    /// The row of `model` whose trial gave `run` in `wall_s` seconds.
    pub fn of(model: &Model, run: std::result::Result<&SimTrial, &Failure>, wall_s: f64) -> Row {
        let p = &model.params;
        let mut cells: Vec<(&str, String)> = vec![
            ("index", model.index.to_string()),
            ("name", model.name.clone()),
            ("seed", model.seed.to_string()),
            ("scene_file", model.scene_file.clone()),
            ("tumor_diameter_mm", f(p.tumor_diameter_mm, 3)),
            ("tumor_height_mm", f(p.tumor_height_mm, 3)),
            ("eccentricity", f(p.eccentricity, 4)),
            ("lobes", p.lobes.to_string()),
            ("lobe_amplitude", f(p.lobe_amplitude, 4)),
            ("noise_amplitude", f(p.noise_amplitude, 4)),
            ("inner_radius_mm", f(p.inner_radius_mm, 3)),
            ("wall_thickness_mm", f(p.wall_thickness_mm, 3)),
            ("hole_radius_mm", f(p.hole_radius_mm, 3)),
            ("tilt_deg", f(p.tilt_deg, 3)),
            ("roll_deg", f(p.roll_deg, 3)),
            ("pitch_deg", f(p.pitch_deg, 3)),
            ("shift_x_mm", f(p.shift_x_mm, 3)),
            ("tumor_offset_y_mm", f(p.tumor_offset_y_mm, 3)),
            ("ring_period_mm", f(p.ring_period_mm, 3)),
            ("ring_relief_mm", f(p.ring_relief_mm, 3)),
            ("bend_per_m", f(p.bend_per_m, 3)),
        ];
        match run {
            Ok(t) => cells.extend(outcome_cells(t)),
            Err(failure) => {
                let (kind, msg) = match failure {
                    Failure::Error(m) => ("error", m),
                    Failure::Panic(m) => ("panicked", m),
                };
                cells.push(("completed", "false".into()));
                cells.push(("ended", kind.into()));
                cells.push(("faulted", "false".into()));
                cells.push(("detail", msg.clone()));
            }
        }
        cells.push(("wall_time_s", f(wall_s, 2)));
        let mut row = vec![String::new(); COLUMNS.len()];
        for (c, v) in cells {
            if let Some(i) = pos(c) {
                row[i] = v.replace(['\n', '\r'], " ");
            }
        }
        Row { cells: row }
    }
}

/// A number with `d` decimals.
fn f(v: f64, d: usize) -> String {
    format!("{v:.d$}")
}

/// The outcome columns of a finished trial.
fn outcome_cells(t: &SimTrial) -> Vec<(&'static str, String)> {
    let s = &t.summary;
    let o = &s.outcome;
    let ended = &t.report.ended;
    // The kind and its details through the report's own names (`kind`, `cycle`, `stage`,
    // `reason` / `error`), so a new way of ending needs no change here.
    let v = serde_json::to_value(ended).unwrap_or_default();
    let field = |k: &str| match v.get(k) {
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(other) => other.to_string(),
        None => String::new(),
    };
    let kind = field("kind");
    let mut detail = [("cycle ", field("cycle")), ("", field("stage"))]
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(p, v)| format!("{p}{v}"))
        .collect::<Vec<_>>()
        .join(" ");
    for k in ["reason", "error"] {
        let m = field(k);
        if !m.is_empty() {
            detail = format!("{detail}: {m}");
        }
    }
    let completed = ended.is_complete();
    let success = completed && !o.perforated && o.lumen_reopening_pct > 50.0;
    // Metrics the outcome may not have yet, looked up by name.
    let extra = serde_json::to_value(o).unwrap_or_default();
    let opt = |k: &str| extra.get(k).and_then(serde_json::Value::as_f64);
    let of = |v: Option<f64>| v.map_or(String::new(), |v| f(v, 3));
    vec![
        ("completed", completed.to_string()),
        ("faulted", (kind == "faulted").to_string()),
        ("ended", kind),
        ("perforated", o.perforated.to_string()),
        ("success", success.to_string()),
        ("cuts", t.report.cycles.len().to_string()),
        ("images", t.report.images().to_string()),
        ("interventions", t.report.interventions().to_string()),
        ("tumor_volume_removed_pct", f(o.tumor_volume_removed_pct, 3)),
        ("tumor_only_removed_pct", f(o.tumor_only_removed_pct, 3)),
        (
            "planned_tumor_removal_pct",
            of(opt("planned_tumor_removal_pct")),
        ),
        (
            "resectable_tumor_removed_pct",
            of(opt("resectable_tumor_removed_pct")),
        ),
        (
            "healthy_volume_removed_mm3",
            f(o.healthy_volume_removed_mm3, 3),
        ),
        ("lumen_reopening_pct", f(o.lumen_reopening_pct, 3)),
        ("cut_surface_rmse_mm", of(o.cut_surface_rmse_mm)),
        ("min_wall_thickness_mm", f(o.min_wall_thickness_mm, 3)),
        (
            "nominal_wall_thickness_mm",
            f(o.nominal_wall_thickness_mm, 3),
        ),
        (
            "wall_thinning_mm",
            // `abs` turns an untouched wall's −0 into 0.
            f(
                (o.nominal_wall_thickness_mm - o.min_wall_thickness_mm)
                    .max(0.0)
                    .abs(),
                3,
            ),
        ),
        ("flap_detached", o.flap_detached.to_string()),
        ("max_path_error_mm", of(s.max_path_error_mm)),
        (
            "tool_offset_mm",
            of(s.workflow.tool_checks.first().map(|c| c.offset_norm_mm)),
        ),
        (
            "tool_offset_error_mm",
            of(t.truths.first().and_then(|c| c.tool_offset_error_mm)),
        ),
        (
            "executed_cut_rmse_max_mm",
            of(s.workflow
                .executed_cut_rmse_mm
                .iter()
                .flatten()
                .copied()
                .reduce(f64::max)),
        ),
        (
            "executed_cut_flags",
            s.workflow.executed_cut_flags.to_string(),
        ),
        ("sim_time_s", f(s.sim_time_s, 3)),
        ("detail", detail),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Model {
        Model {
            index: 3,
            name: "m".into(),
            seed: 9,
            scene_file: "scenes/m.toml".into(),
            params: Params::of(&carina_tissue::random_config(1)),
        }
    }

    #[test]
    fn a_failed_trial_is_a_row_that_says_so() {
        let r = Row::of(&model(), Err(&Failure::Panic("boom,\nbang".into())), 1.5);
        assert_eq!(r.cells.len(), COLUMNS.len());
        assert_eq!(r.index(), 3);
        assert_eq!(r.get("ended"), "panicked");
        assert!(!r.flag("completed"));
        assert_eq!(r.get("detail"), "boom, bang");
        assert_eq!(r.num("wall_time_s"), Some(1.5));
        assert_eq!(r.num("tumor_volume_removed_pct"), None);
        assert_eq!(r.without_timing().get("wall_time_s"), "");
        let back = super::super::csv::split(&super::super::csv::line(&r.cells)).unwrap();
        assert_eq!(back, r.cells);
    }
}
