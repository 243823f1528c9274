//! Running a study: `jobs` worker threads take model indices one at a time, each runs its
//! trial to its own folder and sends back one row; the main thread appends the rows to
//! `study.partial.csv` as they come (and the process's memory to `memory.csv`), then writes
//! the outputs from the rows.

use super::row::{COLUMNS, Failure, Model, Row};
use super::sample::{Params, model_seed, random_errors, random_tissue};
use super::{
    Manifest, Result, Source, StudyError, StudyReport, StudySpec, csv, finalize, memory, mkdir,
    progress::Progress, write_json,
};
use crate::{PerceptionChoice, TrialOptions, sim};
use carina_core::scene::Scene;
use serde::Serialize;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// The folder of the copied URDFs, beside `scenes/` as in the repository.
const URDF_DIR: &str = "urdf";

/// What every worker shares: the template or the scene list, and the trial options.
struct Plan {
    source: Source,
    template: Option<Scene>,
    opts: TrialOptions,
    out: PathBuf,
    errors: super::sample::ErrorSpread,
}

/// `study_timing.json`: what varies with the machine.
#[derive(Debug, Serialize)]
struct Timing {
    jobs: usize,
    models_run: usize,
    wall_s: f64,
    wall_per_model_s: f64,
    models_per_hour: f64,
    /// The process before the first trial.
    memory_before: Option<memory::Memory>,
    /// The process's peak resident size over the study (MiB, `VmHWM`).
    peak_rss_mib: Option<f64>,
    /// (peak − resident before) / jobs: what one worker's trial adds at most (MiB).
    peak_rss_per_worker_mib: Option<f64>,
}

/// Runs the study of `spec` and writes its outputs into `spec.out`.
pub fn run(spec: &StudySpec) -> Result<StudyReport> {
    let manifest = Manifest::of(spec);
    let indices: Vec<usize> = manifest
        .all_indices()
        .into_iter()
        .filter(|i| spec.shard.is_none_or(|s| s.holds(*i)))
        .collect();
    let out = spec.out.clone();
    mkdir(&out.join("runs"))?;
    let template = match &spec.source {
        Source::Random { template, .. } => {
            let mut t = Scene::load(template)?;
            copy_urdfs(&t, &out.join(URDF_DIR))?;
            // The cuts go into each model's scene, so its file re-runs it as the study did.
            if let Some(c) = spec.cuts {
                t.planner.cuts = c;
            }
            mkdir(&out.join("scenes"))?;
            Some(t)
        }
        Source::Scenes(paths) => {
            // Every scene must load before anything runs.
            for p in paths {
                Scene::load(p)?;
            }
            None
        }
    };
    if !matches!(spec.perception, PerceptionChoice::Truth) {
        // Fail once, up front, when ONNX Runtime or the model is missing.
        let file = match &spec.perception {
            PerceptionChoice::ModelFile(m) => Some(m.as_path()),
            _ => None,
        };
        crate::load_perception(file, &spec.segmenter)?;
    }
    let plan = Plan {
        source: spec.source.clone(),
        template,
        opts: TrialOptions {
            cuts: match spec.source {
                Source::Scenes(_) => spec.cuts,
                Source::Random { .. } => None,
            },
            perception: spec.perception.clone(),
            segmenter: spec.segmenter.clone(),
            quiet: true,
            ..TrialOptions::default()
        },
        out: out.clone(),
        errors: spec.errors,
    };
    let jobs = spec.jobs.max(1).min(indices.len().max(1));
    let partial = out.join("study.partial.csv");
    let mut sink = Sink::create(&partial, &out.join("memory.csv"))?;
    let memory_before = memory::now();
    let wall = Instant::now();
    let mut progress = Progress::new(indices.len(), spec.progress);
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(Row, String)>();
    std::thread::scope(|scope| -> Result<()> {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (plan, next, indices) = (&plan, &next, &indices);
            std::thread::Builder::new()
                .stack_size(32 << 20)
                .spawn_scoped(scope, move || {
                    while let Some(&i) = indices.get(next.fetch_add(1, Ordering::Relaxed)) {
                        if tx.send(run_model(plan, i)).is_err() {
                            break;
                        }
                    }
                })
                .map_err(|e| StudyError::io(&out, e))?;
        }
        drop(tx);
        for (row, line) in rx {
            sink.push(&row)?;
            progress.finished(!row.flag("completed"), &line);
        }
        Ok(())
    })?;
    progress.finish();
    let wall_s = wall.elapsed().as_secs_f64();
    drop(sink);
    let rows: Vec<Row> = csv::read(&partial, COLUMNS)?
        .into_iter()
        .map(|cells| Row { cells })
        .collect();
    let (summary, files) = finalize(&out, &manifest, rows)?;
    std::fs::remove_file(&partial).map_err(|e| StudyError::io(&partial, e))?;
    let peak = memory::now().map(|m| m.peak_rss_mib);
    let n = indices.len();
    let timing = Timing {
        jobs,
        models_run: n,
        wall_s,
        wall_per_model_s: wall_s / n.max(1) as f64,
        models_per_hour: n as f64 * 3600.0 / wall_s.max(1e-9),
        memory_before,
        peak_rss_mib: peak,
        peak_rss_per_worker_mib: match (peak, memory_before) {
            (Some(p), Some(b)) => Some((p - b.rss_mib) / jobs as f64),
            _ => None,
        },
    };
    write_json(&out.join("study_timing.json"), &timing)?;
    let timing_line = format!(
        "{n} models in {wall_s:.1} s on {jobs} workers: {:.1} s per model, {:.0} models/hour; peak RSS {} (≈ {} per worker)",
        timing.wall_per_model_s,
        timing.models_per_hour,
        peak.map_or("n/a".into(), |p| format!("{p:.0} MiB")),
        timing
            .peak_rss_per_worker_mib
            .map_or("n/a".into(), |p| format!("{p:.0} MiB")),
    );
    Ok(StudyReport {
        out,
        summary,
        files,
        timing_line,
    })
}

/// Appends rows and memory samples to their files as they come.
struct Sink {
    rows: std::fs::File,
    rows_path: PathBuf,
    memory: std::fs::File,
    memory_path: PathBuf,
    done: usize,
}

impl Sink {
    fn create(rows_path: &Path, memory_path: &Path) -> Result<Self> {
        let open = |p: &Path, head: &str| -> Result<std::fs::File> {
            let mut f = std::fs::File::create(p).map_err(|e| StudyError::io(p, e))?;
            writeln!(f, "{head}").map_err(|e| StudyError::io(p, e))?;
            Ok(f)
        };
        Ok(Self {
            rows: open(rows_path, &COLUMNS.join(","))?,
            rows_path: rows_path.into(),
            memory: open(memory_path, "done,index,rss_mib,peak_rss_mib")?,
            memory_path: memory_path.into(),
            done: 0,
        })
    }

    fn push(&mut self, row: &Row) -> Result<()> {
        self.done += 1;
        writeln!(self.rows, "{}", csv::line(&row.cells))
            .and_then(|()| self.rows.flush())
            .map_err(|e| StudyError::io(&self.rows_path, e))?;
        if let Some(m) = memory::now() {
            writeln!(
                self.memory,
                "{},{},{:.1},{:.1}",
                self.done,
                row.index(),
                m.rss_mib,
                m.peak_rss_mib
            )
            .map_err(|e| StudyError::io(&self.memory_path, e))?;
        }
        Ok(())
    }
}

/// Runs model `index`; never fails: a failure is a row that says so.
fn run_model(plan: &Plan, index: usize) -> (Row, String) {
    let wall = Instant::now();
    let prepared = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| prepare(plan, index)));
    let (model, scene) = match prepared {
        Ok(Ok(p)) => p,
        Ok(Err(boxed)) => {
            let (model, e) = *boxed;
            return failed(&model, Failure::Error(e), wall);
        }
        Err(p) => {
            let model = placeholder(plan, index);
            return failed(&model, Failure::Panic(panic_text(&p)), wall);
        }
    };
    let dir = plan.out.join("runs").join(&model.name);
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        sim::run_scene(scene, &model.scene_file, &dir, &plan.opts)
    }));
    match result {
        Ok(Ok(trial)) => {
            let row = Row::of(&model, Ok(&trial), wall.elapsed().as_secs_f64());
            let line = format!(
                "{}: {}, tumor removed {} % (paper-style {} %), perforated {}",
                model.name,
                row.get("ended"),
                row.get("tumor_only_removed_pct"),
                row.get("tumor_volume_removed_pct"),
                row.get("perforated")
            );
            (row, line)
        }
        Ok(Err(e)) => failed(&model, Failure::Error(e.to_string()), wall),
        Err(p) => failed(&model, Failure::Panic(panic_text(&p)), wall),
    }
}

fn failed(model: &Model, f: Failure, wall: Instant) -> (Row, String) {
    let line = format!("{}: {f:?}", model.name);
    (Row::of(model, Err(&f), wall.elapsed().as_secs_f64()), line)
}

fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// The name and seed of model `index` (for a row when even its scene could not be made).
fn placeholder(plan: &Plan, index: usize) -> Model {
    let (name, seed, scene_file) = match &plan.source {
        Source::Random { seed, .. } => (
            random_name(*seed, index),
            model_seed(*seed, index),
            format!("scenes/{}.toml", random_name(*seed, index)),
        ),
        Source::Scenes(paths) => (
            format!("{index:05}"),
            0,
            paths
                .get(index)
                .map_or(String::new(), |p| p.display().to_string()),
        ),
    };
    Model {
        index,
        name,
        seed,
        scene_file,
        params: Params::of(&carina_tissue::random_config(0)),
    }
}

/// The scene name (and run folder) of random model `index`.
fn random_name(seed: u64, index: usize) -> String {
    format!("study{seed}_{index:05}")
}

/// The model and scene of `index`: for random models the scene is written to
/// `scenes/<name>.toml` and loaded back from there.
/// A failure carries the model as far as it was built (boxed: a `Model` is large).
fn prepare(plan: &Plan, index: usize) -> std::result::Result<(Model, Scene), Box<(Model, String)>> {
    let err = |m: &Model, e: &dyn std::fmt::Display| Box::new((m.clone(), e.to_string()));
    match (&plan.source, &plan.template) {
        (Source::Random { seed, .. }, Some(template)) => {
            let mut model = placeholder(plan, index);
            let mut scene = template.clone();
            scene.name = model.name.clone();
            scene.seed = model.seed;
            scene.description = format!(
                "carina study --seed {seed}: model {index} (scene seed {})",
                model.seed
            );
            scene.tissue = random_tissue(model.seed);
            if !plan.errors.is_zero() {
                scene.errors = random_errors(model.seed, &plan.errors, &scene.errors);
            }
            model.params = Params::of(&scene.tissue);
            for p in [
                &mut scene.robots.ur10e.urdf,
                &mut scene.robots.ur5.urdf,
                &mut scene.camera.mount_urdf,
            ] {
                *p = Path::new("..")
                    .join(URDF_DIR)
                    .join(p.file_name().unwrap_or_default());
            }
            let text = toml::to_string(&scene).map_err(|e| err(&model, &e))?;
            let path = plan.out.join(&model.scene_file);
            let head = format!(
                "# Model {index} of `carina study --seed {seed}`: the template's cell, a random tissue model.\n"
            );
            std::fs::write(&path, head + &text).map_err(|e| err(&model, &e))?;
            let scene = Scene::load(&path).map_err(|e| err(&model, &e))?;
            Ok((model, scene))
        }
        (Source::Scenes(paths), _) => {
            let mut model = placeholder(plan, index);
            let path = paths.get(index).cloned().unwrap_or_default();
            let scene = Scene::load(&path).map_err(|e| err(&model, &e))?;
            model.name = format!("{index:05}_{}", scene.name);
            model.seed = scene.seed;
            model.params = Params::of(&scene.tissue);
            Ok((model, scene))
        }
        (Source::Random { .. }, None) => {
            let m = placeholder(plan, index);
            Err(Box::new((m, "no template scene".into())))
        }
    }
}

/// Copies the URDFs the template's cell uses (robots, camera mount, and the gripper and tool
/// the simulator loads from `../urdf/`) into `dir`.
fn copy_urdfs(template: &Scene, dir: &Path) -> Result<()> {
    mkdir(dir)?;
    let files = [
        template.robots.ur10e.urdf.clone(),
        template.robots.ur5.urdf.clone(),
        template.camera.mount_urdf.clone(),
        PathBuf::from(carina_sim::cell::GRIPPER_URDF),
        PathBuf::from(carina_sim::cell::CAUTERY_URDF),
    ];
    let mut seen: Vec<(std::ffi::OsString, PathBuf)> = Vec::new();
    for f in files {
        let src = template.resolve(&f);
        let name = f.file_name().unwrap_or_default().to_os_string();
        if let Some((_, other)) = seen.iter().find(|(n, s)| *n == name && *s != src) {
            return Err(StudyError::Invalid(format!(
                "the template uses two URDFs named {name:?} ({} and {}); rename one",
                other.display(),
                src.display()
            )));
        }
        std::fs::copy(&src, dir.join(&name)).map_err(|e| StudyError::io(&src, e))?;
        seen.push((name, src));
    }
    Ok(())
}
