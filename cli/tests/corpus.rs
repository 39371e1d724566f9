//! Bad input as a table: each refused input class's exit status (2 bad input, 1 I/O failure),
//! what its message must name (the field and the value), that it never panics, and that it
//! leaves no file behind.

mod common;

use common::{files, run_in as run, temp_dir};
use std::path::Path;

/// (arguments, exit status, what the message must contain)
const CASES: &[(&[&str], i32, &[&str])] = &[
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
        // The key the user wrote (it had named `shutter.open` = 1.4).
        &["shutter.ramp", "0.7"],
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
        &["shutter.open + shutter.close", "0.7 + 0.7"],
    ),
    (
        &["psf", "uniform:length=3", "box:length=0", "--out", "p.npy"],
        2,
        &["shutter.length", "0"],
    ),
    (
        &[
            "psf",
            "still",
            "trapezoid:open=1e-320,close=0,length=1e-320",
            "--out",
            "p.npy",
        ],
        2,
        &["shutter.length", "1e-320"],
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
        // `--tolerance` is the older name of `--relative-error`; the message names the new one.
        &["relative-error", "NaN"],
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
    // The slanted-edge SFR: regions, fits, outputs, models.
    (&["sfr", "c.png", "--roi", "0,0,40,40"], 2, &["roi", "0,0,40,40"]),
    (&["sfr", "c.png", "--roi", "1,2,3"], 2, &["roi", "1,2,3"]),
    (&["sfr", "c.png", "--roi", "0,16,32,16"], 2, &["roi", "slanted edge"]),
    (&["sfr", "c.png", "--fit", "3"], 2, &["fit", "3"]),
    (&["sfr", "c.png", "--out", "s.jpg"], 2, &["out", "s.jpg"]),
    (&["sfr", "c.png", "--csv", "s.txt"], 2, &["csv", "s.txt"]),
    (
        &["sfr", "c.png", "--model", "arc:radius=3,sweep=90"],
        2,
        &["model", "closed-form"],
    ),
    (&["sfr", "cut.png"], 2, &["input", "cut.png"]),
    // Kernels held against a model: files, formats, models without a grid transfer, origins.
    (
        &["check", "missing.npy", "--model", "uniform:length=3"],
        2,
        &["psf", "missing.npy"],
    ),
    (&["check", "c.png", "--model", "uniform:length=3"], 2, &["psf", "c.png"]),
    (
        &["check", "junk.toml", "--model", "uniform:length=3"],
        2,
        &["psf", "junk.toml"],
    ),
    (
        &["check", "nan.exr", "--model", "arc:radius=3,sweep=90"],
        2,
        &["model", "pixel-grid"],
    ),
    (&["check", "nan.exr", "--model", "uniform:length=3"], 2, &["psf", "NaN"]),
    (
        &["check", "nan.exr", "--model", "uniform:length=3", "--origin", "1.5,0"],
        2,
        &["origin", "1.5"],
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
    (
        &["render", "crossing", "--pixel-error", "-0.01", "--out", "r"],
        2,
        &["pixel-error", "-0.01"],
    ),
    (
        &["render", "crossing", "--tolerance", "NaN", "--out", "r"],
        2,
        // `--tolerance` is the older name of `--pixel-error`; the message names the new one.
        &["pixel-error", "NaN"],
    ),
    (
        &[
            "render",
            "crossing",
            "--pixel-error",
            "0.01",
            "--probes",
            "0",
            "--out",
            "r",
        ],
        2,
        &["probes", "0"],
    ),
    (
        &[
            "render",
            "crossing",
            "--pixel-error",
            "0.01",
            "--probes",
            "257",
            "--out",
            "r",
        ],
        2,
        &["probes", "257"],
    ),
    (
        &["render", "crossing", "--probes", "8", "--out", "r"],
        2,
        &["probes", "8", "--pixel-error"],
    ),
    (
        &["render", "crossing", "--pixel-error", "0.01", "--out", "r.png"],
        2,
        &["pixel-error", "0.01", "folder"],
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
            "--relative-error",
            "-1",
            "--out",
            "o.png",
        ],
        2,
        &["relative-error", "-1"],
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
    // Inputs that are not regular files: a FIFO would block the read forever, a folder fails
    // with the system's words; each is refused by its kind before it is opened.
    (&["sfr", "fifo.png"], 2, &["`input` = fifo.png", "FIFO"]),
    (&["check", "fifo.npy"], 2, &["`psf` = fifo.npy", "FIFO"]),
    (
        &["render", "fifo.toml", "--out", "o.png"],
        2,
        &["`scene` = fifo.toml", "FIFO"],
    ),
    (
        &["blur", "c.png", "--kernel", "fifo.npy", "--out", "o.png"],
        2,
        &["`kernel` = fifo.npy", "FIFO"],
    ),
    (&["sfr", "folder.png"], 2, &["`input` = folder.png", "folder"]),
    (
        &["render", "folder.toml", "--out", "o.png"],
        2,
        &["`scene` = folder.toml", "folder"],
    ),
    // A header that lies about the array's size: refused by the budget before any allocation.
    (
        &["check", "lie.npy"],
        2,
        &["`psf` = 100000×100000 cells", "memory budget"],
    ),
    (
        &["blur", "c.png", "--kernel", "lie.npy", "--out", "o.png"],
        2,
        &["`kernel` = 100000×100000 cells", "memory budget"],
    ),
    // One path given for two outputs of a set.
    (
        &["mtf", "uniform:length=5", "--out", "m.png", "--csv", "m.png"],
        2,
        &["`csv` = m.png", "other than --out"],
    ),
    (
        &["blur", "c.png", "--psf", "uniform:length=3", "--out", "c.png"],
        2,
        &["`out` = c.png", "other than the input"],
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

/// The input files the cases read, in `dir`.
fn write_inputs(dir: &Path) {
    std::fs::write(dir.join("chart.png"), []).unwrap();
    assert_eq!(run(dir, &["chart", "--out", "c.png", "--size", "32"]).0, 0);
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
    for fifo in ["fifo.png", "fifo.npy", "fifo.toml"] {
        let made = std::process::Command::new("mkfifo")
            .arg(dir.join(fifo))
            .status()
            .unwrap();
        assert!(made.success(), "mkfifo {fifo}");
    }
    std::fs::create_dir(dir.join("folder.png")).unwrap();
    std::fs::create_dir(dir.join("folder.toml")).unwrap();
    // An .npy header claiming 100000 × 100000 float64 over 64 bytes of data.
    let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (100000, 100000), }";
    let header = format!("{header:<117}\n");
    let mut lie = b"\x93NUMPY\x01\x00".to_vec();
    lie.extend_from_slice(&(header.len() as u16).to_le_bytes());
    lie.extend_from_slice(header.as_bytes());
    lie.extend_from_slice(&[0; 64]);
    std::fs::write(dir.join("lie.npy"), lie).unwrap();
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
}

#[test]
fn bad_input_corpus() {
    let dir = temp_dir("corpus");
    write_inputs(&dir);
    let before = files(&dir);
    for (args, status, needles) in CASES {
        let (code, err) = run(&dir, args);
        assert_eq!(code, *status, "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: the message does not name {n}: {err}");
        }
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(files(&dir), before, "{args:?} left files behind");
    }
}
