//! Running concurrent runs (the family of [`crate::disk::together_case`]): every command line at
//! once in one folder, each child judged as a lone run is, and then the folder: every run must
//! succeed, no temporary may be left, and what is left must be one run's whole set.

use crate::check::{exit_of, judge, outputs, spawn, Limits, Logs, Outcome};
use std::path::Path;
use std::time::{Duration, Instant};

/// Runs `lines` of `binary` at once in `dir` (holding the input `files`), each killed past
/// `time`, and judges them together.
pub fn run(binary: &Path, lines: &[Vec<String>], dir: &Path, files: &[(String, Vec<u8>)], time: Duration) -> Outcome {
    let limits = Limits {
        time,
        interrupt: None,
        file_limit: None,
        stdout_full: false,
    };
    let logs: Vec<Logs> = (0..lines.len())
        .map(|k| Logs::in_folder(dir.with_extension(format!("logs{k}"))))
        .collect();
    let start = Instant::now();
    let children: Vec<crate::check::Started> = lines
        .iter()
        .zip(&logs)
        .map(|(args, logs)| spawn(binary, args, dir, logs, &limits))
        .collect();
    let ended = wait_all(&children, start + time);
    for c in children {
        c.finish();
    }
    let outcomes: Vec<Outcome> = ended
        .into_iter()
        .zip(lines.iter().zip(&logs))
        .map(|((wait_status, rss, seconds, killed), (args, logs))| {
            let (own, predicted) = crate::check::read_peak(&logs.peak);
            let mut o = Outcome {
                seconds,
                peak_bytes: own.unwrap_or(rss),
                peak_is_own: own.is_some(),
                predicted,
                ..Outcome::default()
            };
            exit_of(&mut o, wait_status, killed);
            judge(&mut o, args, dir, files, &limits, (&logs.stderr, &logs.stdout));
            o
        })
        .collect();
    merge(outcomes, dir, files)
}

/// Reaps every child (killing those still running at `deadline`): per child its wait status,
/// peak resident bytes (`ru_maxrss`), seconds, and whether it was killed.
fn wait_all(children: &[crate::check::Started], deadline: Instant) -> Vec<(i32, u64, f64, bool)> {
    let start = Instant::now();
    let mut ended: Vec<Option<(i32, u64, f64, bool)>> = vec![None; children.len()];
    let mut killed = vec![false; children.len()];
    while ended.iter().any(|e| e.is_none()) {
        for (k, child) in children.iter().enumerate() {
            if ended[k].is_some() {
                continue;
            }
            let pid = child.child.id() as i32;
            let mut status = 0;
            // SAFETY: rusage is plain old data, valid when zeroed; wait4 writes into the locals.
            let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
            let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
            if r == pid {
                let rss = usage.ru_maxrss.max(0) as u64 * 1024;
                ended[k] = Some((status, rss, start.elapsed().as_secs_f64(), killed[k]));
            } else if r < 0 {
                panic!("wait4({pid}) failed: {}", std::io::Error::last_os_error());
            } else if Instant::now() > deadline && !killed[k] {
                killed[k] = true;
                // SAFETY: kill(2) on our own child, not yet reaped (so its pid is not reused).
                unsafe { libc::kill(pid, libc::SIGKILL) };
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    ended.into_iter().flatten().collect()
}

/// One outcome for the runs together: the first failing run's (or the first's), with the
/// largest peak and time; a failure or a mixed set is a broken set, a temporary (or a staged
/// folder) a left file.
fn merge(outcomes: Vec<Outcome>, dir: &Path, files: &[(String, Vec<u8>)]) -> Outcome {
    let count = outcomes.len();
    let failing = outcomes.iter().position(|o| o.status != Some(0)).unwrap_or(0);
    let peak = outcomes.iter().map(|o| o.peak_bytes).max().unwrap_or(0);
    let seconds = outcomes.iter().map(|o| o.seconds).fold(0.0, f64::max);
    let hung = outcomes.iter().any(|o| o.hung);
    let mut o = outcomes.into_iter().nth(failing).unwrap_or_default();
    (o.peak_bytes, o.seconds, o.hung) = (peak, seconds, hung);
    let inputs: Vec<String> = files.iter().map(|f| f.0.clone()).collect();
    if o.status != Some(0) {
        o.broken_set = Some(format!(
            "run {} of {count} exited {:?}: {}",
            failing + 1,
            o.status,
            o.message
        ));
    } else {
        o.broken_set = crate::disk::mixed_set(dir);
    }
    let temporaries: Vec<String> = outputs(dir, &inputs)
        .into_iter()
        .filter(|rel| rel.contains("/.") || rel.starts_with('.'))
        .filter(|rel| rel.contains(".tmp") || rel.contains(".swap-"))
        .collect();
    if !temporaries.is_empty() {
        o.left_files = Some(temporaries.join(", "));
    }
    o
}
