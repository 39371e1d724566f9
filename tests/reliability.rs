//! Bad input and hostile environments, as a table: each case's exit status (2 bad input, 1 I/O
//! failure), the field its message names, and that it leaves no output behind; stdout that is
//! closed or full; multi-file outputs written as a set; stale files of an earlier run removed.

mod common;

use std::path::{Path, PathBuf};
use std::process::Stdio;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("blurlab-rel-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(dir: &Path, args: &[&str]) -> (i32, String) {
    let o = common::blurlab_command().args(args).current_dir(dir).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into())
}

/// Files under `dir` (recursively), relative, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut out = vec![];
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.path().is_dir() {
                stack.push(e.path());
            } else {
                out.push(e.path().strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out.sort();
    out
}

#[test]
fn bad_input_corpus() {
    let dir = temp_dir("corpus");
    std::fs::write(dir.join("chart.png"), []).unwrap();
    assert_eq!(run(&dir, &["chart", "--out", "c.png", "--size", "32"]).0, 0);
    std::fs::write(
        dir.join("neg.toml"),
        "[camera]\nposition = [0.0, 2.0, 7.0]\nlook-at = [0.0, 0.0, 0.0]\nfov = 38\nwidth = -1\nheight = 16\n",
    )
    .unwrap();
    std::fs::write(dir.join("spin.toml"), "[camera]\nposition = [0.0, 2.0, 7.0]\nlook-at = [0.0, 0.0, 0.0]\nfov = 38\nwidth = 16\nheight = 16\nspin = 3\n").unwrap();
    let ball = "[camera]\nposition = [0.0, 2.0, 7.0]\nlook-at = [0.0, 0.7, 0.0]\nfov = 38\nwidth = 32\nheight = 24\n\n[[lights]]\nposition = [-3.0, 6.0, 6.0]\ncolour = [1.0, 1.0, 1.0]\n\n[[objects]]\nname = \"ball\"\nshape = { kind = \"sphere\", centre = [-2.0, 0.8, 0.0], radius = 0.8 }\nmaterial = { colour = [0.9, 0.3, 0.2], ambient = 0.1, diffuse = 0.8, specular = 0.5, exponent = 40, reflection = 0.1, transmission = 0.0, ior = 1.0 }\nmotion = { kind = \"linear\", velocity = [2.5, 0.0, 0.0] }\n";
    std::fs::write(dir.join("vast.toml"), ball.replace("radius = 0.8", "radius = 1e308")).unwrap();
    std::fs::write(
        dir.join("late.toml"),
        format!("shutter = {{ kind = \"box\", start = 1e300, length = 1.0 }}\n{ball}"),
    )
    .unwrap();
    exr::prelude::write_rgb_file(dir.join("nan.exr"), 4, 4, |x, y| {
        let v = if (x, y) == (2, 1) { f32::NAN } else { 0.5 };
        (v, v, v)
    })
    .unwrap();
    std::fs::write(
        dir.join("nan.toml"),
        ball.replace("ior = 1.0 }", "ior = 1.0, texture = \"nan.exr\" }"),
    )
    .unwrap();
    std::fs::write(dir.join("empty.png"), []).unwrap();
    let chart = std::fs::read(dir.join("c.png")).unwrap();
    std::fs::write(dir.join("cut.png"), &chart[..60]).unwrap();
    std::fs::write(dir.join("junk.toml"), "not toml [[").unwrap();
    std::fs::write(dir.join("fov0.toml"), ball.replace("fov = 38", "fov = 0")).unwrap();
    std::fs::write(
        dir.join("s65.toml"),
        ball.replace("height = 24", "height = 24\nsamples = 65"),
    )
    .unwrap();
    std::fs::write(dir.join("rneg.toml"), ball.replace("radius = 0.8", "radius = -1")).unwrap();
    std::fs::write(dir.join("nocam.toml"), "[camera]\nposition = [0.0, 0.0, 5.0]\n").unwrap();
    std::fs::write(
        dir.join("bright.toml"),
        ball.replace("colour = [1.0, 1.0, 1.0]", "colour = [1e90, 1.0, 1.0]"),
    )
    .unwrap();
    let before = files(&dir);
    // (arguments, exit status, what the message must contain)
    let cases: &[(&[&str], i32, &[&str])] = &[
        // The spec language: kinds, keys, each component's domain.
        (
            &["psf", "wobble:length=3", "--out", "p.npy"],
            2,
            &["wobble", "unknown kind"],
        ),
        (
            &["psf", "uniform:length=3,colour=2", "--out", "p.npy"],
            2,
            &["colour", "unknown field"],
        ),
        (
            &["psf", "uniform:length=3", "uniform:length=4", "--out", "p.npy"],
            2,
            &["second motion path"],
        ),
        (
            &["psf", "{kind = \"uniform\", length = 4", "--out", "p.npy"],
            2,
            &["cannot parse spec", "}"],
        ),
        (
            &["psf", "uniform:length=nan", "--out", "p.npy"],
            2,
            &["motion.length", "NaN"],
        ),
        (
            &["psf", "keyframes:points=[[0,0,0],[0,1,1]]", "--out", "p.npy"],
            2,
            &["motion.points[1].t", "0"],
        ),
        (
            &["psf", "harmonic:amplitude=2,period=0", "--out", "p.npy"],
            2,
            &["motion.period", "0"],
        ),
        (
            &["psf", "arc:radius=-2,sweep=10", "--out", "p.npy"],
            2,
            &["motion.radius", "-2"],
        ),
        (
            &[
                "psf",
                "uniform:length=3",
                "multi:count=0,period=0.1,open=0.05",
                "--out",
                "p.npy",
            ],
            2,
            &["shutter.count", "0"],
        ),
        (
            &[
                "psf",
                "uniform:length=3",
                "multi:count=3,period=0.1,open=0.5",
                "--out",
                "p.npy",
            ],
            2,
            &["shutter.open", "0.5"],
        ),
        (
            &["psf", "uniform:length=3", "trapezoid:ramp=0.7", "--out", "p.npy"],
            2,
            &["shutter.open", "1.4"],
        ),
        (
            &[
                "psf",
                "uniform:length=3",
                "table:points=[[0,0],[0.5,2],[1,0]]",
                "--out",
                "p.npy",
            ],
            2,
            &["shutter.points[1].s", "2"],
        ),
        (
            &[
                "psf",
                "uniform:length=3",
                "table:points=[[0,0],[1e-320,0.5],[1,0]]",
                "--out",
                "p.npy",
            ],
            2,
            &["shutter.points[1].t", "1e-320"],
        ),
        (
            &[
                "psf",
                "uniform:length=3",
                "between-lens:open=0.7,close=0.7",
                "--out",
                "p.npy",
            ],
            2,
            &["shutter.open", "1.4"],
        ),
        (
            &["psf", "uniform:length=3", "box:length=0", "--out", "p.npy"],
            2,
            &["shutter.length", "0"],
        ),
        (&["psf", "disc:radius=-1", "--out", "p.npy"], 2, &["disc.radius", "-1"]),
        (
            &["psf", "focal-plane:cutoff=0", "--out", "p.npy"],
            2,
            &["focal-plane.cutoff", "0"],
        ),
        // Raster options.
        (
            &["psf", "uniform:length=3", "--origin", "1.5,0.5", "--out", "p.npy"],
            2,
            &["origin[0]", "1.5"],
        ),
        (
            &["psf", "uniform:length=3", "--supersample", "0", "--out", "p.npy"],
            2,
            &["supersample", "0"],
        ),
        (
            &["psf", "uniform:length=3", "--max-extent", "0", "--out", "p.npy"],
            2,
            &["max-extent", "0"],
        ),
        (
            &["psf", "uniform:length=3", "--reference", "nan", "--out", "p.npy"],
            2,
            &["reference", "NaN"],
        ),
        (&["psf", "uniform:length=3", "--out", "p.txt"], 2, &["out", "p.txt"]),
        (
            &["psf", "uniform:length=3", "--zoom", "4", "--out", "p.npy"],
            2,
            &["zoom", "4"],
        ),
        (
            &["mtf", "uniform:length=3", "--points", "1", "--out", "m.png"],
            2,
            &["points", "1"],
        ),
        (
            &["mtf", "uniform:length=3", "--angle", "nan", "--out", "m.png"],
            2,
            &["angle", "NaN"],
        ),
        // Pictures that are missing, empty, cut short; options that do not apply.
        (
            &["blur", "missing.png", "--motion", "uniform:length=3", "--out", "o.png"],
            2,
            &["input", "missing.png"],
        ),
        (
            &["blur", "empty.png", "--motion", "uniform:length=3", "--out", "o.png"],
            2,
            &["input", "empty.png"],
        ),
        (
            &["blur", "cut.png", "--motion", "uniform:length=3", "--out", "o.png"],
            2,
            &["input", "cut.png"],
        ),
        (
            &["blur", "c.png", "--motion", "uniform:length=3", "--out", "o.jpg"],
            2,
            &["out", "o.jpg"],
        ),
        (
            &[
                "blur",
                "c.png",
                "--motion",
                "uniform:length=3",
                "--engine",
                "magic",
                "--out",
                "o.png",
            ],
            2,
            &["--engine", "magic"],
        ),
        (
            &[
                "blur",
                "c.png",
                "--motion",
                "uniform:length=3",
                "--boundary",
                "mirror",
                "--out",
                "o.png",
            ],
            2,
            &["--boundary", "mirror"],
        ),
        (
            &[
                "blur",
                "c.png",
                "--motion",
                "uniform:length=3",
                "--tolerance",
                "nan",
                "--out",
                "o.png",
            ],
            2,
            &["tolerance", "NaN"],
        ),
        (
            &[
                "blur",
                "c.png",
                "--motion",
                "uniform:length=3",
                "--layer",
                "x",
                "--out",
                "o.png",
            ],
            2,
            &["layer", "not an OpenEXR"],
        ),
        (
            &[
                "blur",
                "c.png",
                "--motion",
                "uniform:length=3",
                "--shutter",
                "box:length=0",
                "--out",
                "o.png",
            ],
            2,
            &["shutter.length", "0"],
        ),
        // Scenes: names, syntax, each field's domain, and light past what EXR can hold.
        (&["render", "nosuch"], 2, &["scene", "nosuch"]),
        (&["render", "junk.toml", "--out", "r"], 2, &["junk.toml:1:"]),
        (
            &["render", "nocam.toml", "--out", "r"],
            2,
            &["nocam.toml:1:1", "camera", "look-at"],
        ),
        (&["render", "fov0.toml", "--out", "r"], 2, &["camera.fov", "0"]),
        (&["render", "s65.toml", "--out", "r"], 2, &["camera.samples", "65"]),
        (
            &["render", "rneg.toml", "--out", "r"],
            2,
            &["objects[0].shape.radius", "-1"],
        ),
        (&["render", "bright.toml", "--out", "r"], 2, &["blurred.R", "f32"]),
        (
            &["render", "disc", "--max-resolution", "0", "--out", "r"],
            2,
            &["max-resolution", "0"],
        ),
        (
            &["render", "disc", "--reference", "0", "--out", "r"],
            2,
            &["reference", "0"],
        ),
        (
            &["render", "disc", "--max-variance", "-1", "--out", "r"],
            2,
            &["max-variance", "-1"],
        ),
        (
            &["render", "disc", "--focal-plane", "-1", "--out", "r"],
            2,
            &["focal-plane", "-1"],
        ),
        (&["paths", "disc", "--steps", "0"], 2, &["steps", "0"]),
        (&["paths", "nosuch"], 2, &["scene", "nosuch"]),
        (&["chart", "--out", "c2.png", "--bits", "12"], 2, &["bits", "12"]),
        (&["chart", "--out", "c2.jpg"], 2, &["out", "c2.jpg"]),
        (&["chart", "--out", "c2.png", "--size", "0"], 2, &["size", "0"]),
        (&["--max-memory", "0", "specs"], 2, &["max-memory", "0"]),
        (&["--max-memory", "-1", "specs"], 2, &["max-memory", "-1"]),
        // Outputs whose folder is a file: I/O failures naming the path, status 1.
        (&["scenes", "--write", "c.png"], 1, &["c.png"]),
        (&["validate", "--out", "c.png"], 1, &["c.png"]),
        // Negative numbers are values, validated and named (not "unexpected argument").
        (
            &[
                "blur",
                "c.png",
                "--motion",
                "uniform:length=3",
                "--tolerance",
                "-1",
                "--out",
                "o.png",
            ],
            2,
            &["tolerance", "-1"],
        ),
        (&["render", "fig8", "--seed", "-1"], 2, &["--seed", "-1"]),
        (&["paths", "fig7", "--steps", "-1"], 2, &["--steps", "-1"]),
        (&["chart", "--size", "-1", "--out", "n.png"], 2, &["--size", "-1"]),
        (
            &["mtf", "uniform:length=3", "--points", "-5", "--out", "m.png"],
            2,
            &["--points", "-5"],
        ),
        (
            &["psf", "harmonic:amplitude=2,period=-1", "--out", "p.npy"],
            2,
            &["motion.period", "-1"],
        ),
        (
            &["psf", "uniform:length=3", "--supersample", "-2", "--out", "p.npy"],
            2,
            &["--supersample", "-2"],
        ),
        // Scene-file type errors name the file, line, column and field.
        (
            &["render", "neg.toml", "--out", "r"],
            2,
            &["neg.toml:5:9", "camera.width", "-1"],
        ),
        (
            &["render", "spin.toml", "--out", "r"],
            2,
            &["spin.toml:7:1", "camera.spin", "unknown field"],
        ),
        // Outputs that cannot be what was asked for.
        (&["render", "disc", "--out", "o.jpg"], 2, &["out", "o.jpg"]),
        (
            &["render", "disc", "--out", "folder", "--samples", "s.csv"],
            2,
            &["samples", "folder mode"],
        ),
        (
            &["render", "disc", "--out", "folder", "--layers", "l.exr"],
            2,
            &["layers", "folder mode"],
        ),
        (
            &["blur", "c.png", "--motion", "uniform:length=3", "--out", "c.png"],
            2,
            &["out", "c.png", "input"],
        ),
        (
            &["mtf", "uniform:length=3", "--svg", "--out", "m.png"],
            2,
            &["out", "m.png", ".svg"],
        ),
        (
            &["mtf", "uniform:length=3", "--out", "m.svg"],
            2,
            &["out", "m.svg", ".png"],
        ),
    ];
    for (args, status, needles) in cases {
        let (code, err) = run(&dir, args);
        assert_eq!(code, *status, "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: the message does not name {n}: {err}");
        }
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(files(&dir), before, "{args:?} left files behind");
    }
}

#[test]
fn work_past_the_budget_is_refused_before_it_starts() {
    let dir = temp_dir("budget");
    assert_eq!(run(&dir, &["chart", "--out", "big.png", "--size", "1024"]).0, 0);
    let wide = "[camera]\nposition = [0.0, 2.0, 7.0]\nlook-at = [0.0, 0.0, 0.0]\nfov = 38\nwidth = 2000\nheight = 1000\nsamples = 2\n";
    std::fs::write(dir.join("wide.toml"), wide).unwrap();
    std::fs::write(dir.join("huge.toml"), wide.replace("samples = 2", "samples = 64")).unwrap();
    let before = files(&dir);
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
    for (args, needles) in cases {
        let (code, err) = run(&dir, args);
        assert_eq!(code, 2, "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: the message does not name {n}: {err}");
        }
        assert_eq!(files(&dir), before, "{args:?} left files behind");
    }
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
    // A full device is an I/O failure: status 1, stdout named.
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        let o = common::blurlab_command().arg("specs").stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains("stdout") && !err.contains("panicked"), "{err}");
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
fn a_signal_stops_the_run_with_status_130_and_no_files() {
    let dir = temp_dir("signal");
    // A reference render long enough to be interrupted: 256 × 192 pixels × 4096 rays.
    let child = common::blurlab_command()
        .args(["render", "fig8", "--out", "run", "--reference", "4096"])
        .current_dir(&dir)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until_it_catches_sigterm(child.id());
    let killed = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(
        files(&dir),
        Vec::<String>::new(),
        "nothing written, no temporaries left"
    );
}

/// Waits (up to 60 s) until process `pid` has a handler for SIGTERM, read from the caught-signal
/// mask in `/proc/PID/status`, so the test does not depend on how fast the machine starts it.
fn wait_until_it_catches_sigterm(pid: u32) {
    const SIGTERM: u32 = 15;
    for _ in 0..6000 {
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
        let caught = status
            .lines()
            .find_map(|l| l.strip_prefix("SigCgt:"))
            .and_then(|hex| u64::from_str_radix(hex.trim(), 16).ok())
            .unwrap_or(0);
        if caught & (1 << (SIGTERM - 1)) != 0 {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("process {pid} never installed its SIGTERM handler");
}
