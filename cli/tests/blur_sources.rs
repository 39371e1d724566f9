//! `blurlab blur` with every source of a kernel: `--psf` specs (any component `psf` takes),
//! `--kernel` files (another tool's `.npy`, this tool's own `.npy` and CSV with their recorded
//! origin), and `--compare`, which runs every engine on the user's image. A single bright pixel
//! blurred against a zero boundary is the kernel itself, placed at the pixel: each output is
//! checked against the kernel the test builds on its own.

mod common;

use ndarray::Array2;
use std::path::Path;

fn blurlab(args: &[&str]) -> (i32, String, String) {
    let out = common::blurlab_command().args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

const W: usize = 48;
const H: usize = 40;
const SPOT: (usize, usize) = (21, 17);

/// An RGB OpenEXR of zeros with 1.0 at `SPOT`.
fn write_spot(path: &Path) {
    use exr::prelude::*;
    write_rgb_file(path, W, H, |x, y| {
        let v = if (x, y) == SPOT { 1.0f32 } else { 0.0 };
        (v, v, v)
    })
    .unwrap();
}

/// Band 0 of the blurred OpenEXR at `path`.
fn read_band(path: &Path) -> Array2<f64> {
    let img = image::open(path).unwrap().to_rgb32f();
    Array2::from_shape_fn((H, W), |(y, x)| img.get_pixel(x as u32, y as u32)[0] as f64)
}

/// The spot blurred by `kernel` with displacement zero at cell `anchor` `(column, row)`: the
/// kernel's weight at `(i, j)` lands at `SPOT + (i, j) − anchor`.
fn placed(kernel: &Array2<f64>, anchor: (usize, usize)) -> Array2<f64> {
    let mut out = Array2::zeros((H, W));
    for ((j, i), &w) in kernel.indexed_iter() {
        let (x, y) = (SPOT.0 + i - anchor.0, SPOT.1 + j - anchor.1);
        out[[y, x]] = w;
    }
    out
}

/// The largest difference between the file's band and `expected`, against the limit every
/// comparison here uses: the engine's error (at most the default 5e-6 of the peak, 1) plus the
/// f32 storage of the output (2⁻²⁴ of each value, ≤ 1).
fn assert_close(path: &Path, expected: &Array2<f64>, what: &str) {
    let got = read_band(path);
    let limit = 5e-6 + 2f64.powi(-24);
    let worst = got.iter().zip(expected).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(
        worst <= limit,
        "{what}: worst pixel {worst:.3e} from the kernel, limit {limit:.3e}"
    );
}

#[test]
fn psf_specs_and_kernel_files_blur_with_the_kernel_they_name() {
    let dir = common::temp_dir("blur-sources");
    let spot = dir.join("spot.exr");
    write_spot(&spot);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let blur = |extra: &[&str], out: &Path| {
        let mut args = vec!["blur".to_string(), s(&spot), "--boundary".into(), "zero".into()];
        args.extend(extra.iter().map(|a| a.to_string()));
        args.extend(["--out".to_string(), s(out)]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        blurlab(&args)
    };

    // --psf with a defocus disc cascaded with motion: the library's PSF of the same specs.
    let specs = ["disc:radius=2.5", "uniform:length=9,angle=20"];
    let model = blurlab::psf::Model::from_specs(&specs).unwrap();
    let psf = blurlab::psf::build(&model, &blurlab::psf::Options::default()).unwrap();
    let o = psf.origin();
    let anchor = (o[0].floor() as usize, o[1].floor() as usize);
    let out = dir.join("specs.exr");
    let (code, _, err) = blur(&["--psf", specs[0], specs[1]], &out);
    assert_eq!(code, 0, "{err}");
    assert_close(&out, &placed(psf.weights(), anchor), "--psf disc + uniform");

    // The same PSF written by `blurlab psf` as .npy (with its sidecar) and as CSV: read back
    // with the origin each file records.
    for ext in ["npy", "csv"] {
        let file = dir.join(format!("k.{ext}"));
        let (code, _, err) = blurlab(&["psf", specs[0], specs[1], "--out", &s(&file)]);
        assert_eq!(code, 0, "{err}");
        let out = dir.join(format!("from-{ext}.exr"));
        let (code, stdout, err) = blur(&["--kernel", &s(&file)], &out);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains("the file's record"), "{stdout}");
        assert_close(&out, &placed(psf.weights(), anchor), &format!("--kernel k.{ext}"));
    }

    // Another tool's float32 kernel, asymmetric so that a flip or a misplaced origin shows, no
    // record: centred at (width/2, height/2), or where --kernel-origin says.
    let foreign = Array2::from_shape_fn((5, 6), |(j, i)| ((1 + i + 7 * j) as f32) / 200.0);
    let file = dir.join("foreign.npy");
    ndarray_npy::write_npy(&file, &foreign).unwrap();
    let weights = foreign.mapv(f64::from);
    for (origin, anchor) in [(None, (3, 2)), (Some("0,4"), (0, 4))] {
        let out = dir.join("foreign.exr");
        let mut args = vec!["--kernel", file.to_str().unwrap()];
        if let Some(o) = origin {
            args.extend(["--kernel-origin", o]);
        }
        let (code, stdout, err) = blur(&args, &out);
        assert_eq!(code, 0, "{err}");
        assert!(
            stdout.contains(&format!("cell ({}, {})", anchor.0, anchor.1)),
            "{stdout}"
        );
        assert_close(
            &out,
            &placed(&weights, anchor),
            &format!("foreign kernel, origin {origin:?}"),
        );
    }
}

#[test]
fn bad_kernels_are_refused_naming_the_field_and_nothing_is_written() {
    let dir = common::temp_dir("blur-bad-kernels");
    let spot = dir.join("spot.exr");
    write_spot(&spot);
    let out = dir.join("out.exr");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let nan = write("nan.csv", "0.25,nan\n0.25,0.5\n");
    let zeros = write("zeros.csv", "0,0\n0,0\n");
    let good = write("good.csv", "0.25,0.25\n0.25,0.25\n");
    let spot = spot.to_str().unwrap();
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--kernel", &nan], "kernel cell (column 1, row 0)"),
        (vec!["--kernel", &zeros], "non-zero weight"),
        (vec!["--kernel", &good, "--kernel-origin", "2,0"], "kernel-origin"),
        (vec!["--kernel", &good, "--kernel-origin", "1"], "column,row"),
        (
            vec!["--kernel", &good, "--origin", "0.2,0.2"],
            "--kernel-origin places it",
        ),
        (vec!["--kernel", "missing.npy"], "missing.npy"),
        (vec!["--psf", "disc:radius=-1"], "radius"),
        (vec!["--shutter", "box", "--psf", "disc:radius=1"], "cannot be used"),
        (
            vec!["--motion", "uniform:length=3", "--kernel", &good],
            "cannot be used",
        ),
        (vec![], "--motion"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["blur", spot, "--out", o];
        args.extend(&extra);
        let (code, _, err) = blurlab(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(expected), "{extra:?}: expected `{expected}` in: {err}");
        assert!(!out.exists(), "{extra:?} left {}", out.display());
    }
}

#[test]
fn compare_runs_every_engine_on_the_image_and_each_error_is_within_its_bound() {
    let dir = common::temp_dir("blur-compare");
    let chart = dir.join("chart.png");
    let out = dir.join("out.png");
    let (code, _, err) = blurlab(&[
        "chart",
        "--out",
        chart.to_str().unwrap(),
        "--size",
        "128",
        "--bits",
        "16",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, stdout, err) = blurlab(&[
        "blur",
        chart.to_str().unwrap(),
        "--motion",
        "uniform:length=12",
        "--compare",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.exists());
    // A 12 px box along x: every engine but the lattice (no step) can run it.
    let mut ran = 0;
    for name in blurlab::convolve::EngineKind::all().iter().map(|e| e.name()) {
        let row = stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row for {name}: {stdout}"));
        if row.contains("cannot run") {
            assert_eq!(name, "lattice", "{row}");
            continue;
        }
        // predicted, first run, warm median (each "N ms"), bound, measured error.
        let fields: Vec<&str> = row.split_whitespace().collect();
        let (bound, measured): (f64, f64) = (fields[7].parse().unwrap(), fields[8].parse().unwrap());
        assert!(
            measured <= bound,
            "{name}: measured {measured:e} past its bound {bound:e}"
        );
        assert!(fields[3].parse::<f64>().unwrap() > 0.0, "{row}");
        ran += 1;
    }
    assert_eq!(ran, 8, "{stdout}");
    assert_eq!(stdout.matches("<- planner's choice").count(), 1, "{stdout}");
    assert!(
        stdout.contains("the exact sum is a compensated dot product"),
        "{stdout}"
    );
}
