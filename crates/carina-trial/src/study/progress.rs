//! The study's progress on stderr: a bar (models done / N, ETA, failures so far) on a
//! terminal, one line per finished model otherwise (a batch job's log).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::Instant;

/// Progress of a running study.
pub struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    total: usize,
    done: usize,
    failures: usize,
    start: Instant,
}

impl Progress {
    /// Progress over `total` models; `show` false prints nothing.
    pub fn new(total: usize, show: bool) -> Self {
        let terminal = show && std::io::stderr().is_terminal();
        let bar = terminal.then(|| {
            let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{bar:40.cyan/blue} {pos}/{len} models  {elapsed_precise} elapsed, ETA {eta}  {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar());
            b.set_style(style);
            b.set_message("failures: 0");
            b
        });
        Self {
            bar,
            lines: show && !terminal,
            total,
            done: 0,
            failures: 0,
            start: Instant::now(),
        }
    }

    /// One model finished; `line` says how.
    pub fn finished(&mut self, failed: bool, line: &str) {
        self.done += 1;
        self.failures += usize::from(failed);
        if let Some(b) = &self.bar {
            b.set_message(format!("failures: {}", self.failures));
            b.inc(1);
            if failed {
                b.println(format!("failed: {line}"));
            }
        } else if self.lines {
            let t = self.start.elapsed().as_secs_f64();
            let eta = t / self.done as f64 * (self.total - self.done) as f64;
            eprintln!(
                "[{}/{}] {line}  ({} failures so far; {:.0} s elapsed, ETA {:.0} s)",
                self.done, self.total, self.failures, t, eta
            );
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
