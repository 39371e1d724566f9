//! The fuzzing harness: runs generated cases (`cases.rs`) through the `blurlab` binary as child
//! processes, judges each (`check.rs`: panics, aborts, hangs, peak memory against the budget the
//! case ran under, non-finite outputs, files left by failures, unclear messages), and writes
//! `reports/fuzz.md`. Run:
//!
//! ```text
//! cargo build --release && cargo run --release -p blurlab-lab --bin fuzz -- --cases 100000
//! cargo run --release -p blurlab-lab --bin fuzz -- --replay 4242   # one case, to debug
//! ```
//!
//! The suite's own fuzz tests (`tests/spec_fuzz.rs`, `tests/scene_fuzz.rs` of the library) run in process and
//! take seconds; this program runs the whole binary, so it also sees aborts, signals, exit
//! statuses, stdout and the files on disk.

mod cases;
mod check;
mod disk;
mod leaves;
mod options;
mod parts;
mod paths;
mod report;
mod soup;
mod together;

use clap::Parser;
use options::{Options, Record, BUDGETS};
use parts::Assets;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn main() -> std::process::ExitCode {
    let options = Options::parse();
    match run(&options) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            blurlab::errln!("error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(o: &Options) -> Result<(), String> {
    let binary = match &o.binary {
        Some(b) => b.clone(),
        None => std::env::current_exe()
            .map_err(|e| e.to_string())?
            .with_file_name("blurlab"),
    };
    if !binary.is_file() {
        return Err(format!(
            "`--binary` {}: no such file (build it: cargo build --release)",
            binary.display()
        ));
    }
    let assets = make_assets(&binary)?;
    if let Some(index) = o.replay {
        return replay(o, index, &assets);
    }
    let source = report::source_version();
    let started = Instant::now();
    let records = run_all(o, &binary, &assets);
    let elapsed = started.elapsed();
    let text = report::markdown(o, &source, &records, elapsed, jobs(o));
    blurlab::io::write_atomic(&o.out, text.as_bytes()).map_err(|e| e.to_string())?;
    blurlab::outln!("{}", report::summary_line(&records, elapsed));
    Ok(())
}

fn jobs(o: &Options) -> usize {
    o.jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2))
        .max(1)
}

/// The budget case `index` runs under.
fn budget_of(seed: u64, index: u64) -> (&'static str, u64) {
    BUDGETS[(seed.wrapping_add(index.wrapping_mul(0x2545_F491_4F6C_DD1D)) >> 60) as usize % BUDGETS.len()]
}

/// The full argument list of case `index`: the budget first, then the case's own.
fn command_line(o: &Options, index: u64, case: &cases::Case) -> Vec<String> {
    with_budget(o, index, &case.args)
}

/// `args` after `--max-memory` and case `index`'s budget.
fn with_budget(o: &Options, index: u64, args: &[String]) -> Vec<String> {
    let mut line = vec!["--max-memory".to_string(), budget_of(o.seed, index).0.to_string()];
    line.extend(args.iter().cloned());
    line
}

fn replay(o: &Options, index: u64, assets: &Assets) -> Result<(), String> {
    let case = cases::generate(o.seed, index, assets);
    let into = o
        .into
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("blurlab-fuzz-case-{index}")));
    prepare(&into, &case).map_err(|e| format!("{}: {e}", into.display()))?;
    let quote = |args: &[String]| -> String {
        let quoted: Vec<String> = args.iter().map(|a| format!("'{}'", a.replace('\'', "'\\''"))).collect();
        format!("blurlab {}", quoted.join(" "))
    };
    // The conditions the case ran under, as a shell gives them.
    let mut under = String::new();
    if let Some(bytes) = case.file_limit {
        under.push_str(&format!("trap '' XFSZ; ulimit -f {:.3}; ", bytes as f64 / 1024.0));
    }
    let redirect = if case.stdout_full { " > /dev/full" } else { "" };
    let mut lines = vec![quote(&command_line(o, index, &case))];
    lines.extend(case.together.iter().map(|args| quote(&with_budget(o, index, args))));
    let joined = if lines.len() > 1 {
        format!("{} & wait", lines.join(" & "))
    } else {
        lines.join("")
    };
    blurlab::outln!("cd {} && ({under}{joined}{redirect})", into.display());
    if case.file_limit.is_some_and(|b| b % 1024 != 0) {
        blurlab::outln!(
            "(the case's limit is {} bytes; ulimit counts whole KiB)",
            case.file_limit.unwrap_or(0)
        );
    }
    Ok(())
}

/// Empties `dir` and writes the case's input files into it.
fn prepare(dir: &Path, case: &cases::Case) -> std::io::Result<()> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir)?;
    for (name, bytes) in &case.files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        if bytes == parts::FIFO {
            make_fifo(&path)?;
        } else if bytes == parts::FOLDER {
            std::fs::create_dir_all(&path)?;
        } else {
            std::fs::write(path, bytes)?;
        }
    }
    Ok(())
}

/// A named pipe at `path` (`mkfifo`; std has no call for it).
fn make_fifo(path: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let name = std::ffi::CString::new(path.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    // SAFETY: `name` is a valid NUL-terminated path for the call's duration.
    if unsafe { libc::mkfifo(name.as_ptr(), 0o600) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Runs every case on `jobs` workers, with a watchdog for time-outs; returns the records in
/// index order.
fn run_all(o: &Options, binary: &Path, assets: &Assets) -> Vec<Record> {
    let jobs = jobs(o);
    let scratch = std::env::temp_dir().join(format!("blurlab-fuzz-{}", std::process::id()));
    let slots: Vec<check::Watched> = (0..jobs).map(|_| Arc::new(Mutex::new(None))).collect();
    check::watchdog(slots.clone());
    let next = AtomicU64::new(0);
    let records = Mutex::new(Vec::with_capacity(o.cases as usize));
    let started = Instant::now();
    std::thread::scope(|s| {
        for (worker, slot) in slots.iter().enumerate() {
            let (next, records, scratch) = (&next, &records, &scratch);
            s.spawn(move || {
                let dir = scratch.join(format!("w{worker}")).join("case");
                loop {
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    if index >= o.cases {
                        break;
                    }
                    let record = run_case(o, binary, assets, index, &dir, slot);
                    let mut all = records.lock().unwrap_or_else(|p| p.into_inner());
                    all.push(record);
                    if all.len() % 2000 == 0 {
                        let done = all.len() as f64;
                        let rate = done / started.elapsed().as_secs_f64();
                        blurlab::errln!(
                            "{done} of {} cases, {rate:.0}/s, {:.0} s left",
                            o.cases,
                            (o.cases as f64 - done) / rate
                        );
                    }
                }
            });
        }
    });
    let _ = std::fs::remove_dir_all(&scratch);
    let mut records = records.into_inner().unwrap_or_else(|p| p.into_inner());
    records.sort_by_key(|r| r.index);
    records
}

fn run_case(o: &Options, binary: &Path, assets: &Assets, index: u64, dir: &Path, slot: &check::Watched) -> Record {
    let case = cases::generate(o.seed, index, assets);
    if let Err(e) = prepare(dir, &case) {
        panic!("cannot prepare {}: {e}", dir.display());
    }
    let args = command_line(o, index, &case);
    let time = Duration::from_secs(o.timeout);
    let outcome = if case.together.is_empty() {
        let limits = check::Limits {
            time,
            interrupt: case.interrupt,
            file_limit: case.file_limit,
            stdout_full: case.stdout_full,
        };
        check::run(binary, &args, dir, &case.files, limits, slot)
    } else {
        let mut lines = vec![args.clone()];
        lines.extend(case.together.iter().map(|a| with_budget(o, index, a)));
        together::run(binary, &lines, dir, &case.files, time)
    };
    Record {
        index,
        family: case.family,
        budget: budget_of(o.seed, index).1,
        args,
        outcome,
    }
}

/// The valid files cases start from, made by the binary under test (so they are what it
/// writes): a 48 px chart as 8- and 16-bit PNG and as EXR, and a 768 px 16-bit chart.
fn make_assets(binary: &Path) -> Result<Assets, String> {
    let dir = std::env::temp_dir().join(format!("blurlab-fuzz-assets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let make = |args: &[&str]| -> Result<(), String> {
        let status = std::process::Command::new(binary)
            .args(args)
            .current_dir(&dir)
            .output()
            .map_err(|e| e.to_string())?;
        if status.status.success() {
            Ok(())
        } else {
            Err(format!("blurlab {args:?}: {}", String::from_utf8_lossy(&status.stderr)))
        }
    };
    make(&["chart", "--out", "c8.png", "--size", "48"])?;
    make(&["chart", "--out", "c16.png", "--size", "48", "--bits", "16"])?;
    make(&["chart", "--out", "c.exr", "--size", "48"])?;
    make(&["chart", "--out", "large.png", "--size", "768", "--bits", "16"])?;
    let read = |name: &str| std::fs::read(dir.join(name)).map_err(|e| format!("{name}: {e}"));
    let assets = Assets {
        png8: read("c8.png")?,
        png16: read("c16.png")?,
        exr: read("c.exr")?,
        large: read("large.png")?,
    };
    let _ = std::fs::remove_dir_all(&dir);
    Ok(assets)
}
