//! Progress bars on stderr (indicatif) for long jobs: off in the library unless the program
//! turns them on ([`enable`]; the CLI does), and shown only once a job has run for a second, so
//! quick jobs and tests print nothing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

static ENABLED: AtomicBool = AtomicBool::new(false);

/// Turns progress bars on for this process.
pub fn enable() {
    ENABLED.store(true, Ordering::Relaxed);
}

/// A job's progress bar: `inc` from any thread.
pub struct Bar {
    bar: indicatif::ProgressBar,
    start: Instant,
    shown: AtomicBool,
}

/// Delay before a bar appears.
pub const DELAY: Duration = Duration::from_secs(1);

impl Bar {
    /// A bar for `len` steps labelled `label`.
    pub fn new(len: u64, label: &str) -> Bar {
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
        }
    }

    /// Advances by `n` steps; past [`DELAY`] the bar starts drawing on stderr.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
        if !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() > DELAY
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
