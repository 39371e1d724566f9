//! The travelling curtain (THEORY §4.3): a still scene gets the same dose everywhere, a
//! uniformly moving point under a rolling shutter is skewed as the closed form says (in the
//! reference and in the paper's method), the curtain targets' measured SFR agrees with the
//! derived model within its derived bound while the paper's (3-16) reading fails it, and bad
//! curtains are refused naming the field.

use blurlab::pipeline::{compute, Options};
use blurlab::psf::ShutterSpec;
use blurlab::scene::Scene;
use blurlab_cli::rendered::{evaluate, render, EdgeTarget, Expected};
use ndarray::Array2;
use std::path::Path;

fn builtin(name: &str) -> &'static str {
    blurlab::scene::BUILTIN.iter().find(|b| b.0 == name).unwrap().2
}

fn parse(src: &str) -> Scene {
    Scene::parse(src, Path::new("t.toml")).unwrap()
}

/// The dose of a film point is the integral over time of the share of its cone that passes the
/// slit. For a box window of length 1 behind a slit in front of the film that share is a
/// strip's area in a disc (`Timing::box_transmittance`); its integral must be the window's
/// length at the frame's first column, its centre and its last column, so the frame's edges
/// are not under-exposed. The midpoint rule's error is at most `span·L·h/4` for an integrand
/// with Lipschitz constant `L = 4/(π ρ)` (the chord share's slope is at most `2/(π ρ)`).
/// The same share, computed instead as the window convolved with the aperture's chord density
/// (`ShutterSpec::spread`, the stage-2 route), agrees at its knots within the midpoint rule's
/// cost of the window's two jumps, `2 · 2/m` with `m = 256` angles.
#[test]
fn a_still_scene_gets_the_same_dose_everywhere() {
    let scene = Scene::load_or_builtin(Path::new("edge-slit-defocus")).unwrap();
    let timing = scene.camera.timing(0).unwrap();
    let rho = timing.spread_time();
    assert!(rho > 0.05, "a slit in front of the film spreads the window: ρ = {rho}");
    let h = 1e-4;
    for x in [0.0, 48.0, 96.0] {
        let chief = timing.delay(x, 36.0, None);
        let (a, b) = (chief - rho - 0.1, chief + 1.0 + rho + 0.1);
        let steps = ((b - a) / h).ceil() as usize;
        let dose: f64 = (0..steps)
            .map(|k| timing.box_transmittance(a + (k as f64 + 0.5) * h, chief, 0.0, 1.0) * h)
            .sum();
        let bound = (b - a) * (4.0 / (std::f64::consts::PI * rho)) * h / 4.0;
        assert!((dose - 1.0).abs() <= bound, "x = {x}: dose {dose}, bound {bound}");
    }
    let spread = ShutterSpec::default().spread(0.0, rho, 129).unwrap();
    let ShutterSpec::Table { points } = spread else {
        panic!("a table")
    };
    for [t, s] in points {
        let closed = timing.box_transmittance(t, 0.0, 0.0, 1.0);
        assert!(
            (s - closed).abs() <= 4.0 / 256.0 + 1e-12,
            "t = {t}: {s} against {closed}"
        );
    }
    // The renderer: a still scene through the slit is the same picture as without it, sample
    // for sample (the curtain moves each sample's time, never its weight), in both methods.
    let without = parse(&builtin("edge-slit-defocus").replace(
        "curtain = { direction = \"right\", travel = 2.0, distance = 0.05 }\n",
        "",
    ));
    assert!(without.camera.curtain.is_none());
    let options = Options {
        reference: Some(4),
        ..Options::default()
    };
    let (with_images, _) = compute(&scene, "with", &options).unwrap();
    let (without_images, _) = compute(&without, "without", &options).unwrap();
    assert_eq!(with_images.reference, without_images.reference);
    let most = with_images.blurred[0]
        .iter()
        .zip(&without_images.blurred[0])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(most <= 1e-12, "paper's method: {most}");
}

/// Per-row intensity centroids `(row, x̄, Σ g, Σ |x − x̄|)` of rows whose sum exceeds `floor`.
fn row_centroids(img: &Array2<f64>, floor: f64) -> Vec<(usize, f64, f64, f64)> {
    img.outer_iter()
        .enumerate()
        .filter_map(|(r, row)| {
            let sum: f64 = row.sum();
            (sum > floor).then(|| {
                let mean = row.iter().enumerate().map(|(i, g)| (i as f64 + 0.5) * g).sum::<f64>() / sum;
                let spread = row
                    .iter()
                    .enumerate()
                    .filter(|(_, g)| **g > 0.0)
                    .map(|(i, _)| (i as f64 + 0.5 - mean).abs())
                    .sum::<f64>();
                (r, mean, sum, spread)
            })
        })
        .collect()
}

/// A flat disc moving uniformly at `v` px per unit time under a rolling shutter whose row `r`
/// opens at `(r + ½)/H · T_r` for the shutter's `T`: row `r` sees the disc's centre sweep from
/// `x₀ + v D_r` to `x₀ + v (D_r + T)`, so its lit-time profile (one point sample a pixel) is
/// symmetric about `x₀ + v (D_r + T/2)` and non-increasing away from it, and the centroid of
/// its samples is within half a pixel of that (pair each sample with its mirror image). The
/// reference's stratified times err by at most `2/N` a pixel (one lit interval: at most two
/// strata are partly lit), which moves a row's centroid by at most `(2/N) Σ|x − x̄| / (Σ g −
/// 2n/N)`. The paper's method adds its kernel's end cells (half a pixel) and its bands' timing
/// (the band tolerance). The skew `v T_r / H` pixels per row follows,
/// and the least-squares slope over the rows is within `Σ|r − r̄| E_r / Σ(r − r̄)²`.
#[test]
fn a_uniformly_moving_point_is_skewed_as_the_rolling_shutter_says() {
    let src = builtin("disc").replace("length = 1.0 }", "length = 0.25 }").replace(
        "height = 120\n",
        "height = 120\ncurtain = { direction = \"down\", travel = 1.0, lines = true }\n",
    );
    let scene = parse(&src);
    let n = 64;
    let options = Options {
        reference: Some(n),
        ..Options::default()
    };
    let (images, _) = compute(&scene, "rolling disc", &options).unwrap();
    let reference = &images.reference.as_ref().unwrap()[0];
    let paper = &images.blurred[0];
    // The disc's centre at the instant (t = 0) and its image speed, from the camera.
    let camera = blurlab::render::Projector::new(&scene);
    let (path, _) = camera.image_path(0, 8).unwrap().unwrap();
    let (first, last) = (path[0], path[path.len() - 1]);
    let v = (last[1] - first[1]) / (last[0] - first[0]);
    let x0 = first[1] - v * first[0];
    let (h, t) = (120.0, 0.25);
    let predicted = |r: usize| x0 + v * ((r as f64 + 0.5) / h * 1.0 + t / 2.0);
    let skew = v / h;
    assert!(skew > 0.25, "the test needs a visible skew: {skew} px per row");
    let late = 0.5 + blurlab::blur::Settings::default().band_displacement;
    for (name, img, extra) in [("reference", reference, 0.0), ("paper", paper, late)] {
        let rows = row_centroids(img, 1.0);
        assert!(rows.len() > 20, "{name}: {} rows", rows.len());
        let mut errors = vec![];
        for &(r, mean, sum, spread) in &rows {
            let noise = if name == "reference" {
                let count = img.row(r).iter().filter(|g| **g > 0.0).count() as f64;
                (2.0 / n as f64) * spread / (sum - 2.0 * count / n as f64)
            } else {
                0.0
            };
            let bound = 0.5 + extra + noise + 1e-9;
            let e = (mean - predicted(r)).abs();
            assert!(
                e <= bound,
                "{name} row {r}: centroid {mean}, predicted {}, bound {bound}",
                predicted(r)
            );
            errors.push(bound);
        }
        let rbar = rows.iter().map(|r| r.0 as f64).sum::<f64>() / rows.len() as f64;
        let sxx: f64 = rows.iter().map(|r| (r.0 as f64 - rbar).powi(2)).sum();
        let slope = rows.iter().map(|r| (r.0 as f64 - rbar) * r.1).sum::<f64>() / sxx;
        let bound: f64 = rows
            .iter()
            .zip(&errors)
            .map(|(r, e)| (r.0 as f64 - rbar).abs() * e)
            .sum::<f64>()
            / sxx;
        assert!(
            (slope - skew).abs() <= bound,
            "{name}: slope {slope} px per row against {skew} (bound {bound})"
        );
    }
}

/// The curtain targets rendered with a few samples: the reference's SFR is within its derived
/// bound of the derived prediction (the motion's H at `f·n/k`), and the paper's method is its
/// own closed-form banded picture to the convolution's tolerance. The paper's own prediction
/// (the motion unchanged, times (3-16) with its diffraction cut-off, which at the film is
/// infinite) fails the same bound: the test tells a wrong model.
#[test]
fn curtain_targets_agree_with_the_derived_model_and_not_with_3_16() {
    for name in ["edge-slit-along", "edge-rolling"] {
        let scene = Scene::load_or_builtin(Path::new(name)).unwrap();
        let t = EdgeTarget::from_scene(&scene).unwrap();
        let k = t.skew.unwrap().stretch;
        assert!((k - 1.0).abs() > 0.01, "{name}: k = {k}");
        let n = 8;
        let e = Expected::of(&t, &scene.exposure().unwrap(), n).unwrap();
        let renders = render(&scene, name, n, 3).unwrap();
        let row = evaluate((name, "test"), t, &e, &renders, n).unwrap();
        assert!(row.reference_passes(), "{name}: {:?}", row.diagnosis());
        assert!(
            row.paper_pixels.0 <= row.paper_pixels.1,
            "{name}: {:?}",
            row.paper_pixels
        );
        let quoted_fails = row
            .points
            .iter()
            .any(|p| (p.reference - p.quoted).abs() > p.reference_bound);
        assert!(quoted_fails, "{name}: the paper's (3-16) reading passed");
        // The measured edge is the derived one: its angle to the SFR's fit.
        let derived = (-row.target.normal[1]).atan2(row.target.normal[0]).to_degrees();
        assert!(
            (row.angle_deg - derived).abs() < 0.05,
            "{name}: {} against {derived}",
            row.angle_deg
        );
    }
}

/// Bad curtains are refused before rendering, naming the field.
#[test]
fn bad_curtains_are_refused_naming_the_field() {
    let src = builtin("edge-rolling");
    let line = "curtain = { direction = \"down\", travel = 1.0, lines = true }";
    assert!(src.contains(line));
    for (curtain, field) in [
        (
            "curtain = { direction = \"down\", travel = 0.0 }",
            "camera.curtain.travel",
        ),
        (
            "curtain = { direction = \"down\", travel = -1.0 }",
            "camera.curtain.travel",
        ),
        (
            "curtain = { direction = \"down\", travel = 1.0, distance = 0.1 }",
            "camera.curtain.distance",
        ),
        (
            "curtain = { direction = \"down\", travel = 1.0, distance = -0.1 }",
            "camera.curtain.distance",
        ),
        ("curtain = { direction = \"sideways\", travel = 1.0 }", "direction"),
        ("curtain = { direction = \"down\", travel = 1.0, speed = 2 }", "speed"),
        (
            "curtain = { direction = \"down\", travel = 1.0, wavelength = 0.0 }",
            "camera.curtain.wavelength",
        ),
    ] {
        let err = Scene::parse(&src.replace(line, curtain), Path::new("t.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{curtain}: {err}");
    }
    // A slit in front of the film needs a lens, must lie between the lens and the film, and
    // is not combined with a between-the-lens shutter.
    let lens = builtin("edge-slit-defocus");
    let line = "curtain = { direction = \"right\", travel = 2.0, distance = 0.05 }";
    for (curtain, field) in [
        (
            "curtain = { direction = \"right\", travel = 2.0, distance = 0.6 }",
            "image distance",
        ),
        (
            "curtain = { direction = \"right\", travel = 2.0, distance = 0.05, lines = true }",
            "camera.curtain.lines",
        ),
    ] {
        let err = Scene::parse(&lens.replace(line, curtain), Path::new("t.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{curtain}: {err}");
    }
    let blades = lens.replace(
        "shutter = { kind = \"box\", start = 0.0, length = 1.0 }",
        "shutter = { kind = \"between-lens\", open = 0.2, close = 0.2 }",
    );
    let err = Scene::parse(&blades, Path::new("t.toml")).unwrap_err().to_string();
    assert!(
        err.contains("camera.curtain.distance") && err.contains("between-the-lens"),
        "{err}"
    );
}

/// A point moving at `v` along a slit travelling at `V` is exposed for `T/α`, `α = 1 − v/V`
/// (longer when it runs with the slit, shorter against it): the row through a flat disc's
/// centre (chord `2R`) sums to `2R/α` times its radiance (the time the slit sees each of its
/// points, over `T`). Pixel-centre sums of that trapezoidal profile err by at most `|Δslope|/8`
/// at each of its four kinks (slopes `±1/(vT)`), and the reference's stratified times by `2/N` a
/// pixel. The spec language's `curtain:speed=V` gives the same window: `T/α` long.
#[test]
fn a_point_running_with_the_slit_is_exposed_longer_and_against_it_shorter() {
    let n = 64;
    for (direction, sign) in [("right", 1.0), ("left", -1.0)] {
        let src = builtin("disc").replace(
            "height = 120\n",
            &format!("height = 120\ncurtain = {{ direction = \"{direction}\", travel = 1.0 }}\n"),
        );
        let scene = parse(&src);
        let options = Options {
            reference: Some(n),
            ..Options::default()
        };
        let (images, _) = compute(&scene, "slit disc", &options).unwrap();
        let reference = &images.reference.as_ref().unwrap()[0];
        let camera = blurlab::render::Projector::new(&scene);
        let (path, _) = camera.image_path(0, 8).unwrap().unwrap();
        let (first, last) = (path[0], path[path.len() - 1]);
        let v = (last[1] - first[1]) / (last[0] - first[0]);
        // The slit crosses the 160 columns in one unit; the trace stays inside the frame.
        let speed = 160.0;
        let alpha = 1.0 - sign * v / speed;
        // The disc's radius in pixels: 0.8 units at 10 units with a 30° field over 120 rows.
        let radius = 0.8 * 120.0 / (2.0 * 10.0 * (15f64).to_radians().tan());
        let row = first[2].floor() as usize;
        let half = (radius * radius - (row as f64 + 0.5 - first[2]).powi(2)).sqrt();
        let lit = reference.row(row).iter().filter(|g| **g > 0.0).count() as f64;
        let sum: f64 = reference.row(row).sum();
        let want = 2.0 * half / alpha;
        let bound = 4.0 * (1.0 / v) / 8.0 + 2.0 / n as f64 * lit;
        assert!(
            (sum - want).abs() <= bound,
            "{direction}: row sum {sum}, want {want} (α = {alpha}), bound {bound}"
        );
        let model = blurlab::psf::Model::from_specs(&[
            format!("uniform:length={}", sign * v),
            format!("curtain:speed={speed}"),
        ])
        .unwrap();
        let (w0, w1) = model.shutter.unwrap().compile("shutter").unwrap().window();
        assert!(
            ((w1 - w0) - 1.0 / alpha).abs() < 1e-12,
            "{direction}: spec window {w0}..{w1}"
        );
    }
}

/// A delayed window puts a kernel's displacement zero off its support: the kernel is padded
/// with zeros out to it (content lands where the path is during the window, not at the
/// instant), and an origin past the PSF cell budget is refused naming `psf.origin` (the fuzzer's
/// `blur … --reference 1.9e103` had overflowed the padding's size into a panic).
#[test]
fn kernels_reach_a_far_displacement_zero_by_padding_or_are_refused() {
    use blurlab::convolve::Kernel;
    use blurlab::psf::{build, Model, Options};
    let mut model = Model::from_specs(&["uniform:length=8"]).unwrap();
    model.shutter = Some(ShutterSpec::default().delayed(1.0));
    model.reference = Some(0.0);
    let psf = build(&model, &Options::default()).unwrap();
    let kernel = Kernel::from_psf(&psf).unwrap();
    // Content seen over [1, 2] moves 8 to 16 px from where it is at t = 0.
    let (w, _) = kernel.size();
    assert_eq!(kernel.anchor.0, 0);
    let first = kernel.weights.row(0).iter().position(|v| *v > 0.0).unwrap();
    let last = w - 1 - kernel.weights.row(0).iter().rev().position(|v| *v > 0.0).unwrap();
    assert_eq!((first, last), (8, 16), "{:?}", kernel.weights.row(0));
    assert!((kernel.weights.sum() - 1.0).abs() < 1e-12);
    model.reference = Some(-1.9e103);
    let psf = build(&model, &Options::default()).unwrap();
    let err = Kernel::from_psf(&psf).unwrap_err().to_string();
    assert!(err.contains("psf.origin"), "{err}");
}
