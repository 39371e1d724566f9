//! The command line: bad input exits with status 2, names the field and the value, and leaves
//! no output file; good input writes what it says.

mod common;

use std::path::PathBuf;

fn blurlab(args: &[&str]) -> (i32, String, String) {
    let out = common::blurlab_command().args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("blurlab-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn bad_input_is_refused_with_the_field_named() {
    let dir = temp_dir("bad");
    let out = dir.join("psf.npy");
    let out_s = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["uniform:length=nan"], "motion.length"),
        (&["uniform:length=inf"], "motion.length"),
        (&["harmonic:amplitude=2,period=0"], "motion.period"),
        (&["uniform:length=3", "box:length=-1"], "shutter.length"),
        (&["uniform:length=3", "box:length=0"], "shutter.length"),
        (&["uniform:length=3", "table:points=[[0,0],[1,0]]"], "shutter"),
        (
            &["uniform:length=3", "table:points=[[0,0],[0.5,1],[0.4,1]]"],
            "shutter.points[2].t",
        ),
        (
            &["uniform:length=3", "table:points=[[0,0],[0.5,1.5]]"],
            "shutter.points[1].s",
        ),
        (
            &["uniform:length=3", "multi:count=0,period=0.1,open=0.05"],
            "shutter.count",
        ),
        (&["uniform:length=9000"], "max-extent"),
        (&["uniform:lenght=3"], "lenght"),
        (&["disc:radius=-1"], "disc.radius"),
        (&["focal-plane:cutoff=2"], "focal-plane.cutoff"),
        (&["keyframes:points=[[0,0,0],[0,1,1]]"], "motion.points[1].t"),
        (&["wobble:x=1"], "wobble"),
        (&["uniform:length=3", "uniform:length=4"], "second motion path"),
    ];
    for (specs, field) in cases {
        let mut args = vec!["psf"];
        args.extend_from_slice(specs);
        args.extend_from_slice(&["--out", out_s]);
        let (code, _, err) = blurlab(&args);
        assert_eq!(code, 2, "{specs:?}: {err}");
        assert!(err.contains(field), "{specs:?}: stderr does not name `{field}`: {err}");
        assert!(!err.contains("panicked"), "{specs:?}: {err}");
        assert!(!out.exists(), "{specs:?} left an output file");
    }
    // Bad options.
    for args in [
        &["psf", "uniform:length=3", "--origin", "1.5,0.5", "--out", out_s][..],
        &["psf", "uniform:length=3", "--supersample", "0", "--out", out_s],
        &[
            "psf",
            "uniform:length=3",
            "--out",
            dir.join("psf.txt").to_str().unwrap(),
        ],
    ] {
        let (code, _, err) = blurlab(args);
        assert_eq!(code, 2, "{args:?}: {err}");
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no file of any kind was left"
    );
}

#[test]
fn psf_writes_npy_with_sidecar_png_and_csv() {
    let dir = temp_dir("good");
    let npy = dir.join("p.npy");
    let (code, _, err) = blurlab(&["psf", "uniform:length=20,angle=30", "--out", npy.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&npy).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header = String::from_utf8_lossy(&bytes[..128]);
    assert!(
        header.contains("'descr': '<f8'") && header.contains("'shape': (11, 18)"),
        "{header}"
    );
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("p.json")).unwrap()).unwrap();
    assert!((json["sum"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(json["model"]["motion"]["kind"], "uniform");
    // Named like the array: `shape` is numpy's [rows, columns], `size` names width and height.
    assert_eq!(json["shape"], serde_json::json!([11, 18]));
    assert_eq!(json["size"], serde_json::json!({"width": 18, "height": 11}));
    for ext in ["png", "csv"] {
        let f = dir.join(format!("p.{ext}"));
        let (code, _, err) = blurlab(&["psf", "accel:length=12", "--out", f.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(std::fs::metadata(&f).unwrap().len() > 0);
    }
    let csv = std::fs::read_to_string(dir.join("p.csv")).unwrap();
    // A `#` header says what the numbers are and where displacement zero is; then the rows.
    let (header, rows): (Vec<&str>, Vec<&str>) = csv.lines().partition(|l| l.starts_with('#'));
    assert!(header.iter().any(|l| l.contains("origin")), "{header:?}");
    let total: f64 = rows
        .iter()
        .flat_map(|r| r.split(','))
        .map(|x| x.trim().parse::<f64>().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-12);
}

#[test]
fn mtf_writes_png_svg_and_csv() {
    let dir = temp_dir("mtf");
    let png = dir.join("m.png");
    let csv = dir.join("m.csv");
    let (code, _, err) = blurlab(&[
        "mtf",
        "harmonic:amplitude=8,period=0.25",
        "--out",
        png.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--points",
        "64",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("u,v,analytic,grid,numeric,bound"));
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!((v[4] - v[3]).abs() <= v[5], "numeric vs grid outside the bound: {line}");
    }
    let svg = dir.join("m.svg");
    let (code, _, err) = blurlab(&["mtf", "disc:radius=3", "--out", svg.to_str().unwrap(), "--svg"]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

#[test]
fn specs_lists_every_kind() {
    let (code, out, _) = blurlab(&["specs"]);
    assert_eq!(code, 0);
    for k in blurlab::psf::spec::PATH_KINDS
        .iter()
        .chain(blurlab::psf::spec::SHUTTER_KINDS)
    {
        assert!(out.contains(k), "`blurlab specs` does not mention {k}");
    }
}

/// The built-in chart at 8 and 16 bits in `dir`: `(chart.png, chart16.png)`.
fn charts(dir: &std::path::Path) -> (PathBuf, PathBuf) {
    let chart = dir.join("chart.png");
    let chart16 = dir.join("chart16.png");
    assert_eq!(
        blurlab(&["chart", "--out", chart.to_str().unwrap(), "--size", "64"]).0,
        0
    );
    assert_eq!(
        blurlab(&[
            "chart",
            "--out",
            chart16.to_str().unwrap(),
            "--size",
            "64",
            "--bits",
            "16"
        ])
        .0,
        0
    );
    (chart, chart16)
}

#[test]
fn blur_round_trips_bit_depths() {
    let dir = temp_dir("blur");
    let (chart, chart16) = charts(&dir);
    let out = dir.join("out.png");
    let (code, _, err) = blurlab(&[
        "blur",
        chart16.to_str().unwrap(),
        "--motion",
        "uniform:length=9,angle=30",
        "--out",
        out.to_str().unwrap(),
        "--explain",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("chosen"), "--explain prints the plan: {err}");
    let img = image::open(&out).unwrap();
    assert!(
        matches!(img, image::DynamicImage::ImageRgb16(_)),
        "16-bit input gives 16-bit output"
    );
    // A still path leaves the image unchanged (up to 16-bit requantisation: exact here).
    let same = dir.join("same.png");
    assert_eq!(
        blurlab(&[
            "blur",
            chart16.to_str().unwrap(),
            "--motion",
            "still",
            "--out",
            same.to_str().unwrap()
        ])
        .0,
        0
    );
    assert_eq!(
        image::open(&same).unwrap().to_rgb16(),
        image::open(&chart16).unwrap().to_rgb16()
    );
    // EXR output is linear f32.
    let exr = dir.join("out.exr");
    assert_eq!(
        blurlab(&[
            "blur",
            chart.to_str().unwrap(),
            "--motion",
            "uniform:length=5",
            "--engine",
            "fft32",
            "--out",
            exr.to_str().unwrap()
        ])
        .0,
        0
    );
    // Linear f32, and no alpha channel the input did not have.
    assert!(matches!(
        image::open(&exr).unwrap(),
        image::DynamicImage::ImageRgb32F(_)
    ));
    // Spectra panels.
    let spectra = dir.join("spectra");
    assert_eq!(
        blurlab(&[
            "blur",
            chart.to_str().unwrap(),
            "--motion",
            "uniform:length=5",
            "--out",
            out.to_str().unwrap(),
            "--spectra",
            spectra.to_str().unwrap()
        ])
        .0,
        0
    );
    for f in ["image-spectrum.png", "psf-transfer.png", "product-spectrum.png"] {
        assert!(spectra.join(f).exists(), "{f}");
    }
}

#[test]
fn blur_refuses_bad_input() {
    let dir = temp_dir("blur-bad");
    let (chart, _) = charts(&dir);
    // Bad input: exit 2, field named, nothing written.
    let bad_out = dir.join("bad.png");
    let bad_out_s = bad_out.to_str().unwrap();
    let not_an_image = dir.join("notes.png");
    std::fs::write(&not_an_image, b"not a png").unwrap();
    let (missing, jpg) = (dir.join("missing.png"), dir.join("x.jpg"));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "blur",
                missing.to_str().unwrap(),
                "--motion",
                "uniform:length=3",
                "--out",
                bad_out_s,
            ],
            "input",
        ),
        (
            vec![
                "blur",
                not_an_image.to_str().unwrap(),
                "--motion",
                "uniform:length=3",
                "--out",
                bad_out_s,
            ],
            "input",
        ),
        (
            vec![
                "blur",
                chart.to_str().unwrap(),
                "--motion",
                "uniform:length=99999",
                "--out",
                bad_out_s,
            ],
            "max-extent",
        ),
        (
            vec![
                "blur",
                chart.to_str().unwrap(),
                "--motion",
                "uniform:length=3",
                "--relative-error",
                "0",
                "--out",
                bad_out_s,
            ],
            "relative-error",
        ),
        (
            vec![
                "blur",
                chart.to_str().unwrap(),
                "--motion",
                "uniform:length=3",
                "--out",
                jpg.to_str().unwrap(),
            ],
            "out",
        ),
        (
            vec![
                "blur",
                chart.to_str().unwrap(),
                "--motion",
                "disc:radius=3",
                "--out",
                bad_out_s,
            ],
            "motion",
        ),
        (
            vec![
                "blur",
                chart.to_str().unwrap(),
                "--motion",
                "still",
                "--shutter",
                "uniform:length=2",
                "--out",
                bad_out_s,
            ],
            "shutter",
        ),
        (
            vec![
                "blur",
                chart.to_str().unwrap(),
                "--motion",
                "uniform:length=5,angle=30",
                "--engine",
                "separable",
                "--out",
                bad_out_s,
            ],
            "separable",
        ),
    ];
    for (args, field) in cases {
        let (code, _, err) = blurlab(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: {err}");
        assert!(!bad_out.exists());
    }
}

#[test]
fn a_malformed_calibration_file_is_refused_naming_the_key() {
    let dir = temp_dir("calibration");
    let chart = dir.join("chart.png");
    assert_eq!(
        blurlab(&["chart", "--out", chart.to_str().unwrap(), "--size", "32"]).0,
        0
    );
    let good = "overhead = 1.8e-5\nper-output = 2.2e-10\ndirect = 1.0e-10\nseparable = 1.1e-10\nrunning = 2.7e-10\n\
                running-prefix = 2.5e-9\nlattice = 9.1e-11\nfft = 1.2e-10\nfft-large = 2.2e-10\nfft32 = 7.8e-11\nfft32-large = 1.3e-10\noverlap-save = 1.4e-10\noverlap-save32 = 9.6e-11\n";
    let cases = [
        (good.replace("fft = 1.2e-10", "fft = -1.0"), "fft"),
        (good.replace("fft32 = 7.8e-11", "fft32 = nan"), "fft32"),
        (good.replace("running-prefix = 2.5e-9\n", ""), "running-prefix"),
        // A file from before the two-size FFT constants: refused, naming the missing key.
        (good.replace("fft-large = 2.2e-10\n", ""), "fft-large"),
        (format!("{good}typo = 1.0\n"), "typo"),
        // A file from before overlap-save replaced overlap-add: its old key is refused, and the
        // message says to calibrate again.
        (good.replace("overlap-save = ", "overlap-add = "), "overlap-add"),
        (good.replace("direct = 1.0e-10", "direct = \"fast\""), "direct"),
    ];
    let out = dir.join("out.png");
    let file = dir.join("calibration.toml");
    let blur_with = |text: &str| {
        std::fs::write(&file, text).unwrap();
        common::blurlab_command()
            .env("BLURLAB_CALIBRATION", &file)
            .args([
                "blur",
                chart.to_str().unwrap(),
                "--motion",
                "uniform:length=4",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    for (text, key) in cases {
        let o = blur_with(&text);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(err.contains(key), "{key}: {err}");
        if ["fft-large", "overlap-add"].contains(&key) {
            assert!(err.contains("run `blurlab calibrate` again"), "{key}: {err}");
        }
        assert!(!out.exists(), "{key}: output written");
    }
    // The same file, valid, is used.
    let o = blur_with(good);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The chunk types of a PNG file, in order.
fn png_chunks(bytes: &[u8]) -> Vec<String> {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (mut i, mut out) = (8, vec![]);
    while i + 8 <= bytes.len() {
        let n = u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
        out.push(String::from_utf8_lossy(&bytes[i + 4..i + 8]).to_string());
        i += 12 + n;
    }
    out
}

#[test]
fn pngs_say_they_are_srgb_at_8_and_16_bits() {
    let dir = temp_dir("srgb");
    for bits in ["8", "16"] {
        let f = dir.join(format!("c{bits}.png"));
        let (code, _, err) = blurlab(&["chart", "--out", f.to_str().unwrap(), "--size", "32", "--bits", bits]);
        assert_eq!(code, 0, "{err}");
        let bytes = std::fs::read(&f).unwrap();
        let chunks = png_chunks(&bytes);
        // sRGB, with the gAMA and cHRM fallbacks for old readers, before the image data.
        let idat = chunks.iter().position(|c| c == "IDAT").unwrap();
        for c in ["sRGB", "gAMA", "cHRM"] {
            let at = chunks
                .iter()
                .position(|x| x == c)
                .unwrap_or_else(|| panic!("{bits}-bit: no {c} in {chunks:?}"));
            assert!(at < idat, "{c} after IDAT");
        }
        // The bit depth in IHDR is the one asked for.
        assert_eq!(bytes[24].to_string(), bits, "IHDR bit depth");
    }
}

#[test]
fn every_subcommand_has_help_examples_that_the_readme_shows_and_that_run() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let dir = temp_dir("examples");
    // `chart` and `render` before `blur`: its examples blur the chart and a layer of the render;
    // `sfr` after both: it measures the chart and the blurred chart; `check` after `psf`, whose
    // kernel it checks.
    let commands = [
        "chart",
        "demo",
        "validate",
        "psf",
        "mtf",
        "render",
        "blur",
        "sfr",
        "check",
        "calibrate",
        "scenes",
        "paths",
        "specs",
    ];
    for cmd in commands {
        let (code, help, err) = blurlab(&[cmd, "--help"]);
        assert_eq!(code, 0, "{cmd}: {err}");
        let examples: Vec<&str> = help
            .split("Examples:")
            .nth(1)
            .unwrap_or_else(|| panic!("`{cmd} --help` has no examples"))
            .lines()
            .map(str::trim)
            .filter(|l| l.starts_with("blurlab "))
            .collect();
        assert!(!examples.is_empty(), "`{cmd} --help` has no examples");
        for e in examples {
            assert!(readme.contains(&format!("`{e}`")), "README does not show `{e}`");
            // The long one has its own test: `demo --small` in cli/tests/stage2.rs.
            if cmd == "demo" {
                continue;
            }
            let args: Vec<&str> = e.split_whitespace().skip(1).collect();
            let o = common::blurlab_command()
                .args(&args)
                .current_dir(&dir)
                .output()
                .unwrap();
            assert_eq!(
                o.status.code(),
                Some(0),
                "`{e}`: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
}
