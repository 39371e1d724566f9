//! Running one case as a child process and judging what it did: its exit (a status, a signal, a
//! time-out), its peak memory (the child's own `VmHWM` at exit, through `BLURLAB_PEAK_FILE`;
//! `ru_maxrss` from `wait4` where it died first), its messages, the files it left, and whether every number it wrote is
//! finite.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What a case did, judged.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Exit status, if it exited.
    pub status: Option<i32>,
    /// The signal that ended it, if one did (and the watchdog did not send it).
    pub signal: Option<i32>,
    /// The watchdog killed it at the time limit.
    pub hung: bool,
    /// It panicked: status 101 or "panicked" on stderr.
    pub panicked: bool,
    /// Wall time, seconds.
    pub seconds: f64,
    /// Peak resident memory, bytes.
    pub peak_bytes: u64,
    /// Whether `peak_bytes` is the child's own report (else `ru_maxrss`, an upper bound).
    pub peak_is_own: bool,
    /// The largest memory the child's work was predicted to need (the budget's largest accepted
    /// prediction, the baseline at least), bytes, where it reported it.
    pub predicted: Option<u64>,
    /// Non-finite numbers in what it wrote: where, if any.
    pub non_finite: Option<String>,
    /// A failed run that left files behind: which.
    pub left_files: Option<String>,
    /// A failure whose stderr does not end in one `error: …` line.
    pub unclear_message: bool,
    /// The last line of stderr (for the report).
    pub message: String,
    /// The signal the harness sent it (its `interrupt`), if it was still running then.
    pub interrupted: Option<i32>,
    /// Its outputs are not one whole set: a failed run changed an input (an older set), an
    /// accepted one left a file cut at the disk's limit or reported success with stdout full,
    /// or concurrent runs left a mix: what.
    pub broken_set: Option<String>,
}

/// How a case is bounded: its time limit, and the signal sent to it at an instant, if any.
pub struct Limits {
    /// Killed (and counted as a hang) past this.
    pub time: Duration,
    /// `(milliseconds after the start, signal)`.
    pub interrupt: Option<(u64, i32)>,
    /// The largest file it may write, bytes (a full disk), if limited.
    pub file_limit: Option<u64>,
    /// Its stdout is `/dev/full`.
    pub stdout_full: bool,
}

/// A child's pid and deadline, for the watchdog.
pub type Watched = Arc<Mutex<Option<(i32, Instant, Arc<AtomicBool>)>>>;

/// Kills each watched child that runs past its deadline; runs until the program ends.
pub fn watchdog(slots: Vec<Watched>) {
    std::thread::spawn(move || loop {
        for slot in &slots {
            let guard = slot.lock().unwrap_or_else(|p| p.into_inner());
            if let Some((pid, deadline, killed)) = guard.as_ref() {
                if Instant::now() > *deadline {
                    killed.store(true, Ordering::SeqCst);
                    // SAFETY: kill(2) has no memory-safety preconditions; the pid is a child
                    // of this process that has not been reaped (its worker clears the slot
                    // before reaping could let the pid be reused).
                    unsafe { libc::kill(*pid, libc::SIGKILL) };
                }
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    });
}

/// The log files of one child: its stdout, stderr and peak-memory report.
pub struct Logs {
    pub folder: PathBuf,
    pub stdout: PathBuf,
    pub stderr: PathBuf,
    pub peak: PathBuf,
}

impl Logs {
    /// Logs in `folder` (created, its peak report removed).
    pub fn in_folder(folder: PathBuf) -> Logs {
        let _ = std::fs::create_dir_all(&folder);
        let logs = Logs {
            stdout: folder.join("stdout"),
            stderr: folder.join("stderr"),
            peak: folder.join("peak"),
            folder,
        };
        let _ = std::fs::remove_file(&logs.peak);
        logs
    }
}

/// A started child and the threads that copy its piped output into the logs (joined by
/// [`Started::finish`]).
pub struct Started {
    pub child: std::process::Child,
    copies: Vec<std::thread::JoinHandle<()>>,
}

impl Started {
    /// Waits for the copies of its output (call once the child has been reaped).
    pub fn finish(self) {
        for c in self.copies {
            let _ = c.join();
        }
    }
}

/// Starts `binary` with `args` in `dir`, its output to `logs`, under the file-size limit and
/// stdout of `limits`. Under a file-size limit the child's stdout and stderr are pipes that this
/// process copies into the logs: the limit holds for every file the child writes, so a log file
/// would be cut too and the message judged lost.
pub fn spawn(binary: &Path, args: &[String], dir: &Path, logs: &Logs, limits: &Limits) -> Started {
    use std::os::unix::process::CommandExt;
    let piped = limits.file_limit.is_some();
    let log = |path: &Path| -> std::io::Result<Stdio> {
        Ok(if piped {
            Stdio::piped()
        } else {
            std::fs::File::create(path)?.into()
        })
    };
    let spawned = (|| {
        let stdout: Stdio = if limits.stdout_full {
            std::fs::OpenOptions::new().write(true).open("/dev/full")?.into()
        } else {
            log(&logs.stdout)?
        };
        let mut command = Command::new(binary);
        command
            .args(args)
            .current_dir(dir)
            .env("HOME", &logs.folder)
            .env("XDG_CONFIG_HOME", &logs.folder)
            .env_remove("BLURLAB_CALIBRATION")
            .env("RAYON_NUM_THREADS", "1")
            .env("BLURLAB_PEAK_FILE", &logs.peak)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(log(&logs.stderr)?);
        if let Some(bytes) = limits.file_limit {
            // SAFETY: runs in the child between fork and exec, calling only setrlimit(2) and
            // signal(2), which are async-signal-safe.
            unsafe {
                command.pre_exec(move || {
                    let limit = libc::rlimit {
                        rlim_cur: bytes as libc::rlim_t,
                        rlim_max: bytes as libc::rlim_t,
                    };
                    libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                    if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
        }
        command.spawn()
    })();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => panic!("cannot start {}: {e}", binary.display()),
    };
    let copy = |from: Option<Box<dyn std::io::Read + Send>>, to: PathBuf| {
        from.map(|mut from| {
            std::thread::spawn(move || {
                if let Ok(mut file) = std::fs::File::create(to) {
                    let _ = std::io::copy(&mut from, &mut file);
                }
            })
        })
    };
    let out = child
        .stdout
        .take()
        .map(|p| Box::new(p) as Box<dyn std::io::Read + Send>);
    let err = child
        .stderr
        .take()
        .map(|p| Box::new(p) as Box<dyn std::io::Read + Send>);
    let copies = [copy(out, logs.stdout.clone()), copy(err, logs.stderr.clone())]
        .into_iter()
        .flatten()
        .collect();
    Started { child, copies }
}

/// Runs `binary` with `args` in `dir` (which holds the case's input `files`), under `limits`,
/// and judges the result. An interrupted run must end with `128 + signal` (or have finished
/// first) and leave no temporary file; what it finished is judged as output.
pub fn run(
    binary: &Path,
    args: &[String],
    dir: &Path,
    files: &[(String, Vec<u8>)],
    limits: Limits,
    slot: &Watched,
) -> Outcome {
    let limit = limits.time;
    let logs = Logs::in_folder(dir.with_extension("logs"));
    let (out_path, err_path, peak_path) = (logs.stdout.clone(), logs.stderr.clone(), logs.peak.clone());
    let started = spawn(binary, args, dir, &logs, &limits);
    let pid = started.child.id() as i32;
    let start = Instant::now();
    let killed = Arc::new(AtomicBool::new(false));
    *slot.lock().unwrap_or_else(|p| p.into_inner()) = Some((pid, start + limit, killed.clone()));
    let sent = Arc::new(AtomicBool::new(false));
    if let Some((ms, signal)) = limits.interrupt {
        let (slot, sent) = (slot.clone(), sent.clone());
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(ms));
            let guard = slot.lock().unwrap_or_else(|p| p.into_inner());
            if guard.as_ref().is_some_and(|g| g.0 == pid) {
                // SAFETY: as the watchdog's: the pid is an unreaped child (its slot still holds it).
                unsafe { libc::kill(pid, signal) };
                sent.store(true, Ordering::SeqCst);
            }
        });
    }
    let (wait_status, max_rss) = wait_for(pid, slot);
    let interrupted = limits.interrupt.map(|(_, s)| s).filter(|_| sent.load(Ordering::SeqCst));
    let seconds = start.elapsed().as_secs_f64();
    started.finish();
    // The child's own peak (VmHWM at exit); a child that never reached its exit (a signal) has
    // only ru_maxrss, which also counts this harness's memory at the spawn.
    let (own_peak, predicted) = read_peak(&peak_path);
    let mut o = Outcome {
        seconds,
        peak_bytes: own_peak.unwrap_or(max_rss),
        peak_is_own: own_peak.is_some(),
        predicted,
        interrupted,
        ..Outcome::default()
    };
    exit_of(&mut o, wait_status, killed.load(Ordering::SeqCst));
    judge(&mut o, args, dir, files, &limits, (&err_path, &out_path));
    o
}

/// The child's own peak-memory report: its peak (`VmHWM`) and the largest memory its work was
/// predicted to need, bytes, where it wrote them.
pub fn read_peak(path: &Path) -> (Option<u64>, Option<u64>) {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut numbers = text.split_whitespace().map(|t| t.parse::<u64>().ok());
    (numbers.next().flatten(), numbers.next().flatten())
}

/// Records how a child ended from its wait status: an exit status, the watchdog's kill (a
/// hang), or another signal than the harness's own interrupt.
pub fn exit_of(o: &mut Outcome, wait_status: i32, killed: bool) {
    if libc::WIFEXITED(wait_status) {
        o.status = Some(libc::WEXITSTATUS(wait_status));
    } else if libc::WIFSIGNALED(wait_status) {
        if killed {
            o.hung = true;
        } else if o.interrupted != Some(libc::WTERMSIG(wait_status)) {
            // Ended by the harness's own signal before blurlab installed its handler (the first
            // millisecond): the default action, judged below by what it left.
            o.signal = Some(libc::WTERMSIG(wait_status));
        }
    }
}

/// Judges a finished run's exit, messages and files (in `dir`, inputs `files`), from its
/// `(stderr, stdout)` logs.
pub fn judge(
    o: &mut Outcome,
    args: &[String],
    dir: &Path,
    files: &[(String, Vec<u8>)],
    limits: &Limits,
    (err_path, out_path): (&Path, &Path),
) {
    let inputs: Vec<String> = files.iter().map(|f| f.0.clone()).collect();
    let inputs = &inputs[..];
    let interrupted = o.interrupted;
    let stderr = std::fs::read_to_string(err_path).unwrap_or_default();
    let stdout = std::fs::read_to_string(out_path).unwrap_or_default();
    o.message = stderr.lines().last().unwrap_or("").chars().take(300).collect();
    o.panicked = o.status == Some(101) || stderr.contains("panicked");
    // `check` and `validate` end with status 1 for a verdict ("not the model", a failing row):
    // their output then is a completed run's, judged as status 0 is.
    let verdict = o.status == Some(1)
        && !stderr.lines().any(|l| l.starts_with("error: "))
        && args.iter().any(|a| a == "check" || a == "validate");
    match o.status {
        Some(0) => o.non_finite = non_finite_in(dir, inputs).or_else(|| non_finite_stdout(&stdout, args)),
        Some(1) if verdict => o.non_finite = non_finite_in(dir, inputs).or_else(|| non_finite_stdout(&stdout, args)),
        Some(1) | Some(2) => {
            // One `error: …` line (clap adds its usage lines after it; progress lines may
            // come before).
            o.unclear_message = stderr.lines().filter(|l| l.starts_with("error: ")).count() != 1;
            if let Some(line) = stderr.lines().find(|l| l.starts_with("error: ")) {
                o.message = line.chars().take(300).collect();
            }
            let left = outputs(dir, inputs);
            // With stdout full, the report of a whole set is what failed: the set may stay.
            let reporting = limits.stdout_full && o.message.contains("cannot write stdout");
            if !left.is_empty() && !reporting {
                o.left_files = Some(left.join(", "));
            }
            if !reporting {
                o.broken_set = changed_input(dir, files);
            }
        }
        _ => {}
    }
    if o.status == Some(0) {
        o.broken_set = full_disk_success(dir, inputs, limits);
    }
    if interrupted.is_some() {
        let temporaries: Vec<String> = outputs(dir, inputs)
            .into_iter()
            .filter(|rel| {
                Path::new(rel)
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.') && n.to_string_lossy().contains(".tmp"))
            })
            .collect();
        if !temporaries.is_empty() {
            o.left_files = Some(temporaries.join(", "));
        }
    }
}

/// The first input file (an older output set among them) a failed run changed.
fn changed_input(dir: &Path, files: &[(String, Vec<u8>)]) -> Option<String> {
    files
        .iter()
        .filter(|(_, bytes)| bytes != crate::parts::FIFO && bytes != crate::parts::FOLDER)
        .find(|(name, bytes)| std::fs::read(dir.join(name)).ok().as_ref() != Some(bytes))
        .map(|(name, _)| format!("a failed run changed or removed {name}"))
}

/// What is wrong with a run that exited 0 on a full disk: a file as long as the file-size
/// limit (a write cut there), or success reported with stdout on `/dev/full`.
fn full_disk_success(dir: &Path, inputs: &[String], limits: &Limits) -> Option<String> {
    if limits.stdout_full {
        return Some("exit 0 though stdout is /dev/full".into());
    }
    let limit = limits.file_limit?;
    outputs(dir, inputs).into_iter().find_map(|rel| {
        let len = std::fs::metadata(dir.join(&rel)).map(|m| m.len()).unwrap_or(0);
        (len >= limit).then(|| format!("{rel} is {len} bytes, cut at the disk's limit of {limit}"))
    })
}

/// Reaps `pid` with `wait4`, returning its wait status and peak resident bytes, and clears the
/// watchdog's slot first so the pid is never signalled after it could be reused.
fn wait_for(pid: i32, slot: &Watched) -> (i32, u64) {
    let mut status = 0;
    // SAFETY: rusage is plain old data, valid when zeroed.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: WNOWAIT via waitid would also do; here wait4 with WNOHANG on our own child,
        // writing into the two locals above.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        if r < 0 {
            panic!("wait4({pid}) failed: {}", std::io::Error::last_os_error());
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    *slot.lock().unwrap_or_else(|p| p.into_inner()) = None;
    // Linux reports ru_maxrss in KiB.
    (status, usage.ru_maxrss.max(0) as u64 * 1024)
}

/// Files under `dir` that are not inputs (relative paths, sorted).
pub fn outputs(dir: &Path, inputs: &[String]) -> Vec<String> {
    let mut out = vec![];
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let rel = path.strip_prefix(dir).unwrap_or(&path).display().to_string();
            if !inputs.contains(&rel) {
                out.push(rel);
            }
        }
    }
    out.sort();
    out
}

/// The first output file holding a non-finite number, with where.
fn non_finite_in(dir: &Path, inputs: &[String]) -> Option<String> {
    outputs(dir, inputs).into_iter().find_map(|rel| {
        let path: PathBuf = dir.join(&rel);
        let found = match path.extension().and_then(|e| e.to_str()) {
            Some("npy") => non_finite_npy(&path),
            Some("exr") => non_finite_exr(&path),
            Some("json") => non_finite_json(&path),
            Some("csv") => std::fs::read_to_string(&path).ok().and_then(|t| non_finite_csv(&t)),
            _ => None,
        };
        found.map(|f| format!("{rel}: {f}"))
    })
}

fn non_finite_npy(path: &Path) -> Option<String> {
    use ndarray_npy::ReadNpyExt;
    let file = std::fs::File::open(path).ok()?;
    match ndarray::ArrayD::<f64>::read_npy(file) {
        Ok(a) => a
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| format!("element {i} = {}", a.iter().nth(i).unwrap())),
        Err(e) => Some(format!("unreadable: {e}")),
    }
}

fn non_finite_exr(path: &Path) -> Option<String> {
    use exr::prelude::*;
    let image = match read_all_flat_layers_from_file(path) {
        Ok(i) => i,
        Err(e) => return Some(format!("unreadable: {e}")),
    };
    for layer in &image.layer_data {
        for channel in &layer.channel_data.list {
            // Depth is +∞ where a ray hits nothing (the documented encoding, README); only there.
            let name = channel.name.to_string();
            let depth = name == "Z" || name.ends_with(".Z");
            let fine = |x: f32| x.is_finite() || (depth && x == f32::INFINITY);
            let bad = match &channel.sample_data {
                FlatSamples::F16(v) => v.iter().position(|x| !fine(x.to_f32())),
                FlatSamples::F32(v) => v.iter().position(|x| !fine(*x)),
                FlatSamples::U32(_) => None,
            };
            if let Some(i) = bad {
                let name = layer
                    .attributes
                    .layer_name
                    .as_ref()
                    .map(|n| n.to_string())
                    .unwrap_or_default();
                return Some(format!("layer `{name}` channel {} sample {i}", channel.name));
            }
        }
    }
    None
}

/// JSON keys whose value may be `null` because the field is optional in its type: the model's
/// absent components (`psf` sidecars); besides these, [`non_finite_json`] allows the reference's
/// figures when no reference was asked for (`summary.json`, checked against
/// `reference_samples`), the PSNR of identical images (`rmse_blurred` = 0) and the hybrid entry
/// of a run without one. serde_json writes a non-finite f64 as `null`, so any other `null` is a
/// non-finite number.
const OPTIONAL: &[&str] = &[
    "disc",
    "focal-plane",
    "shutter",
    "reference",
    "vector",
    "angle",
    "velocity",
    "acceleration",
    "phase",
    "start",
    "motion",
    "length",
    "open",
    "close",
    "ramp",
    "half-width",
];
const REFERENCE_ONLY: &[&str] = &[
    "seconds_reference",
    "reference_samples",
    "rmse_blurred",
    "psnr_blurred",
    "rmse_instantaneous",
];

fn non_finite_json(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let value: serde_json::Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => return Some(format!("unreadable: {e}")),
    };
    let has_reference = value.get("reference_samples").is_some_and(|v| !v.is_null());
    let identical = value.get("rmse_blurred").and_then(|v| v.as_f64()) == Some(0.0);
    // The hybrid entry is `null` when no hybrid render was asked for, which is exactly when the
    // run wrote no `hybrid.png` beside the summary.
    let no_hybrid = path.parent().is_some_and(|d| !d.join("hybrid.png").exists());
    // Which keys may hold `null` here (skipped, so that a later `null` is still found).
    let may_be_null = |at: &str, key: &str| {
        OPTIONAL.contains(&key)
            || (!has_reference && REFERENCE_ONLY.contains(&key))
            || (at.is_empty() && identical && key == "psnr_blurred")
            || (at.is_empty() && no_hybrid && key == "hybrid")
    };
    let mut found = None;
    walk_json(&value, "", &may_be_null, &mut found);
    found
}

fn walk_json(v: &serde_json::Value, at: &str, may_be_null: &dyn Fn(&str, &str) -> bool, found: &mut Option<String>) {
    use serde_json::Value;
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                if x.is_null() && !may_be_null(at, k) && found.is_none() {
                    *found = Some(format!("`{at}.{k}` is null"));
                }
                walk_json(x, &format!("{at}.{k}"), may_be_null, found);
            }
        }
        Value::Array(items) => {
            for (i, x) in items.iter().enumerate() {
                if x.is_null() && found.is_none() {
                    *found = Some(format!("`{at}[{i}]` is null"));
                }
                walk_json(x, &format!("{at}[{i}]"), may_be_null, found);
            }
        }
        _ => {}
    }
}

/// A non-finite cell in CSV text: any `NaN` or `inf`, except `inf` in a column named `depth`
/// (the samples' background depth, as in the EXR's Z).
fn non_finite_csv(text: &str) -> Option<String> {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next()?.split(',').collect();
    for (row, line) in lines.enumerate() {
        for (column, cell) in line.split(',').enumerate() {
            let t = cell.trim().trim_start_matches(['-', '+']).to_ascii_lowercase();
            let depth = header.get(column) == Some(&"depth") && cell.trim() == "inf";
            if (t == "nan" || t == "inf" || t == "infinity") && !depth {
                return Some(format!(
                    "row {row}, column `{}` holds `{cell}`",
                    header.get(column).unwrap_or(&"?")
                ));
            }
        }
    }
    None
}

/// A `NaN` or `inf` token on stdout, case-insensitive, other than one of the case's own
/// arguments echoed back (`render crossing --out nan` prints the folder `nan`).
fn non_finite_stdout(text: &str, args: &[String]) -> Option<String> {
    let token = text
        .split(|c: char| c.is_whitespace() || c == ',' || c == '=' || c == '(' || c == ')' || c == '[' || c == ']')
        .find(|t| {
            let bare = t.trim_start_matches(['-', '+']).to_ascii_lowercase();
            (bare == "nan" || bare == "inf" || bare == "infinity") && !args.iter().any(|a| a == t)
        })?;
    Some(format!("stdout holds `{token}`"))
}
