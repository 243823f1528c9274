//! The paper's results table (Cao et al., Results), beside the twin's figures for the same
//! models: `paper_table.md` of `carina study --scenes`.
//!
//! The paper gives per model only the removal (119.5, 91.1, 114.9, 92.2, 92.0 %); its
//! cut-surface RMSE is given as a range over the five models (1.23–2.65 mm; the per-model
//! values are only in a figure), interventions as a total (boxes drawn by the supervisor in 5
//! of 27 segmentation steps), and success as 5 of 5 (the lumen reopened to over 50 %).

use super::row::Row;
use std::fmt::Write as _;

/// Tumor volume removed per model in the paper (%), models 1–5.
pub const PAPER_REMOVAL_PCT: [f64; 5] = [119.5, 91.1, 114.9, 92.2, 92.0];
/// The paper's cut-surface RMSE range over the five models (mm).
pub const PAPER_RMSE_RANGE_MM: (f64, f64) = (1.23, 2.65);
/// The paper's supervisor interventions: boxes drawn in this many segmentation steps …
pub const PAPER_INTERVENTIONS: u32 = 5;
/// … of this many.
pub const PAPER_SEGMENTATION_STEPS: u32 = 27;

/// A row's scene name without the study's `NNNNN_` index prefix.
fn scene_name(row_name: &str) -> &str {
    row_name
        .split_once('_')
        .filter(|(p, _)| !p.is_empty() && p.chars().all(|c| c.is_ascii_digit()))
        .map_or(row_name, |(_, rest)| rest)
}

/// The paper's model number (1–5) of a scene named `model_K` (after the index prefix).
fn paper_model(name: &str) -> Option<usize> {
    let k: usize = scene_name(name).strip_prefix("model_")?.parse().ok()?;
    (1..=5).contains(&k).then_some(k)
}

fn or_dash(v: Option<f64>, d: usize) -> String {
    v.map_or("—".into(), |v| format!("{v:.d$}"))
}

/// The table as Markdown, one line per row and a total line.
pub fn table(rows: &[Row]) -> String {
    let (lo, hi) = PAPER_RMSE_RANGE_MM;
    let mut s = String::new();
    let _ = writeln!(s, "# Results table: the twin beside the paper\n");
    let _ = writeln!(
        s,
        "Removal is the paper's figure: all tissue removed as a share of the tumor volume \
         (over 100 % means healthy tissue went too); tumor-only removal is beside it. Success: \
         the run completed, did not perforate and reopened the lumen to over 50 % of nominal \
         (the paper's criterion). The paper gives the cut-surface RMSE only as a range over its \
         five models and the interventions only as a total.\n"
    );
    let _ = writeln!(
        s,
        "| model | removal % (twin) | removal % (paper) | tumor-only removal % (twin) | cut-surface RMSE mm (twin) | RMSE mm (paper) | interventions / images (twin) | success (twin) | success (paper) |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---|---|");
    let (mut interventions, mut images, mut successes) = (0u64, 0u64, 0usize);
    for r in rows {
        let name = scene_name(r.get("name"));
        let paper = paper_model(name);
        let n = |c: &str| r.num(c).unwrap_or(0.0) as u64;
        interventions += n("interventions");
        images += n("images");
        successes += usize::from(r.flag("success"));
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {} | {} / {} | {} | {} |",
            or_dash(r.num("tumor_volume_removed_pct"), 1),
            or_dash(paper.map(|k| PAPER_REMOVAL_PCT[k - 1]), 1),
            or_dash(r.num("tumor_only_removed_pct"), 1),
            or_dash(r.num("cut_surface_rmse_mm"), 2),
            if paper.is_some() {
                format!("{lo:.2}–{hi:.2} (range)")
            } else {
                "—".into()
            },
            r.get("interventions"),
            r.get("images"),
            if r.flag("success") { "yes" } else { "no" },
            if paper.is_some() { "yes" } else { "—" },
        );
    }
    let _ = writeln!(
        s,
        "| **all** | | | | | {lo:.2}–{hi:.2} | {interventions} / {images} (paper: {PAPER_INTERVENTIONS} / {PAPER_SEGMENTATION_STEPS}) | {successes} of {} | 5 of 5 |",
        rows.len()
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_map_to_the_papers_models() {
        assert_eq!(paper_model("model_3"), Some(3));
        assert_eq!(paper_model("00002_model_3"), Some(3));
        assert_eq!(scene_name("00002_model_3"), "model_3");
        assert_eq!(paper_model("model_6"), None);
        assert_eq!(paper_model("tilted"), None);
    }
}
