//! Progress of a long run on stderr: a bar on a terminal, a few plain lines in a log.
//!
//! [`Progress::tick`] may be called from any thread (the experiments run on rayon's pool).
//! When stderr is not a terminal (CI, `2> log`), a plain line is printed at each quarter of the
//! work, so a log gets four lines per stage instead of one `\r` update per step.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// How many plain lines a stage prints when stderr is not a terminal.
const PLAIN_LINES: usize = 4;

enum Output {
    Bar(ProgressBar),
    Plain,
    Hidden,
}

/// The progress of one stage of `total` steps.
pub struct Progress {
    label: String,
    total: usize,
    done: AtomicUsize,
    started: Instant,
    output: Output,
}

impl Progress {
    /// A stage called `label` of `total` steps, shown on stderr.
    pub fn new(label: &str, total: usize) -> Self {
        let output = if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total as u64);
            let style = ProgressStyle::with_template("{msg:>24} [{bar:30}] {pos}/{len} {elapsed}")
                .map(|s| s.progress_chars("=> "))
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_message(label.to_string());
            Output::Bar(bar)
        } else {
            Output::Plain
        };
        Self::with_output(label, total, output)
    }

    /// A stage that prints nothing (tests, library callers).
    pub fn hidden() -> Self {
        Self::with_output("", 0, Output::Hidden)
    }

    fn with_output(label: &str, total: usize, output: Output) -> Self {
        Progress {
            label: label.to_string(),
            total,
            done: AtomicUsize::new(0),
            started: Instant::now(),
            output,
        }
    }

    /// One step done.
    pub fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        self.show(done - 1, done);
    }

    /// `done` steps done in all (from any thread; the count never goes back).
    pub fn advance_to(&self, done: usize) {
        let before = self.done.fetch_max(done, Ordering::Relaxed);
        if done > before {
            self.show(before, done);
        }
    }

    /// Shows the step from `before` to `done` steps.
    fn show(&self, before: usize, done: usize) {
        match &self.output {
            Output::Bar(bar) => bar.inc((done - before) as u64),
            Output::Plain => {
                let total = self.total.max(1);
                // The step that crosses k/PLAIN_LINES of the total prints line k.
                let crossed = |n: usize| n * PLAIN_LINES / total;
                if crossed(done) > crossed(before) {
                    eprintln!(
                        "{}: {done}/{} ({:.0} s)",
                        self.label,
                        self.total,
                        self.started.elapsed().as_secs_f64()
                    );
                }
            }
            Output::Hidden => {}
        }
    }

    /// Steps done so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Output::Bar(bar) = &self.output {
            bar.finish();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Progress;

    #[test]
    fn ticks_from_many_threads_are_all_counted() {
        let p = Progress::hidden();
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| (0..250).for_each(|_| p.tick()));
            }
        });
        assert_eq!(p.done(), 1000);
    }
}
