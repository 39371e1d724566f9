//! The measuring commands end to end: `sfr` on a picture written here (its CSV is the library's
//! measurement digit for digit, its model columns the closed forms), and `check` on kernels
//! stored as float64, float32 and 6-digit text, right and wrong.

mod common;

use common::temp_dir;

#[test]
fn sfr_reads_a_picture_and_writes_the_measurement_and_the_model() {
    use blurlab::chart::EdgeBlur;
    use blurlab::sfr::{measure, Roi, SfrOptions};
    let dir = temp_dir("cli-sfr");
    let blur = EdgeBlur::BSpline { order: 1, width: 3.0 };
    // An exact area-sampled edge 5° from the vertical, stored as f32 (what the CLI reads back).
    let picture = common::edge_picture(64, 128, 5.0, blur).mapv(|v| v as f32 as f64);
    exr::prelude::write_rgb_file(dir.join("edge.exr"), 64, 128, |x, y| {
        let v = picture[[y, x]] as f32;
        (v, v, v)
    })
    .unwrap();
    let o = common::blurlab_command()
        .args([
            "sfr",
            "edge.exr",
            "--channel",
            "r",
            "--csv",
            "s.csv",
            "--out",
            "s.png",
            "--model",
            "uniform:length=3,angle=-5",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("vertical edge 5.000°") && stdout.contains("MTF50"),
        "{stdout}"
    );
    assert!(dir.join("s.png").is_file());
    // The CSV is the library's measurement of the same pixels, digit for digit, and the model
    // columns are the closed forms along the normal.
    let expected = measure(&picture, Roi::whole(64, 128), SfrOptions::default()).unwrap();
    let csv = std::fs::read_to_string(dir.join("s.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("frequency,sfr,noise_sd,model_h,model_h_aperture"));
    // (along the measured normal, which is the model's direction within the angle's error).
    let measured = expected.angle_deg.to_radians();
    let (c, s) = (measured.cos(), measured.sin());
    let off = (5f64.to_radians() - measured).cos();
    for (line, p) in lines.zip(&expected.points) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!((v[0], v[1], v[2]), (p.frequency, p.sfr, p.noise_sd), "{line}");
        let h = blur.transfer(v[0] * off);
        let aperture = (blurlab::numeric::sinc(v[0] * c) * blurlab::numeric::sinc(v[0] * s)).abs();
        assert!(
            (v[3] - h).abs() < 1e-12 && (v[4] - h * aperture).abs() < 1e-12,
            "{line}"
        );
    }
}

#[test]
fn check_holds_a_kernel_against_its_model_with_the_storage_bound() {
    use ndarray_npy::WriteNpyExt;
    let dir = temp_dir("cli-check");
    let run = |args: &[&str]| {
        let o = common::blurlab_command().args(args).current_dir(&dir).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let model = "uniform:length=7.5,angle=20";
    assert_eq!(run(&["psf", model, "--out", "k.npy"]).0, Some(0));
    // float64 as written: the model's, within the float64 bound.
    let (code, out, err) = run(&["check", "k.npy", "--model", model]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("verdict: the kernel is `uniform"), "{out}");
    // The same weights as float32 and as 6-digit text: still the model's, within their bounds.
    let weights: ndarray::Array2<f64> = ndarray_npy::read_npy(dir.join("k.npy")).unwrap();
    let mut f32_bytes = vec![];
    weights.mapv(|v| v as f32).write_npy(&mut f32_bytes).unwrap();
    std::fs::write(dir.join("k32.npy"), f32_bytes).unwrap();
    let text: String = weights
        .outer_iter()
        .map(|r| r.iter().map(|v| format!("{v:.5e}")).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(dir.join("k6.csv"), text).unwrap();
    for file in ["k32.npy", "k6.csv"] {
        let (code, out, err) = run(&["check", file, "--model", model]);
        assert_eq!(code, Some(0), "{file}: {out}{err}");
    }
    // A different length, or the right one with its origin elsewhere, is not the model: exit 1.
    for wrong in [
        vec!["--model", "uniform:length=7.6,angle=20"],
        vec!["--model", model, "--origin", "0.1,0.5"],
    ] {
        let mut args = vec!["check", "k.npy"];
        args.extend(wrong.iter().copied());
        let (code, out, _) = run(&args);
        assert_eq!(code, Some(1), "{args:?}: {out}");
        assert!(out.contains("verdict: the kernel is not"), "{out}");
    }
    // What it cannot judge is bad input.
    assert_eq!(run(&["check", "k.npy", "--model", "arc:radius=3,sweep=90"]).0, Some(2));
    assert_eq!(run(&["check", "missing.npy", "--model", model]).0, Some(2));
}

/// A point spread in a picture (a defocused light on black, as a render stores it in f32): its
/// region is the kernel, and the gap map is written.
#[test]
fn check_measures_a_point_spread_inside_a_picture() {
    let dir = temp_dir("cli-spot");
    let run = |args: &[&str]| {
        let o = common::blurlab_command().args(args).current_dir(&dir).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    assert_eq!(run(&["psf", "disc:radius=3", "--out", "d.npy"]).0, Some(0));
    let spot: ndarray::Array2<f64> = ndarray_npy::read_npy(dir.join("d.npy")).unwrap();
    let (h, w) = spot.dim();
    // 40×32 of black with the spot at (11, 9), scaled as a light would be.
    exr::prelude::write_rgb_file(dir.join("spot.exr"), 40, 32, |x, y| {
        let v = if (11..11 + w).contains(&x) && (9..9 + h).contains(&y) {
            3.5 * spot[[y - 9, x - 11]] as f32
        } else {
            0.0
        };
        (v, v, v)
    })
    .unwrap();
    let roi = format!("11,9,{w},{h}");
    let (code, out, err) = run(&[
        "check",
        "spot.exr",
        "--roi",
        &roi,
        "--model",
        "disc:radius=3",
        "--map",
        "gap.png",
    ]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("sum 3.5") && dir.join("gap.png").is_file(), "{out}");
    // The region one pixel off cuts the spot: not the model.
    let (code, out, _) = run(&[
        "check",
        "spot.exr",
        "--roi",
        &format!("12,9,{w},{h}"),
        "--model",
        "disc:radius=3",
    ]);
    assert_eq!(code, Some(1), "{out}");
    assert_eq!(
        run(&["check", "spot.exr", "--roi", "30,30,20,20", "--model", "disc:radius=3"]).0,
        Some(2)
    );
}
