//! `carina-fuzz`: fuzz harnesses for every Carina reader of outside data, on the stable
//! toolchain.
//!
//! Each [`targets`] entry feeds mutated inputs (seeded from the shipped files plus hand-made
//! hostile ones) to one reader through its public API and checks, per input:
//!
//! * no panic (caught and reported with the input);
//! * no hang: CPU time within the target's `time_limit`; a wall-clock watchdog aborts the run
//!   (after saving the input) if one input runs 30 s;
//! * bounded memory: the heap peak of the input (a counting global allocator, [`alloc`]) within
//!   the target's `mem_limit(len)`;
//! * an error names the file and the field/line (the harness checks the text);
//! * invariants of what is accepted (colour and grid sizes of a cloud, image sizes).
//!
//! [`engine`] has no coverage instrumentation (stable Rust has none); it keeps inputs that
//! produce a verdict not seen before, which steers it through the readers' error paths.
//!
//! Run: `cargo test -p carina-fuzz` (a brief pass, 1000 mutated inputs per target, the same on
//! every machine) or `make fuzz` (long, release build, timed). Failing inputs land in `fuzz/crashes/<target>/`;
//! committed regression inputs live in `fuzz/regressions/<target>/` and the kept corpus in
//! `fuzz/corpus/<target>/` (both replayed by every run). See `fuzz/README.md`.

pub mod alloc;
pub mod engine;
pub mod hostile;
pub mod targets;

pub use engine::{RunOptions, Stats, Target, Verdict};

use std::path::{Path, PathBuf};

/// The repository's `fuzz/` folder.
pub fn fuzz_dir() -> PathBuf {
    targets::workspace_root().join("fuzz")
}

/// Every file directly in `dir` (sorted by name), as bytes; missing folder: none.
pub fn read_inputs(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_file()
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    files.sort();
    files
        .into_iter()
        .filter_map(|p| std::fs::read(&p).ok().map(|b| (p, b)))
        .collect()
}

/// Run options from the environment. The brief pass (`make test`, CI) is bounded by count, so
/// it is the same run on every machine: `CARINA_FUZZ_MUTATIONS` mutated inputs per target
/// (default 1000) within at most 120 s. Setting `CARINA_FUZZ_SECONDS` (`make fuzz`) makes it a
/// timed run of that many seconds per target with no count bound, unless
/// `CARINA_FUZZ_MUTATIONS` is set too. `CARINA_FUZZ_SEED` (default 1);
/// `CARINA_FUZZ_SAVE_CORPUS=1` rewrites the kept corpus `fuzz/corpus/<target>/` at the end. Failing inputs
/// always go to `fuzz/crashes/`.
pub fn options_from_env() -> RunOptions {
    let var = |k: &str| std::env::var(k).ok();
    let seconds: Option<f64> = var("CARINA_FUZZ_SECONDS").and_then(|s| s.parse().ok());
    let mutations: Option<u64> = var("CARINA_FUZZ_MUTATIONS").and_then(|s| s.parse().ok());
    RunOptions {
        seconds: seconds.unwrap_or(120.0),
        max_mutations: match (seconds, mutations) {
            (_, Some(m)) => Some(m),
            (Some(_), None) => None,
            (None, None) => Some(1000),
        },
        seed: var("CARINA_FUZZ_SEED")
            .and_then(|s| s.parse().ok())
            .unwrap_or(1),
        crash_dir: Some(fuzz_dir().join("crashes")),
        corpus_out: (var("CARINA_FUZZ_SAVE_CORPUS").as_deref() == Some("1"))
            .then(|| fuzz_dir().join("corpus")),
        ..RunOptions::default()
    }
}

/// Runs the target `name` with [`options_from_env`], replaying `fuzz/regressions/<name>/` and
/// `fuzz/corpus/<name>/` first; prints the figures (and appends them to the file named by
/// `CARINA_FUZZ_STATS`, if set). Returns the stats; the caller asserts on the failures.
pub fn fuzz_target(name: &str) -> Stats {
    let Some(mut target) = targets::by_name(name) else {
        let mut s = Stats::default();
        s.failures.push(engine::Failure {
            kind: "check",
            message: format!("no fuzz target named {name}"),
            input: Vec::new(),
            saved: None,
        });
        return s;
    };
    let opts = options_from_env();
    let extra: Vec<Vec<u8>> = ["regressions", "corpus"]
        .iter()
        .flat_map(|d| read_inputs(&fuzz_dir().join(d).join(name)))
        .map(|(_, b)| b)
        .collect();
    let stats = engine::run(&mut target, &extra, &opts);
    let line = format!("seed {}: {}", opts.seed, stats.line(name));
    eprintln!("{line}");
    if let Ok(path) = std::env::var("CARINA_FUZZ_STATS") {
        use std::io::Write;
        if let Ok(mut f) = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
        {
            let _ = writeln!(f, "{line}");
        }
    }
    stats
}

/// A report of the failures of a run (empty when there are none).
pub fn failure_report(stats: &Stats) -> String {
    stats
        .failures
        .iter()
        .map(|f| {
            format!(
                "  [{}] {} (input {} bytes, saved to {:?})",
                f.kind,
                f.message,
                f.input.len(),
                f.saved
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}
