//! The mutational fuzzing engine: a seed corpus, byte/token/structure mutations, and a runner
//! that checks each input's properties (no panic, bounded CPU time, bounded memory, the
//! harness's own checks) within a time budget.
//!
//! There is no coverage instrumentation on the stable toolchain; the corpus grows instead by
//! *outcome novelty*: an input whose verdict (the reader's error with numbers blanked, or
//! "accepted") has not been seen before is kept and mutated further. That steers the search
//! through the readers' distinct error paths.

use crate::alloc;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeSet;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What a reader did with an input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// Read successfully (and the harness's invariants on the result held).
    Accepted,
    /// Rejected with this error text (which the harness checked names the file and field).
    Rejected(String),
}

/// A harness: runs the reader on one input. `Err` is a property violation (a bug).
pub type Harness = Box<dyn FnMut(&[u8]) -> Result<Verdict, String>>;

/// One fuzz target.
pub struct Target {
    /// Name (also the folder under `fuzz/corpus`, `fuzz/crashes`, `fuzz/regressions`).
    pub name: &'static str,
    /// Seed inputs: (name, bytes).
    pub seeds: Vec<(String, Vec<u8>)>,
    /// Tokens the mutator inserts (keywords, field names, numbers, markup).
    pub dict: Vec<Vec<u8>>,
    /// Longest input the mutator produces.
    pub max_len: usize,
    /// Largest heap peak (bytes) allowed for an input of the given length.
    pub mem_limit: fn(usize) -> usize,
    /// Largest CPU time one input may take.
    pub time_limit: Duration,
    /// The reader under test.
    pub harness: Harness,
}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Mutation budget in seconds (seeds and the extra corpus are always run first).
    pub seconds: f64,
    /// Also stop after this many mutated inputs: a run bounded by count is the same on every
    /// machine (a time budget explores further on a faster one).
    pub max_mutations: Option<u64>,
    /// RNG seed (the run is deterministic given the seed, up to where the budget ends).
    pub seed: u64,
    /// Where failing inputs are written (`<dir>/<target>/…`); `None`: not written.
    pub crash_dir: Option<PathBuf>,
    /// Where the run's kept corpus is written at its end (`<dir>/<target>/`, replacing what was
    /// there: at most [`KEPT_CORPUS_FILES`] novel-verdict inputs of at most
    /// [`KEPT_CORPUS_INPUT_BYTES`], spread over the order they were found); `None`: not written.
    pub corpus_out: Option<PathBuf>,
    /// Stop after this many distinct failures.
    pub max_failures: usize,
    /// Abort the process if one input runs this long in wall time (a hang), after saving it.
    pub hang_abort: Duration,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            seconds: 5.0,
            max_mutations: None,
            seed: 1,
            crash_dir: None,
            corpus_out: None,
            max_failures: 20,
            hang_abort: Duration::from_secs(30),
        }
    }
}

/// Most inputs kept per target in `fuzz/corpus/<target>/` (the repo keeps the corpus small:
/// at most 100 × 4 KiB per target).
pub const KEPT_CORPUS_FILES: usize = 100;

/// Largest input kept in the corpus folder (bytes).
pub const KEPT_CORPUS_INPUT_BYTES: usize = 4096;

/// One property violation.
#[derive(Debug, Clone)]
pub struct Failure {
    /// `panic`, `slow`, `memory` or `check`.
    pub kind: &'static str,
    /// What happened.
    pub message: String,
    /// The input.
    pub input: Vec<u8>,
    /// Where it was saved.
    pub saved: Option<PathBuf>,
}

/// Figures of one run.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Inputs executed (seeds included).
    pub execs: u64,
    /// Wall seconds spent.
    pub seconds: f64,
    /// Inputs accepted.
    pub accepted: u64,
    /// Inputs rejected with a clean error.
    pub rejected: u64,
    /// Distinct verdicts seen (numbers blanked).
    pub distinct_verdicts: usize,
    /// Final corpus size.
    pub corpus: usize,
    /// Largest CPU time of one input (s).
    pub max_cpu_s: f64,
    /// Largest heap peak of one input (bytes).
    pub max_peak_bytes: usize,
    /// Property violations (distinct).
    pub failures: Vec<Failure>,
}

impl Stats {
    /// One line: `target: N execs in T s (R/s), A accepted, … , F failures`.
    pub fn line(&self, name: &str) -> String {
        format!(
            "{name}: {} execs in {:.1} s ({:.0}/s), {} accepted, {} rejected, {} distinct verdicts, corpus {}, max {:.1} ms CPU and {:.2} MB heap per input, {} failures",
            self.execs,
            self.seconds,
            self.execs as f64 / self.seconds.max(1e-9),
            self.accepted,
            self.rejected,
            self.distinct_verdicts,
            self.corpus,
            self.max_cpu_s * 1e3,
            self.max_peak_bytes as f64 / 1e6,
            self.failures.len()
        )
    }
}

/// CPU time of the calling thread (not wall time, so a loaded machine does not make inputs
/// look slow).
pub fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `clock_gettime` writes one `timespec` through a valid pointer to a local.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

thread_local! {
    static FUZZING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    static PANIC_MSG: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Installs (once) a panic hook that records panics of fuzzing threads instead of printing them
/// (other threads keep the default output).
fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if FUZZING.with(std::cell::Cell::get) {
                let msg = match info.payload().downcast_ref::<&str>() {
                    Some(s) => (*s).to_string(),
                    None => info
                        .payload()
                        .downcast_ref::<String>()
                        .cloned()
                        .unwrap_or_else(|| "<non-string panic>".into()),
                };
                let loc = info
                    .location()
                    .map(|l| format!("{}:{}", l.file(), l.line()))
                    .unwrap_or_default();
                PANIC_MSG.with(|p| *p.borrow_mut() = Some(format!("{msg} at {loc}")));
            } else {
                previous(info);
            }
        }));
    });
}

/// Outcome of one execution.
pub struct Exec {
    /// The verdict, or the property violation.
    pub result: Result<Verdict, Failure>,
    /// CPU time.
    pub cpu: Duration,
    /// Heap peak (bytes).
    pub peak: usize,
}

/// Runs `target` once on `input`, checking every property.
pub fn exec_one(target: &mut Target, input: &[u8]) -> Exec {
    install_panic_hook();
    FUZZING.with(|f| f.set(true));
    let m = alloc::mark();
    let c0 = thread_cpu_time();
    let r = catch_unwind(AssertUnwindSafe(|| (target.harness)(input)));
    let cpu = thread_cpu_time().saturating_sub(c0);
    let peak = alloc::peak_since(m);
    FUZZING.with(|f| f.set(false));
    let fail = |kind, message| Failure {
        kind,
        message,
        input: input.to_vec(),
        saved: None,
    };
    let result = match r {
        Err(_) => {
            let msg = PANIC_MSG
                .with(|p| p.borrow_mut().take())
                .unwrap_or_default();
            Err(fail("panic", msg))
        }
        Ok(Err(m)) => Err(fail("check", m)),
        Ok(Ok(_)) if cpu > target.time_limit => Err(fail(
            "slow",
            format!(
                "{:.1} ms CPU for {} bytes (limit {:.1} ms)",
                cpu.as_secs_f64() * 1e3,
                input.len(),
                target.time_limit.as_secs_f64() * 1e3
            ),
        )),
        Ok(Ok(_)) if peak > (target.mem_limit)(input.len()) => Err(fail(
            "memory",
            format!(
                "{peak} bytes of heap for {} bytes of input (limit {})",
                input.len(),
                (target.mem_limit)(input.len())
            ),
        )),
        Ok(Ok(v)) => Ok(v),
    };
    Exec { result, cpu, peak }
}

/// The verdict with digits blanked and the text shortened: the novelty key.
fn signature(v: &Verdict) -> String {
    match v {
        Verdict::Accepted => "accepted".into(),
        Verdict::Rejected(e) => {
            let mut out = String::new();
            for ch in e.chars().take(160) {
                if ch.is_ascii_digit() {
                    if !out.ends_with('#') {
                        out.push('#');
                    }
                } else {
                    out.push(ch);
                }
            }
            out
        }
    }
}

/// FNV-1a of the bytes (file names of saved inputs).
pub fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn save(dir: &Path, name: &str, bytes: &[u8]) -> Option<PathBuf> {
    std::fs::create_dir_all(dir).ok()?;
    let p = dir.join(name);
    std::fs::write(&p, bytes).ok()?;
    Some(p)
}

/// Indices of at most `n` of `novel`, evenly spread from the first found to the last (the
/// early ones are the readers' shallow error paths, the late ones the deep mutations).
pub fn spread(novel: &[usize], n: usize) -> Vec<usize> {
    if novel.len() <= n {
        return novel.to_vec();
    }
    (0..n)
        .map(|k| novel[k * (novel.len() - 1) / (n - 1).max(1)])
        .collect()
}

/// Replaces the kept corpus in `dir` by a spread of the run's novel inputs (the old files were
/// replayed first, so what they reached is in this run's corpus too).
fn keep_corpus(dir: &Path, corpus: &[Vec<u8>], novel: &[usize]) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let _ = std::fs::remove_file(e.path());
        }
    }
    for i in spread(novel, KEPT_CORPUS_FILES) {
        let input = &corpus[i];
        save(dir, &format!("{:016x}", fnv(input)), input);
    }
}

/// Wall-clock hang detector: aborts the process (after saving the input) if one execution
/// runs longer than the limit. A hang cannot be interrupted inside the same thread.
struct Watchdog {
    started_ms: Arc<AtomicU64>,
    input: Arc<Mutex<Vec<u8>>>,
    stop: Arc<AtomicBool>,
}

impl Watchdog {
    fn start(name: &'static str, limit: Duration, crash_dir: Option<PathBuf>) -> Self {
        let started_ms = Arc::new(AtomicU64::new(0));
        let input = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (s, i, st) = (started_ms.clone(), input.clone(), stop.clone());
        let epoch = Instant::now();
        std::thread::spawn(move || {
            while !st.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(100));
                let at = s.load(Ordering::Relaxed);
                let now = epoch.elapsed().as_millis() as u64 + 1;
                if at != 0 && now.saturating_sub(at) > limit.as_millis() as u64 {
                    let bytes = i.lock().map(|b| b.clone()).unwrap_or_default();
                    let saved = crash_dir.as_ref().and_then(|d| {
                        save(&d.join(name), &format!("hang-{:016x}", fnv(&bytes)), &bytes)
                    });
                    eprintln!(
                        "carina-fuzz: {name}: one input ran over {limit:?} (hang); input saved to {saved:?}; aborting"
                    );
                    std::process::abort();
                }
            }
        });
        Self {
            started_ms,
            input,
            stop,
        }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Mutates `input` in place with 1–6 stacked mutations.
pub fn mutate(rng: &mut ChaCha8Rng, input: &mut Vec<u8>, corpus: &[Vec<u8>], t: &Target) {
    const NUMBERS: [&str; 16] = [
        "0",
        "-1",
        "1",
        "2",
        "255",
        "65536",
        "4294967295",
        "4294967296",
        "18446744073709551615",
        "16000000000000000000",
        "4000000000000",
        "1e308",
        "-1e-320",
        "nan",
        "inf",
        "99999999999999999999999",
    ];
    const BYTES: [u8; 14] = [
        0, 0xff, 0x7f, 0x80, b'\n', b' ', b'<', b'>', b'"', b'[', b']', b'=', b'.', b'{',
    ];
    let rounds = rng.random_range(1..=6);
    for _ in 0..rounds {
        let n = input.len();
        match rng.random_range(0..12) {
            0 if n > 0 => {
                let i = rng.random_range(0..n);
                input[i] ^= 1 << rng.random_range(0..8);
            }
            1 if n > 0 => {
                let i = rng.random_range(0..n);
                input[i] = *BYTES.choose(rng).unwrap_or(&0);
            }
            2 if n > 0 => {
                let a = rng.random_range(0..n);
                let len = rng.random_range(1..=(n - a).min(64));
                input.drain(a..a + len);
            }
            3 => {
                let at = rng.random_range(0..=n);
                let len = rng.random_range(1..=16);
                let bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
                input.splice(at..at, bytes);
            }
            4 if n > 0 => {
                // Repeat a chunk many times: deep nesting, long lines, huge lists.
                let a = rng.random_range(0..n);
                let len = rng.random_range(1..=(n - a).min(24));
                let chunk = input[a..a + len].to_vec();
                let times = *[2usize, 10, 100, 1000, 20_000].choose(rng).unwrap_or(&2);
                let rep: Vec<u8> = chunk.iter().copied().cycle().take(len * times).collect();
                input.splice(a..a, rep);
            }
            5 | 6 if !t.dict.is_empty() => {
                let tok = t.dict.choose(rng).cloned().unwrap_or_default();
                let at = rng.random_range(0..=n);
                input.splice(at..at, tok);
            }
            7 if n > 0 => {
                // Replace a run of ASCII digits with an interesting number.
                let start = rng.random_range(0..n);
                if let Some(off) = input[start..].iter().position(u8::is_ascii_digit) {
                    let a = start + off;
                    let len = input[a..]
                        .iter()
                        .take_while(|b| b.is_ascii_digit() || **b == b'.' || **b == b'e')
                        .count();
                    let num = NUMBERS.choose(rng).unwrap_or(&"0").as_bytes().to_vec();
                    input.splice(a..a + len, num);
                }
            }
            8 if n >= 4 => {
                // Overwrite 4 or 8 bytes with an interesting little-endian integer.
                let vals: [u64; 8] = [
                    0,
                    1,
                    0x7fff_ffff,
                    0xffff_ffff,
                    0x8000_0000,
                    u64::MAX,
                    1 << 40,
                    0x0001_0000,
                ];
                let v = *vals.choose(rng).unwrap_or(&0);
                let w = if n >= 8 && rng.random() { 8 } else { 4 };
                let a = rng.random_range(0..=n - w);
                input[a..a + w].copy_from_slice(&v.to_le_bytes()[..w]);
            }
            9 if !corpus.is_empty() => {
                // Splice: our head, another entry's tail.
                if let Some(other) = corpus.choose(rng) {
                    let a = rng.random_range(0..=n);
                    let b = rng.random_range(0..=other.len());
                    input.truncate(a);
                    input.extend_from_slice(&other[b..]);
                }
            }
            10 if n > 0 => {
                input.truncate(rng.random_range(0..n));
            }
            _ if n > 1 => {
                // Swap two lines (or two halves when there are none).
                let i = rng.random_range(0..n);
                let j = rng.random_range(0..n);
                input.swap(i, j);
            }
            _ => input.push(rng.random()),
        }
        if input.len() > t.max_len {
            input.truncate(t.max_len);
        }
    }
}

/// Fuzzes `target`: runs every seed and `extra` input first, then mutates until the budget is
/// spent or `max_failures` distinct failures were found.
pub fn run(target: &mut Target, extra: &[Vec<u8>], opts: &RunOptions) -> Stats {
    let wall = Instant::now();
    let watchdog = Watchdog::start(target.name, opts.hang_abort, opts.crash_dir.clone());
    let epoch = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed ^ fnv(target.name.as_bytes()));
    let mut stats = Stats::default();
    let mut seen: BTreeSet<String> = BTreeSet::new();
    let mut failed: BTreeSet<String> = BTreeSet::new();
    let mut corpus: Vec<Vec<u8>> = Vec::new();
    // Corpus indices of the small inputs that brought a new verdict, in the order found.
    let mut novel: Vec<usize> = Vec::new();
    let initial: Vec<Vec<u8>> = target
        .seeds
        .iter()
        .map(|(_, b)| b.clone())
        .chain(extra.iter().cloned())
        .collect();
    let mut queue = initial.into_iter();
    let deadline = Duration::from_secs_f64(opts.seconds.max(0.0));
    let mut mutations = 0u64;
    loop {
        let input = match queue.next() {
            Some(i) => i,
            None => {
                if wall.elapsed() >= deadline
                    || corpus.is_empty()
                    || opts.max_mutations.is_some_and(|m| mutations >= m)
                {
                    break;
                }
                mutations += 1;
                let mut i = corpus.choose(&mut rng).cloned().unwrap_or_default();
                mutate(&mut rng, &mut i, &corpus, target);
                i
            }
        };
        if let Ok(mut slot) = watchdog.input.lock() {
            slot.clone_from(&input);
        }
        watchdog
            .started_ms
            .store(epoch.elapsed().as_millis() as u64 + 1, Ordering::Relaxed);
        let e = exec_one(target, &input);
        watchdog.started_ms.store(0, Ordering::Relaxed);
        stats.execs += 1;
        stats.max_cpu_s = stats.max_cpu_s.max(e.cpu.as_secs_f64());
        stats.max_peak_bytes = stats.max_peak_bytes.max(e.peak);
        match e.result {
            Ok(v) => {
                match &v {
                    Verdict::Accepted => stats.accepted += 1,
                    Verdict::Rejected(_) => stats.rejected += 1,
                }
                let sig = signature(&v);
                if seen.insert(sig) && corpus.len() < 4096 {
                    if input.len() <= KEPT_CORPUS_INPUT_BYTES {
                        novel.push(corpus.len());
                    }
                    corpus.push(input);
                } else if corpus.len() < 64 {
                    corpus.push(input);
                }
            }
            Err(mut f) => {
                let key = format!(
                    "{}:{}",
                    f.kind,
                    signature(&Verdict::Rejected(f.message.clone()))
                );
                if failed.insert(key) {
                    f.saved = opts.crash_dir.as_ref().and_then(|d| {
                        save(
                            &d.join(target.name),
                            &format!("{}-{:016x}", f.kind, fnv(&f.input)),
                            &f.input,
                        )
                    });
                    stats.failures.push(f);
                    if stats.failures.len() >= opts.max_failures {
                        break;
                    }
                }
            }
        }
    }
    drop(watchdog);
    if let Some(dir) = &opts.corpus_out {
        keep_corpus(&dir.join(target.name), &corpus, &novel);
    }
    stats.seconds = wall.elapsed().as_secs_f64();
    stats.distinct_verdicts = seen.len();
    stats.corpus = corpus.len();
    stats
}

#[cfg(test)]
mod tests {
    use super::spread;

    #[test]
    fn the_kept_corpus_spreads_from_the_first_find_to_the_last() {
        let novel: Vec<usize> = (0..1000).map(|i| i * 3).collect();
        let kept = spread(&novel, 100);
        assert_eq!(kept.len(), 100);
        assert_eq!(kept[0], 0);
        assert_eq!(kept[99], 2997);
        assert!(kept.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(spread(&novel[..5], 100), novel[..5].to_vec());
    }
}
