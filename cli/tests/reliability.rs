//! Hostile environments and budgets: work past the memory budget refused before it starts,
//! stdout that is closed or full, multi-file outputs written as a set, stale files of an earlier
//! run removed, a panic's one line, and a signal's clean stop. The bad-input table is
//! `tests/corpus.rs`.

mod common;

use common::{files, run_in as run, temp_dir};
use std::process::Stdio;

#[test]
fn work_past_the_budget_is_refused_before_it_starts() {
    let dir = temp_dir("budget");
    assert_eq!(run(&dir, &["chart", "--out", "big.png", "--size", "1024"]).0, 0);
    assert_eq!(run(&dir, &["chart", "--out", "small.png", "--size", "32"]).0, 0);
    let wide = "[camera]\nposition = [0.0, 2.0, 7.0]\nlook-at = [0.0, 0.0, 0.0]\nfov = 38\nwidth = 2000\nheight = 1000\nsamples = 2\n";
    std::fs::write(dir.join("wide.toml"), wide).unwrap();
    std::fs::write(dir.join("huge.toml"), wide.replace("samples = 2", "samples = 64")).unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        // Memory: predicted from sizes alone, against --max-memory.
        (
            &["--max-memory", "16MiB", "chart", "--out", "c.png", "--size", "2048"],
            &["size", "2048", "memory budget"],
        ),
        (
            &[
                "--max-memory",
                "16MiB",
                "blur",
                "big.png",
                "--motion",
                "uniform:length=3",
                "--out",
                "o.png",
            ],
            &["input", "1024×1024", "memory budget"],
        ),
        (
            &["--max-memory", "1GiB", "render", "huge.toml", "--out", "r"],
            &["camera", "64²", "memory budget"],
        ),
        (&["--max-memory", "lots", "specs"], &["max-memory", "lots"]),
        // An engine's own buffers: overlap-save's tiles for a 736 px line.
        (
            &[
                "--max-memory",
                "48MiB",
                "blur",
                "small.png",
                "--motion",
                "uniform:length=736",
                "--engine",
                "overlap-save",
                "--out",
                "o.exr",
            ],
            &["engine", "overlap-save", "memory budget"],
        ),
        // Work: PSFs whose pieces or cells would run out of memory, references of absurd length.
        (
            &["psf", "harmonic:amplitude=2,period=1e-8", "--out", "p.npy"],
            &["motion", "turning points"],
        ),
        (
            &["psf", "arc:radius=2,sweep=1e12", "--out", "p.npy"],
            &["motion", "turning points"],
        ),
        (
            &[
                "psf",
                "uniform:length=5",
                "multi:count=100000000,period=0.01,open=0.005",
                "--out",
                "p.npy",
            ],
            &["shutter.count", "100000000"],
        ),
        (
            &["psf", "disc:radius=2000", "--supersample", "64", "--out", "p.npy"],
            &["supersample", "64", "cells"],
        ),
        (
            &["psf", "uniform:length=1e300", "--out", "p.npy"],
            &["1e300", "max-extent"],
        ),
        (
            &["render", "wide.toml", "--out", "r", "--reference", "4096"],
            &["reference", "4096", "primary rays"],
        ),
        (
            &["render", "wide.toml", "--out", "r.png", "--reference", "4096"],
            &["reference", "4096", "primary rays"],
        ),
    ];
    common::assert_refused(&dir, cases);
}

#[test]
fn closed_or_full_stdout_does_not_panic() {
    // The reader goes away: the command ends quietly, status 0.
    for args in [&["paths", "fig7"][..], &["specs"], &["scenes"]] {
        let mut child = common::blurlab_command()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // A full device is an I/O failure: status 1, stdout named; `--help` too (it had exited 0).
    for args in [&["specs"][..], &["--help"], &["sfr", "--help"]] {
        let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
            break;
        };
        let o = common::blurlab_command().args(args).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("stdout") && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn multi_file_outputs_are_written_as_a_set() {
    let dir = temp_dir("set");
    std::fs::write(dir.join("a-file"), "not a folder").unwrap();
    assert_eq!(run(&dir, &["chart", "--out", "c.png", "--size", "32"]).0, 0);
    let before = files(&dir);
    // The second file of each set cannot be written (its folder would be inside a file): exit
    // 1, the path named, and the first file not written either.
    let cases: &[&[&str]] = &[
        &["mtf", "uniform:length=3", "--out", "m.png", "--csv", "a-file/m.csv"],
        &[
            "blur",
            "c.png",
            "--motion",
            "uniform:length=3",
            "--out",
            "b.png",
            "--spectra",
            "a-file/spectra",
        ],
        &["psf", "uniform:length=3", "--out", "a-file/p.npy"],
        &["render", "disc", "--out", "r.png", "--samples", "a-file/s.csv"],
    ];
    for args in cases {
        let (code, err) = run(&dir, args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("a-file"), "{args:?}: {err}");
        assert_eq!(files(&dir), before, "{args:?} left part of its set");
    }
    // A set whose later file is a folder (a sidecar, a reference image) leaves the earlier
    // files of the set unwritten, and an earlier run's set whole.
    std::fs::create_dir_all(dir.join("p.json")).unwrap();
    let (code, err) = run(&dir, &["psf", "uniform:length=3", "--out", "p.npy"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("p.json") && err.contains("folder"), "{err}");
    assert!(!dir.join("p.npy").exists(), "the .npy of a set whose sidecar failed");
    // An earlier run's image, marked so that a replacement by the same pixels would show.
    std::fs::write(dir.join("r.png"), "the earlier set").unwrap();
    std::fs::create_dir_all(dir.join("r-reference.png")).unwrap();
    let (code, err) = run(&dir, &["render", "disc", "--out", "r.png", "--reference", "2"]);
    assert_eq!(code, 1, "{err}");
    let kept = std::fs::read_to_string(dir.join("r.png")).unwrap_or_default();
    assert_eq!(kept, "the earlier set", "r.png replaced by a failed set");
    std::fs::remove_dir(dir.join("r-reference.png")).unwrap();
    std::fs::remove_dir(dir.join("p.json")).unwrap();
    std::fs::remove_file(dir.join("r.png")).unwrap();
    // validate with its gallery folder blocked by a file writes nothing.
    std::fs::create_dir_all(dir.join("v")).unwrap();
    std::fs::write(dir.join("v/mtf"), "blocks the gallery").unwrap();
    let (code, err) = run(&dir, &["validate", "--out", "v"]);
    assert_eq!(code, 1, "{err}");
    assert!(!dir.join("v/validation.md").exists() && !dir.join("v/mtf-gallery.md").exists());
}

#[test]
fn a_reused_folder_keeps_only_this_runs_files_and_no_stale_temporaries() {
    let dir = temp_dir("stale");
    let (code, err) = run(&dir, &["render", "disc", "--out", "run", "--reference", "2"]);
    assert_eq!(code, 0, "{err}");
    assert!(dir.join("run/reference.png").is_file() && dir.join("run/error.png").is_file());
    // A temporary file an interrupted run left beside an output.
    std::fs::write(dir.join("run/.summary.json.tmp4242"), "half written").unwrap();
    let (code, err) = run(&dir, &["render", "disc", "--out", "run"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        files(&dir.join("run")),
        ["blurred.png", "instantaneous.png", "render.exr", "summary.json"],
        "the reference and error map of the first run are gone, and so is the temporary file"
    );
}

#[test]
fn a_panic_is_one_line_and_status_101() {
    let o = common::blurlab_command()
        .arg("specs")
        .env("BLURLAB_PANIC_FOR_TEST", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(101), "{err}");
    assert_eq!(err.lines().count(), 1, "one line, not Rust's panic message: {err}");
    assert!(
        err.starts_with("error: internal error") && err.contains("main.rs"),
        "{err}"
    );
}

#[test]
fn a_signal_stops_the_run_with_128_plus_its_number_and_no_files() {
    // SIGTERM is 143 and SIGINT 130, as shells report them (SIGTERM had been 130).
    for (signal, code) in [("TERM", 143), ("INT", 130)] {
        let dir = temp_dir(&format!("signal-{signal}"));
        // A reference render long enough to be interrupted: 256 × 192 pixels × 4096 rays.
        let child = common::blurlab_command()
            .args(["render", "fig8", "--out", "run", "--reference", "4096"])
            .current_dir(&dir)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        wait_until_it_waits_for_signals(child.id());
        let killed = std::process::Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "SIG{signal}: {err}");
        assert!(err.contains("interrupted"), "{err}");
        assert_eq!(
            files(&dir),
            Vec::<String>::new(),
            "nothing written, no temporaries left"
        );
    }
}

/// Waits (up to 60 s) until process `pid` blocks SIGTERM (its signals are taken by a thread that
/// waits for them), read from the blocked-signal mask in `/proc/PID/status`, so the test does not
/// depend on how fast the machine starts it.
fn wait_until_it_waits_for_signals(pid: u32) {
    const SIGTERM: u32 = 15;
    for _ in 0..6000 {
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
        let blocked = status
            .lines()
            .find_map(|l| l.strip_prefix("SigBlk:"))
            .and_then(|hex| u64::from_str_radix(hex.trim(), 16).ok())
            .unwrap_or(0);
        if blocked & (1 << (SIGTERM - 1)) != 0 {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("process {pid} never took over its signals");
}

/// Inputs that had crashed, hung or passed unchecked (issue 33's list) are refused with exit
/// status 2, naming the field and the value: an ROI at the end of `usize` (a capacity-overflow
/// panic), a calibration path naming a FIFO (blocked forever), and stage 2's settings given NaN
/// with `--out FILE` (accepted in silence).
#[test]
fn overflowing_rois_fifos_and_unused_nans_are_refused() {
    let dir = temp_dir("refusals");
    let (code, err) = run(&dir, &["chart", "--out", "c.png", "--size", "64"]);
    assert_eq!(code, 0, "{err}");
    let cases: [(&[&str], &[&str]); 3] = [
        (
            &["sfr", "c.png", "--roi", "18446744073709551615,0,16,16"],
            &["roi", "18446744073709551615"],
        ),
        (
            &["render", "disc", "--out", "o.png", "--focal-plane", "nan"],
            &["focal-plane", "NaN"],
        ),
        (
            &["render", "disc", "--out", "o.png", "--max-variance", "nan"],
            &["max-variance", "NaN"],
        ),
    ];
    common::assert_refused(&dir, &cases);
    let fifo = dir.join("calibration.fifo");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let mut child = common::blurlab_command()
        .args(["blur", "c.png", "--motion", "uniform:length=3", "--out", "b.png"])
        .env("BLURLAB_CALIBRATION", &fifo)
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // A refusal takes milliseconds; a blocked open would never end: wait at most 60 s.
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    if child.try_wait().unwrap().is_none() {
        child.kill().unwrap();
        panic!("blur with a FIFO for its calibration was still running after 60 s");
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("calibration") && err.contains("regular file"), "{err}");
    assert!(!dir.join("b.png").exists() && !dir.join("o.png").exists());
}

/// A signal at any instant of a run that writes a set (here `psf`'s `.npy` and its `.json`)
/// leaves the old set or the new one, and no temporary: the temporaries are created and
/// registered in one step, and a set's renames finish before the handler removes anything (4 of
/// 20 signals sent as the first temporary appeared had left it).
#[test]
fn a_signal_at_any_instant_leaves_a_whole_set_and_no_temporaries() {
    let dir = temp_dir("signal-instants");
    for trial in 0..24u64 {
        // Spread over the run's life: from before its handler exists to after it has written.
        let o = signalled_after(
            &dir,
            &["psf", "uniform:length=3000,angle=30", "--out", "p.npy"],
            std::time::Duration::from_millis(trial * 4),
            "-TERM",
        );
        let left = files(&dir);
        assert!(
            left.iter().all(|f| !f.contains(".tmp")),
            "trial {trial}: temporaries left: {left:?} ({})",
            String::from_utf8_lossy(&o.stderr)
        );
        let set: Vec<&String> = left.iter().filter(|f| f.starts_with("p.")).collect();
        assert!(set.is_empty() || set.len() == 2, "trial {trial}: half a set: {left:?}");
    }
}

/// Runs the CLI in `dir` with `args`, sends it `signal` (`kill`'s flag) after `delay`, and
/// returns what it wrote.
fn signalled_after(
    dir: &std::path::Path,
    args: &[&str],
    delay: std::time::Duration,
    signal: &str,
) -> std::process::Output {
    let child = common::blurlab_command()
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(delay);
    let _ = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status();
    child.wait_with_output().unwrap()
}

/// The run folder's files in name order, and which run wrote its summary (its
/// `reference_samples`: 2 for the run with a reference, null without).
fn folder_state(run: &std::path::Path) -> (Vec<String>, Option<u64>) {
    let mut names: Vec<String> = std::fs::read_dir(run)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n != "notes.txt")
        .collect();
    names.sort();
    let summary: Option<serde_json::Value> = std::fs::read(run.join("summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    (names, summary.and_then(|s| s["reference_samples"].as_u64()))
}

/// A folder render over an older one, killed with SIGKILL at 40 instants spread over twice its
/// life (`kill -9` cannot be caught), leaves the older set or the newer one — never a mix, which
/// writing the files one by one had left in 1 of 12 trials — and the next run clears what the
/// killed one staged beside it. The user's own file and subfolder in the folder survive.
#[test]
fn a_kill_at_any_instant_leaves_the_old_folder_or_the_new_one() {
    let dir = temp_dir("kill-folder");
    let old_run = ["render", "disc", "--out", "run", "--reference", "2"];
    let (code, err) = run(&dir, &old_run);
    assert_eq!(code, 0, "{err}");
    std::fs::write(dir.join("run/notes.txt"), "mine").unwrap();
    std::fs::create_dir(dir.join("run/mine")).unwrap();
    std::fs::write(dir.join("run/mine/a.txt"), "also mine").unwrap();
    let old = folder_state(&dir.join("run"));
    let with_reference: Vec<String> = [
        "blurred.png",
        "error.png",
        "instantaneous.png",
        "reference.png",
        "render.exr",
        "summary.json",
    ]
    .map(String::from)
    .to_vec();
    assert_eq!(old, (with_reference.clone(), Some(2)));
    let without: Vec<String> = ["blurred.png", "instantaneous.png", "render.exr", "summary.json"]
        .map(String::from)
        .to_vec();
    // The instants span twice one unkilled run's time on this machine now, so that they cover
    // its whole life (writing included) however loaded the machine is.
    let started = std::time::Instant::now();
    let (code, err) = run(&dir, &["render", "disc", "--out", "run"]);
    assert_eq!(code, 0, "{err}");
    let life = started.elapsed();
    let (code, err) = run(&dir, &old_run);
    assert_eq!(code, 0, "{err}");
    let (mut olds, mut news) = (0, 0);
    for trial in 0..40u32 {
        signalled_after(&dir, &["render", "disc", "--out", "run"], life * trial / 20, "-KILL");
        match folder_state(&dir.join("run")) {
            s if s == (with_reference.clone(), Some(2)) => olds += 1,
            s if s == (without.clone(), None) => news += 1,
            s => panic!("trial {trial}: a mix of two runs: {s:?}"),
        }
        // Back to the old set, which also clears what the killed run staged.
        let (code, err) = run(&dir, &old_run);
        assert_eq!(code, 0, "{err}");
        let left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect();
        assert_eq!(left, ["run"], "trial {trial}: left beside the folder");
        assert_eq!(std::fs::read_to_string(dir.join("run/notes.txt")).unwrap(), "mine");
        assert_eq!(
            std::fs::read_to_string(dir.join("run/mine/a.txt")).unwrap(),
            "also mine"
        );
    }
    eprintln!("{olds} trials left the old set, {news} the new one");
    assert!(
        olds > 0 && news > 0,
        "the kills missed the write: {olds} old, {news} new"
    );
}

/// One path named by two output flags, or a file output naming an existing folder, is bad
/// input: exit 2 before any work (a reference render's progress never starts), the second flag
/// and the path named, and nothing written.
#[test]
fn outputs_named_twice_or_naming_a_folder_are_refused_before_any_work() {
    let dir = temp_dir("outputs-checked");
    assert_eq!(run(&dir, &["chart", "--out", "c.png", "--size", "32"]).0, 0);
    std::fs::create_dir_all(dir.join("folder.png")).unwrap();
    let before = files(&dir);
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "render",
                "fig7",
                "--out",
                "o.exr",
                "--layers",
                "./o.exr",
                "--reference",
                "64",
            ],
            "`layers` = ./o.exr",
        ),
        (
            &["render", "fig7", "--out", "folder.png", "--reference", "64"],
            "`out` = folder.png",
        ),
        (
            &["mtf", "uniform:length=3", "--out", "m.png", "--csv", "m.png"],
            "`csv` = m.png",
        ),
        (
            &["sfr", "c.png", "--roi", "0,0,32,32", "--csv", "s.csv", "--esf", "s.csv"],
            "`esf` = s.csv",
        ),
        (
            &["psf", "uniform:length=3", "--out", "folder.png"],
            "`out` = folder.png",
        ),
        (
            &["blur", "c.png", "--motion", "uniform:length=3", "--out", "folder.png"],
            "`out` = folder.png",
        ),
    ];
    for (args, named) in cases {
        let (code, err) = run(&dir, args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(named), "{args:?}: {err}");
        assert!(!err.contains("reference:"), "{args:?} did work first: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert_eq!(files(&dir), before, "{args:?} wrote something");
    }
}
