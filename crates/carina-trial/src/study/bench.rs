//! The trial benchmark (`carina bench trial`): one scene end to end, `repeats` times in each of
//! three variants — plain (no captures, no recording), with the rerun recording, and with the
//! captures written — reported as medians: wall time per stage (the workflow's own
//! `stage_wall_s`), simulated time over wall time, imaging frames per second and physics steps
//! per second, and the recording's cost as the ratio of its wall time to the plain run's of the
//! same repeat, with the file's size.
//!
//! **Physics steps** are the simulated time over the scene's `sim.dt_s`: the sim clock
//! advances only by whole physics steps (`SimCell::time_s` = steps × dt), so this is the exact
//! step count, not an estimate. "Motion stages" are reach-in, resect, retract and tension,
//! where the arm or the gripper moves; imaging and the planning stages step the physics too
//! while the simulated camera exposes and the planner thinks.

use super::{Result, StudyError, mkdir, write_json};
use crate::{PerceptionChoice, TrialOptions, sim};
use carina_core::scene::Scene;
use carina_workflow::Stage;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What to benchmark.
#[derive(Debug, Clone)]
pub struct BenchSpec {
    /// The scene.
    pub scene: PathBuf,
    /// Runs per variant (≥ 1).
    pub repeats: usize,
    /// Cuts overriding the scene's.
    pub cuts: Option<u32>,
    /// The perception.
    pub perception: PerceptionChoice,
    /// Where the runs and `bench_trial.json` go.
    pub out: PathBuf,
    /// Print a line per run on stderr.
    pub progress: bool,
}

/// One measured run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRun {
    /// Captures written.
    pub captures: bool,
    /// The rerun recording written.
    pub record: bool,
    /// Size of `recording.rrd` (bytes; 0 without).
    pub recording_bytes: u64,
    /// Repeat (0-based).
    pub repeat: usize,
    /// The trial ran to its end.
    pub completed: bool,
    /// Wall time of the whole trial, cell building and result writing included (s).
    pub wall_s: f64,
    /// CPU time of the process over the trial, all threads (user + system, s; Linux
    /// `/proc/self/stat`, else `None`). Less sensitive than wall time to what else the
    /// machine runs, and it counts the recorder's background encoding too.
    pub cpu_s: Option<f64>,
    /// Simulated time (s).
    pub sim_s: f64,
    /// Snapshots taken.
    pub images: u32,
    /// Physics steps (simulated time / dt).
    pub physics_steps: u64,
    /// Wall time per stage (s).
    pub stage_wall_s: BTreeMap<String, f64>,
    /// Simulated time per stage (s).
    pub stage_clock_s: BTreeMap<String, f64>,
}

/// The medians of one variant.
#[derive(Debug, Clone, Serialize)]
pub struct BenchVariant {
    /// Captures written.
    pub captures: bool,
    /// The rerun recording written.
    pub record: bool,
    /// Size of `recording.rrd` (MB, median; 0 without).
    pub recording_mb: f64,
    /// Wall time over the plain run's of the same repeat (median; 1 for the plain variant).
    pub wall_ratio_to_plain: f64,
    /// CPU time over the plain run's of the same repeat (median; NaN where unmeasured).
    pub cpu_ratio_to_plain: f64,
    /// Runs measured.
    pub runs: usize,
    /// Every run completed.
    pub all_completed: bool,
    /// Wall time of the trial (s, median).
    pub wall_s: f64,
    /// Simulated time (s; the same every run).
    pub sim_s: f64,
    /// Simulated seconds per wall second (median over runs).
    pub sim_per_wall: f64,
    /// Snapshots per run.
    pub images: u32,
    /// Snapshots per wall second of the imaging stage (median).
    pub imaging_fps: f64,
    /// Physics steps per run.
    pub physics_steps: u64,
    /// Physics steps per wall second of the whole trial (median).
    pub steps_per_s: f64,
    /// Physics steps per wall second of the motion stages (median).
    pub motion_steps_per_s: f64,
    /// Wall time per stage (s, median), and `workflow_total`.
    pub stage_wall_s: BTreeMap<String, f64>,
}

/// `bench_trial.json`.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// The scene file.
    pub scene: String,
    /// Cuts per trial.
    pub cuts: u32,
    /// The perception.
    pub perception: String,
    /// Physics step (s).
    pub dt_s: f64,
    /// CPUs the process may use.
    pub cpus: usize,
    /// How the step count is had.
    pub steps_note: &'static str,
    /// Plain, with the recording, with captures.
    pub variants: Vec<BenchVariant>,
    /// Every run.
    pub runs: Vec<BenchRun>,
}

/// The motion stages (see the module docs).
/// The variants `(captures, record)`, in order: plain, recording, captures.
const VARIANTS: [(bool, bool); 3] = [(false, false), (false, true), (true, false)];

fn variant_name(captures: bool, record: bool) -> &'static str {
    match (captures, record) {
        (false, false) => "plain",
        (false, true) => "recording",
        (true, false) => "captures",
        (true, true) => "captures+recording",
    }
}

const MOTION: [Stage; 4] = [
    Stage::ReachIn,
    Stage::Resect,
    Stage::Retract,
    Stage::Tension,
];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    super::summary::quantile(&v, 0.5)
}

/// Runs the benchmark and writes `bench_trial.json` into `spec.out`.
pub fn run(spec: &BenchSpec) -> Result<BenchReport> {
    let scene = Scene::load(&spec.scene)?;
    let dt = scene.sim.dt_s;
    let cuts = spec.cuts.unwrap_or(scene.planner.cuts);
    mkdir(&spec.out)?;
    let mut runs = Vec::new();
    for repeat in 0..spec.repeats.max(1) {
        for (captures, record) in VARIANTS {
            let dir = spec
                .out
                .join(format!("{}_{repeat}", variant_name(captures, record)));
            let opts = TrialOptions {
                cuts: spec.cuts,
                captures,
                record,
                perception: spec.perception.clone(),
                quiet: true,
                ..TrialOptions::default()
            };
            let cpu0 = process_cpu_s();
            let t = sim::run_scene(
                scene.clone(),
                &spec.scene.display().to_string(),
                &dir,
                &opts,
            )?;
            let w = &t.summary.workflow;
            let names = |m: &BTreeMap<Stage, f64>| -> BTreeMap<String, f64> {
                m.iter().map(|(s, v)| (s.name().to_string(), *v)).collect()
            };
            let cpu_s = process_cpu_s().zip(cpu0).map(|(b, a)| b - a);
            let rrd = dir.join(crate::RECORDING_FILE);
            let recording_bytes = if record {
                std::fs::metadata(&rrd)
                    .map_err(|e| StudyError::io(&rrd, e))?
                    .len()
            } else {
                0
            };
            let run = BenchRun {
                captures,
                record,
                recording_bytes,
                repeat,
                completed: w.completed,
                wall_s: t.summary.wall_time_s,
                cpu_s,
                sim_s: t.summary.sim_time_s,
                images: w.images,
                physics_steps: (t.summary.sim_time_s / dt).round() as u64,
                stage_wall_s: names(&w.stage_wall_s),
                stage_clock_s: names(&w.stage_clock_s),
            };
            if spec.progress {
                eprintln!(
                    "run {}/{} ({}): {:.2} s wall, {:.1} s simulated",
                    repeat + 1,
                    spec.repeats.max(1),
                    variant_name(captures, record),
                    run.wall_s,
                    run.sim_s
                );
            }
            runs.push(run);
            if captures || record {
                // The captures and the recording are the cost measured, not results to keep.
                std::fs::remove_dir_all(&dir).map_err(|e| StudyError::io(&dir, e))?;
            }
        }
    }
    let variants = VARIANTS
        .into_iter()
        .map(|(c, r)| variant(&runs, c, r, dt))
        .collect();
    let report = BenchReport {
        scene: spec.scene.display().to_string(),
        cuts,
        perception: match &spec.perception {
            PerceptionChoice::Model => "model (shipped)".into(),
            PerceptionChoice::ModelFile(p) => p.display().to_string(),
            PerceptionChoice::Truth => "truth".into(),
        },
        dt_s: dt,
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        steps_note: "physics steps = simulated time / dt: the sim clock advances only by whole steps",
        variants,
        runs,
    };
    write_json(&spec.out.join("bench_trial.json"), &report)?;
    Ok(report)
}

fn variant(runs: &[BenchRun], captures: bool, record: bool, dt: f64) -> BenchVariant {
    let rs: Vec<&BenchRun> = runs
        .iter()
        .filter(|r| r.captures == captures && r.record == record)
        .collect();
    let plain = |repeat: usize| {
        runs.iter()
            .find(|p| p.repeat == repeat && !p.captures && !p.record)
    };
    let plain_wall = |repeat: usize| plain(repeat).map_or(f64::NAN, |p| p.wall_s);
    let plain_cpu = |repeat: usize| plain(repeat).and_then(|p| p.cpu_s).unwrap_or(f64::NAN);
    let med = |f: &dyn Fn(&BenchRun) -> f64| median(rs.iter().map(|r| f(r)).collect());
    let stage = |r: &BenchRun, s: Stage| r.stage_wall_s.get(s.name()).copied().unwrap_or(0.0);
    let clock = |r: &BenchRun, s: Stage| r.stage_clock_s.get(s.name()).copied().unwrap_or(0.0);
    let mut stage_wall_s: BTreeMap<String, f64> = Stage::ALL
        .iter()
        .filter(|s| rs.iter().any(|r| r.stage_wall_s.contains_key(s.name())))
        .map(|s| (s.name().to_string(), med(&|r| stage(r, *s))))
        .collect();
    stage_wall_s.insert(
        "workflow_total".into(),
        med(&|r| r.stage_wall_s.values().sum()),
    );
    let first = rs.first();
    BenchVariant {
        captures,
        record,
        recording_mb: med(&|r| r.recording_bytes as f64 / 1e6),
        wall_ratio_to_plain: med(&|r| r.wall_s / plain_wall(r.repeat)),
        cpu_ratio_to_plain: med(&|r| r.cpu_s.unwrap_or(f64::NAN) / plain_cpu(r.repeat)),
        runs: rs.len(),
        all_completed: rs.iter().all(|r| r.completed),
        wall_s: med(&|r| r.wall_s),
        sim_s: first.map_or(0.0, |r| r.sim_s),
        sim_per_wall: med(&|r| r.sim_s / r.wall_s),
        images: first.map_or(0, |r| r.images),
        imaging_fps: med(&|r| f64::from(r.images) / stage(r, Stage::Imaging).max(1e-9)),
        physics_steps: first.map_or(0, |r| r.physics_steps),
        steps_per_s: med(&|r| r.physics_steps as f64 / r.wall_s),
        motion_steps_per_s: med(&|r| {
            let steps: f64 = MOTION.iter().map(|s| clock(r, *s)).sum::<f64>() / dt;
            let wall: f64 = MOTION.iter().map(|s| stage(r, *s)).sum();
            steps.round() / wall.max(1e-9)
        }),
        stage_wall_s,
    }
}

impl BenchReport {
    /// The table printed on stdout: one column per variant.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let runs = self.variants.first().map_or(0, |v| v.runs);
        let _ = writeln!(
            s,
            "carina bench trial: {}, {} cuts, perception {}, median of {runs} run(s) per column, {} CPU(s)",
            self.scene, self.cuts, self.perception, self.cpus
        );
        let vs = &self.variants;
        let mut row = |k: &str, f: &dyn Fn(&BenchVariant) -> String| {
            let _ = write!(s, "{k:<34}");
            for v in vs {
                let _ = write!(s, " {:>14}", f(v));
            }
            s.push('\n');
        };
        row("", &|v| variant_name(v.captures, v.record).to_string());
        let stage = |v: &BenchVariant, k: &str| v.stage_wall_s.get(k).copied().unwrap_or(0.0);
        let names: Vec<&String> = vs.first().map_or(Vec::new(), |v| {
            v.stage_wall_s
                .keys()
                .filter(|k| *k != "workflow_total")
                .collect()
        });
        for name in names {
            row(&format!("wall s: {name}"), &|v| {
                format!("{:.3}", stage(v, name))
            });
        }
        row("wall s: all stages", &|v| {
            format!("{:.3}", stage(v, "workflow_total"))
        });
        row("wall s: trial", &|v| format!("{:.3}", v.wall_s));
        row("wall / plain (same repeat)", &|v| {
            format!("{:.3}", v.wall_ratio_to_plain)
        });
        row("cpu / plain (same repeat)", &|v| {
            format!("{:.3}", v.cpu_ratio_to_plain)
        });
        row("recording.rrd MB", &|v| format!("{:.2}", v.recording_mb));
        row("simulated s", &|v| format!("{:.1}", v.sim_s));
        row("simulated / wall", &|v| format!("{:.1}", v.sim_per_wall));
        row("images", &|v| v.images.to_string());
        row("imaging frames/s", &|v| format!("{:.2}", v.imaging_fps));
        row("physics steps (sim time / dt)", &|v| {
            v.physics_steps.to_string()
        });
        row("physics steps/s (whole trial)", &|v| {
            format!("{:.0}", v.steps_per_s)
        });
        row("physics steps/s (motion stages)", &|v| {
            format!("{:.0}", v.motion_steps_per_s)
        });
        if !vs.iter().all(|v| v.all_completed) {
            let _ = writeln!(s, "note: not every run completed (see bench_trial.json)");
        }
        s
    }
}

/// CPU time (user + system) of this process so far, all threads (s): fields 14 and 15 of
/// `/proc/self/stat`, in clock ticks of 1/100 s (Linux's `USER_HZ`). `None` elsewhere.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i)?.parse::<f64>().ok();
    // `rest` starts at field 3, so fields 14 and 15 are its 12th and 13th.
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

/// The default output folder of `carina bench trial` for `scene`.
pub fn default_out(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().to_string());
    PathBuf::from("sim_results").join(format!("bench_trial_{stem}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn process_cpu_time_counts_work_done() {
        let read = process_cpu_s();
        if !cfg!(target_os = "linux") {
            assert!(read.is_none(), "only Linux has /proc/self/stat");
            return;
        }
        let a = read.expect("/proc/self/stat is readable on Linux");
        let t0 = std::time::Instant::now();
        let mut x = 0u64;
        while t0.elapsed().as_secs_f64() < 0.3 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        let b = process_cpu_s().unwrap();
        assert!(b - a >= 0.15, "{a} -> {b} s after 0.3 s of busy work ({x})");
    }
}
