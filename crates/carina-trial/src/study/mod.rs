//! Studies: many sim trials ([`crate::sim::run_scene`]) in parallel, one row each, and what
//! they add up to.
//!
//! * **Random models** ([`Source::Random`]): model `i` of a study seeded `S` is the template
//!   scene (the cell: robots, camera, cautery, planner, supervisor) with its tissue drawn by
//!   [`sample::random_tissue`] from the seed [`sample::model_seed`]`(S, i)`, which is also the
//!   scene's master seed. Its scene is written to `DIR/scenes/<name>.toml` (URDFs copied to
//!   `DIR/urdf/`), then loaded from there and run, so `carina trial DIR/scenes/<name>.toml`
//!   re-runs exactly that row, as does `carina study --seed S --index i`.
//! * **Given scenes** ([`Source::Scenes`]): each scene file is one model; the study also
//!   writes the paper's results table ([`paper`]).
//!
//! **Outputs** (`DIR`): `runs/<name>/` (each trial's `summary.json` and `cycles.csv`),
//! `study.csv` (one [`row::Row`] per model in index order), `study.json` (what was asked: the
//! [`Manifest`]), `study_summary.json` + `study_summary.md` ([`summary::StudySummary`]:
//! success rate, p5/p50/p95 of every metric, the worst cases with their seeds), the SVG plots
//! (`removal_histogram.svg`, `remaining_wall.svg`, and `planned_vs_achieved.svg` once the
//! outcome reports `planned_tumor_removal_pct`), `paper_table.md` (given scenes), and what
//! varies with the machine: `study_timing.json` (wall time, models/hour, peak memory) and
//! `memory.csv` (the process's resident size after each model, to show it stays flat).
//!
//! **Shards** ([`Shard`] `K/M`): a shard runs the models whose index `i` has
//! `i % M == K − 1` (round-robin, so every shard gets a similar mix and a study's shards finish
//! together) into its own folder; [`merge`] joins the shards' folders into the outputs the
//! unsplit study writes (all but `study_timing.json` and `memory.csv`, which are per run).
//!
//! **Memory.** Workers share nothing big: each trial builds its cell, runs, writes its folder,
//! and is dropped; the study keeps only the finished rows, which are also appended to
//! `study.partial.csv` as they finish.

pub mod bench;
pub mod csv;
mod error;
pub mod memory;
mod merge;
pub mod paper;
pub mod plot;
mod progress;
pub mod row;
mod run;
pub mod sample;
pub mod summary;

pub use error::{Result, StudyError};
pub use merge::merge;
pub use run::run;
pub use sample::ErrorSpread;

use crate::PerceptionChoice;
use row::{COLUMNS, Row};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use summary::StudySummary;

/// One shard of a study: `K` of `M` (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which shard (1..=M).
    pub k: usize,
    /// How many shards.
    pub m: usize,
}

impl Shard {
    /// True when model `index` belongs to this shard (`index % M == K − 1`).
    pub fn holds(&self, index: usize) -> bool {
        index % self.m == self.k - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.m)
    }
}

impl std::str::FromStr for Shard {
    type Err = StudyError;

    fn from_str(s: &str) -> Result<Self> {
        let bad = |why: &str| {
            StudyError::Invalid(format!(
                "shard {s:?}: {why}; write K/M with 1 ≤ K ≤ M, e.g. 1/4 (shard K runs the models with index % M == K − 1)"
            ))
        };
        let (k, m) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let m: usize = m
            .trim()
            .parse()
            .map_err(|_| bad("M is not a whole number"))?;
        if m == 0 || k == 0 || k > m {
            return Err(bad("K must be between 1 and M"));
        }
        Ok(Shard { k, m })
    }
}

/// Which models a study runs.
#[derive(Debug, Clone)]
pub enum Source {
    /// `models` seeded random tissue models in the cell of `template`.
    Random {
        /// Models in the study (indices `0..models`).
        models: usize,
        /// The study's seed.
        seed: u64,
        /// The scene whose cell every model uses (its tissue is replaced).
        template: PathBuf,
        /// Run only this model (re-running one row).
        index: Option<usize>,
    },
    /// These scene files, one model each (index = position).
    Scenes(Vec<PathBuf>),
}

/// What to run and where.
#[derive(Debug, Clone)]
pub struct StudySpec {
    /// The models.
    pub source: Source,
    /// Parallel trials (≥ 1).
    pub jobs: usize,
    /// Only this shard's models.
    pub shard: Option<Shard>,
    /// Output folder.
    pub out: PathBuf,
    /// Cuts per trial overriding the scenes'.
    pub cuts: Option<u32>,
    /// The perception every trial runs on.
    pub perception: PerceptionChoice,
    /// The segmenter its boxes prompt.
    pub segmenter: crate::SegmenterChoice,
    /// Show progress on stderr.
    pub progress: bool,
    /// Calibration and tool errors drawn into each random model.
    pub errors: sample::ErrorSpread,
}

/// What a study was asked (`study.json`); shards of one study differ only in `shard`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// `random` or `scenes`.
    pub kind: String,
    /// Models in the whole study.
    pub models: usize,
    /// The study's seed (random models).
    pub seed: Option<u64>,
    /// The one model run (`--index`).
    pub index: Option<usize>,
    /// The template scene (random models), as given.
    pub template: Option<String>,
    /// The scene files (given scenes), as given.
    pub scenes: Vec<String>,
    /// Cuts override.
    pub cuts: Option<u32>,
    /// `model`, `truth` or the model file.
    pub perception: String,
    /// `K/M` for a shard.
    pub shard: Option<String>,
    /// The error spread drawn into each random model.
    #[serde(default)]
    pub errors: sample::ErrorSpread,
}

impl Manifest {
    /// The manifest of `spec`.
    pub fn of(spec: &StudySpec) -> Self {
        let perception = match &spec.perception {
            PerceptionChoice::Model => "model".to_string(),
            PerceptionChoice::Truth => "truth".to_string(),
            PerceptionChoice::ModelFile(p) => p.display().to_string(),
        };
        let (kind, models, seed, index, template, scenes) = match &spec.source {
            Source::Random {
                models,
                seed,
                template,
                index,
            } => (
                "random",
                if index.is_some() { 1 } else { *models },
                Some(*seed),
                *index,
                Some(template.display().to_string()),
                Vec::new(),
            ),
            Source::Scenes(s) => (
                "scenes",
                s.len(),
                None,
                None,
                None,
                s.iter().map(|p| p.display().to_string()).collect(),
            ),
        };
        Self {
            kind: kind.into(),
            models,
            seed,
            index,
            template,
            scenes,
            cuts: spec.cuts,
            perception,
            shard: spec.shard.map(|s| s.to_string()),
            errors: spec.errors,
        }
    }

    /// The `carina trial` flags that re-run a row as the study ran it.
    pub fn trial_flags(&self) -> String {
        let mut f = String::new();
        if let (Some(c), "scenes") = (self.cuts, self.kind.as_str()) {
            f += &format!(" --cuts {c}");
        }
        match self.perception.as_str() {
            "model" => {}
            "truth" => f += " --perception truth",
            m => f += &format!(" --model {m}"),
        }
        f
    }

    /// The indices of every model of the whole study.
    pub fn all_indices(&self) -> Vec<usize> {
        match self.index {
            Some(i) => vec![i],
            None => (0..self.models).collect(),
        }
    }
}

/// What a finished study (or merge) wrote.
#[derive(Debug, Clone)]
pub struct StudyReport {
    /// The output folder.
    pub out: PathBuf,
    /// The summary.
    pub summary: StudySummary,
    /// One line per file written at the top of the folder.
    pub files: Vec<PathBuf>,
    /// Wall time (s), models per hour and peak memory, for the caller to print.
    pub timing_line: String,
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| StudyError::io(path, e))
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text =
        serde_json::to_string_pretty(v).map_err(|e| StudyError::format(path, e.to_string()))?;
    write(path, &(text + "\n"))
}

fn mkdir(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(|e| StudyError::io(path, e))
}

/// Reads `study.json` of a study folder.
pub fn read_manifest(dir: &Path) -> Result<Manifest> {
    let path = dir.join("study.json");
    let text = std::fs::read_to_string(&path).map_err(|e| StudyError::io(&path, e))?;
    serde_json::from_str(&text).map_err(|e| StudyError::format(&path, e.to_string()))
}

/// Reads `study.csv` of a study folder.
pub fn read_rows(dir: &Path) -> Result<Vec<Row>> {
    Ok(csv::read(&dir.join("study.csv"), COLUMNS)?
        .into_iter()
        .map(|cells| Row { cells })
        .collect())
}

/// Writes the outputs that follow from the rows alone: `study.csv`, `study.json`, the
/// summary, the plots and (given scenes) the paper's table. A study and the merge of its
/// shards both end here, so they write the same files.
fn finalize(
    out: &Path,
    manifest: &Manifest,
    mut rows: Vec<Row>,
) -> Result<(StudySummary, Vec<PathBuf>)> {
    rows.sort_by_key(Row::index);
    let mut text = COLUMNS.join(",") + "\n";
    for r in &rows {
        text += &csv::line(&r.cells);
        text.push('\n');
    }
    let mut files = vec![out.join("study.csv"), out.join("study.json")];
    write(&files[0], &text)?;
    write_json(&files[1], manifest)?;
    let summary = StudySummary::of(&rows);
    files.push(out.join("study_summary.json"));
    write_json(&out.join("study_summary.json"), &summary)?;
    let plots = write_plots(out, &rows)?;
    let title = match (manifest.kind.as_str(), manifest.seed) {
        ("random", Some(s)) => format!("Study: {} random models, seed {s}", manifest.models),
        _ => format!("Study: {} scenes", manifest.models),
    };
    files.push(out.join("study_summary.md"));
    write(
        &out.join("study_summary.md"),
        &summary.markdown(&title, &manifest.trial_flags(), &plots),
    )?;
    files.extend(plots.iter().map(|p| out.join(p)));
    if manifest.kind == "scenes" {
        files.push(out.join("paper_table.md"));
        write(&out.join("paper_table.md"), &paper::table(&rows))?;
    }
    Ok((summary, files))
}

/// The SVG plots; returns their file names. The planned-vs-achieved plot needs the
/// `planned_tumor_removal_pct` column, so it appears once the outcome reports it.
fn write_plots(out: &Path, rows: &[Row]) -> Result<Vec<String>> {
    let col = |c: &str| -> Vec<f64> { rows.iter().filter_map(|r| r.num(c)).collect() };
    let mut names = Vec::new();
    let mut put = |name: &str, svg: String| -> Result<()> {
        write(&out.join(name), &svg)?;
        names.push(name.to_string());
        Ok(())
    };
    put(
        "removal_histogram.svg",
        plot::histogram(
            "Tumor removal per run",
            "removed (% of the tumor volume)",
            &[
                plot::Series {
                    label: "paper-style (all tissue removed)",
                    values: col("tumor_volume_removed_pct"),
                },
                plot::Series {
                    label: "tumor only",
                    values: col("tumor_only_removed_pct"),
                },
            ],
            20,
        ),
    )?;
    put(
        "remaining_wall.svg",
        plot::histogram(
            "Thinnest remaining trachea wall per run",
            "wall left (mm); 0 = perforated",
            &[plot::Series {
                label: "min wall thickness",
                values: col("min_wall_thickness_mm"),
            }],
            20,
        ),
    )?;
    let planned: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            Some((
                r.num("planned_tumor_removal_pct")?,
                r.num("tumor_only_removed_pct")?,
            ))
        })
        .collect();
    let pva = out.join("planned_vs_achieved.svg");
    if planned.is_empty() {
        if pva.exists() {
            std::fs::remove_file(&pva).map_err(|e| StudyError::io(&pva, e))?;
        }
    } else {
        put(
            "planned_vs_achieved.svg",
            plot::scatter(
                "Planned vs achieved tumor removal",
                "planned: the plan replayed exactly on the true tissue (%)",
                "achieved: tumor removed (%)",
                &planned,
            ),
        )?;
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!(s, Shard { k: 2, m: 3 });
        assert_eq!(s.to_string(), "2/3");
        let held: Vec<usize> = (0..7).filter(|&i| s.holds(i)).collect();
        assert_eq!(held, [1, 4]);
        for bad in ["0/2", "3/2", "1/0", "2", "a/b", "1/-1", ""] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains("K/M"), "{bad}: {e}");
        }
        // Every model is in exactly one shard.
        for i in 0..20 {
            assert_eq!((1..=4).filter(|&k| Shard { k, m: 4 }.holds(i)).count(), 1);
        }
    }
}
