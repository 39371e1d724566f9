//! Progress on stderr for long jobs: off in the library unless the program turns it on
//! ([`enable`]; the CLI does), and shown only once a job has run for a second, so quick jobs and
//! tests print nothing. On a terminal it is a bar (indicatif); otherwise (a log file, CI) it is
//! one line per tenth of the job, so a long command is never silent.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

static ENABLED: AtomicBool = AtomicBool::new(false);

/// Set by [`interrupt`]: the long loops (the renderer's rows and pixels) skip their work once it
/// is set, and [`check_interrupt`] turns it into [`Error::Interrupted`](crate::Error) at the
/// end of each stage. One flag for the process: an embedding program (the Python module on
/// Ctrl-C) stops every job in flight, then [`clear_interrupt`]s.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Asks every job in flight to stop as soon as it can (its result is an error).
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::Relaxed);
}

/// Lets jobs run again after an [`interrupt`].
pub fn clear_interrupt() {
    INTERRUPTED.store(false, Ordering::Relaxed);
}

/// Whether an [`interrupt`] is pending: a loop's step returns at once when it is.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// [`Error::Interrupted`](crate::Error) if an [`interrupt`] is pending, so that a stage whose
/// loops skipped their work does not return it as a result.
pub fn check_interrupt() -> crate::Result<()> {
    if interrupted() {
        return Err(crate::Error::Interrupted);
    }
    Ok(())
}

/// Turns progress bars on for this process.
pub fn enable() {
    ENABLED.store(true, Ordering::Relaxed);
}

/// What the bars made now belong to (a figure of the demo, a target of a report), prefixed to
/// their labels: a long job's lines then say which part they count.
static CONTEXT: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());

/// Names the part of a long job that the bars made from now on belong to (`""` for none).
pub fn set_context(context: &str) {
    if let Ok(mut c) = CONTEXT.lock() {
        *c = context.to_string();
    }
}

/// A job's progress bar: `inc` from any thread.
pub struct Bar {
    bar: indicatif::ProgressBar,
    start: Instant,
    shown: AtomicBool,
    /// Print lines instead of drawing (stderr is not a terminal).
    lines: bool,
    label: String,
    len: u64,
    done: AtomicU64,
    /// Tenths of the job already reported as lines.
    reported: AtomicU64,
}

/// Delay before a bar appears.
pub const DELAY: Duration = Duration::from_secs(1);

impl Bar {
    /// A bar for `len` steps labelled `label`.
    pub fn new(len: u64, label: &str) -> Bar {
        let label = match CONTEXT.lock().map(|c| c.clone()) {
            Ok(c) if !c.is_empty() => format!("{c}: {label}"),
            _ => label.to_string(),
        };
        let label = label.as_str();
        let bar = indicatif::ProgressBar::with_draw_target(Some(len), indicatif::ProgressDrawTarget::hidden());
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed} (eta {eta})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(label.to_string());
        Bar {
            bar,
            start: Instant::now(),
            shown: AtomicBool::new(!ENABLED.load(Ordering::Relaxed)),
            lines: !std::io::stderr().is_terminal(),
            label: label.to_string(),
            len: len.max(1),
            done: AtomicU64::new(0),
            reported: AtomicU64::new(0),
        }
    }

    /// Advances by `n` steps; past [`DELAY`] the bar starts drawing on stderr.
    pub fn inc(&self, n: u64) {
        if self.lines {
            self.line(n);
            return;
        }
        self.bar.inc(n);
        if !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() > DELAY
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
    }
}

impl Bar {
    /// Without a terminal: once past [`DELAY`], one line each time the job passes a tenth.
    fn line(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        let tenth = (10 * done / self.len).min(10);
        let enabled = ENABLED.load(Ordering::Relaxed);
        if !enabled || self.start.elapsed() <= DELAY {
            return;
        }
        let before = self.reported.fetch_max(tenth, Ordering::Relaxed);
        if tenth > before {
            // Progress is best effort: a closed stderr is not an error of the job.
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "{}: {done}/{} ({} %) after {:.1} s",
                self.label,
                self.len,
                100 * done.min(self.len) / self.len,
                self.start.elapsed().as_secs_f64()
            );
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// Wall-clock time of a job's named stages, in order (`blurlab blur --timings`): each
/// [`Stages::lap`] closes the stage that ran since the previous one.
#[derive(Debug, Clone)]
pub struct Stages {
    /// `(stage, seconds)` in the order they ran.
    pub list: Vec<(&'static str, f64)>,
    last: Instant,
}

impl Default for Stages {
    fn default() -> Self {
        Stages::new()
    }
}

impl Stages {
    /// Starts the clock.
    pub fn new() -> Stages {
        Stages {
            list: vec![],
            last: Instant::now(),
        }
    }

    /// Ends stage `name` now (it began at the previous lap, or at [`Stages::new`]).
    pub fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        self.list.push((name, (now - self.last).as_secs_f64()));
        self.last = now;
    }

    /// Seconds of all stages.
    pub fn total(&self) -> f64 {
        self.list.iter().map(|s| s.1).sum()
    }

    /// A table of the stages: seconds and share of the total.
    pub fn table(&self) -> String {
        let total = self.total().max(f64::MIN_POSITIVE);
        let mut s = String::new();
        for (name, t) in &self.list {
            s += &format!("{name:<28} {:>9.1} ms  {:>5.1} %\n", t * 1e3, 100.0 * t / total);
        }
        s + &format!("{:<28} {:>9.1} ms\n", "total", total * 1e3)
    }
}

#[cfg(test)]
mod tests {
    use crate::progress::{set_context, Bar};

    #[test]
    fn a_bar_made_within_a_context_names_it() {
        set_context("fig7b");
        let named = Bar::new(4, "reference");
        set_context("");
        let plain = Bar::new(4, "reference");
        assert_eq!(named.label, "fig7b: reference");
        assert_eq!(plain.label, "reference");
    }
}
