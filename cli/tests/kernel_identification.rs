//! `blurlab check` reading the kernels people bring: a line at any angle, acceleration, MATLAB's
//! `fspecial('motion')`, a 1×N box at either origin phase, a defocus disc, a Gaussian, kernels of
//! a handful of cells — each identified as its family with its parameters — and the fit's 95 %
//! intervals, whose coverage is measured here over 200 seeded noisy kernels.

mod common;

use blurlab::check::fit::{fit, fit_family, Family, Fit};
use blurlab::psf::{build, Model, Options};
use common::Rng;
use ndarray::Array2;

/// The kernel `psf SPEC --origin x,y` writes.
fn kernel(spec: &str, origin: [f64; 2]) -> Array2<f64> {
    let model = Model::from_specs(&[spec]).unwrap();
    let opts = Options {
        phase: origin,
        ..Options::default()
    };
    build(&model, &opts).unwrap().weights().clone()
}

fn best(k: &Array2<f64>) -> Fit {
    fit(k).unwrap().remove(0)
}

/// `check`'s exit status and stdout in `dir`.
fn check(dir: &std::path::Path, args: &[&str]) -> (i32, String) {
    let o = common::blurlab_command()
        .arg("check")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    (o.status.code().unwrap_or(-1), text)
}

/// A value within `tol` of `truth`, or (where the fit is exact) to rounding.
fn near(e: blurlab::check::fit::Estimate, truth: f64, tol: f64) -> bool {
    (e.value - truth).abs() <= tol
}

/// A 20 px line at 0°, 30°, 45° and 90°, and acceleration along x and obliquely, are each their
/// family, with length and angle to rounding (they are the model's cell integrals exactly).
#[test]
fn lines_and_accelerations_at_any_angle_are_their_family() {
    for (spec, family, length, angle) in [
        ("uniform:length=20", Family::Uniform, 20.0, 0.0),
        ("uniform:length=20,angle=30", Family::Uniform, 20.0, 30.0),
        ("uniform:length=20,angle=45", Family::Uniform, 20.0, 45.0),
        ("uniform:length=20,angle=90", Family::Uniform, 20.0, 90.0),
        ("accel:length=30", Family::Accel, 30.0, 0.0),
        ("accel:length=25,angle=-40", Family::Accel, 25.0, -40.0),
        ("accel:length=18,angle=150", Family::Accel, 18.0, 150.0),
    ] {
        let f = best(&kernel(spec, [0.5, 0.5]));
        assert_eq!(f.family, family, "{spec}: {f:?}");
        assert!(near(f.extent, length, 1e-9), "{spec}: {f:?}");
        assert!(near(f.angle.unwrap(), angle, 1e-9), "{spec}: {f:?}");
    }
}

/// A disc and a Gaussian, off the cell centre, are theirs, with radius, σ and position.
#[test]
fn a_disc_and_a_gaussian_are_theirs() {
    for (spec, family, extent) in [
        ("disc:radius=4.5", Family::Disc, 4.5),
        ("gauss:sigma=1.3", Family::Gauss, 1.3),
    ] {
        let f = best(&kernel(spec, [0.3, 0.7]));
        assert_eq!(f.family, family, "{spec}: {f:?}");
        assert!(near(f.extent, extent, 1e-9), "{spec}: {f:?}");
        assert!(
            near(f.phase[0], 0.3, 1e-9) && near(f.phase[1], 0.7, 1e-9),
            "{spec}: {f:?}"
        );
        assert!(f.angle.is_none());
    }
}

/// fspecial's lines, L = 5 … 41 and five angles, are uniform motion of length L. Along an axis
/// they are the cell integrals exactly (a box with half-weight ends), so the length is exact.
/// Obliquely they are not cell integrals: the weights differ from the model's only within the
/// 1 px of distance-weighting at each end and across the line, so the length is pinned to
/// within 1 px and the angle to within the 1 px each end may move over the L − 1 between them.
#[test]
fn fspecial_motion_kernels_are_uniform_motion_of_their_length() {
    for len in [5.0, 9.0, 13.0, 17.0, 21.0, 25.0, 29.0, 33.0, 37.0, 41.0] {
        for theta in [0.0, 30.0, 45.0, 90.0, 120.0] {
            let f = best(&common::fspecial_motion(len, theta));
            assert_eq!(f.family, Family::Uniform, "L {len} θ {theta}: {f:?}");
            let exact = theta % 90.0 == 0.0;
            let (tol_l, tol_a) = if exact {
                (1e-9, 1e-9)
            } else {
                (1.0, (2.0 / (len - 1.0)).atan().to_degrees())
            };
            assert!(near(f.extent, len, tol_l), "L {len} θ {theta}: {f:?}");
            let a = f.angle.unwrap().value;
            let gap = ((a + theta + 90.0).rem_euclid(180.0) - 90.0).abs();
            assert!(gap <= tol_a, "L {len} θ {theta}: angle {a} ({gap}° off)");
        }
    }
}

/// A 1×N box (`fspecial('motion', N, 0)` for odd N, `ones(1, N)/N` for any) is uniform motion of
/// N px starting on a cell edge; held against `uniform:length=N` at the default cell-centre
/// origin it fails, and the diagnosis names the origin that makes it pass.
#[test]
fn a_box_is_uniform_motion_and_its_origin_is_named() {
    let dir = common::temp_dir("box-kernels");
    for n in [20usize, 21] {
        let name = format!("box{n}.csv");
        std::fs::write(dir.join(&name), vec!["1"; n].join(",") + "\n").unwrap();
        let (code, out) = check(&dir, &[&name]);
        assert_eq!(code, 0, "{out}");
        assert!(
            out.contains(&format!("verdict: the kernel is `uniform:angle=0,length={n}`")),
            "{out}"
        );
        let model = format!("uniform:length={n}");
        let (code, out) = check(&dir, &[&name, "--model", &model]);
        assert_eq!(code, 1, "{out}");
        assert!(out.contains("rerun with `--origin 0.000,0.500`"), "{out}");
        let (code, out) = check(&dir, &[&name, "--model", &model, "--origin", "0,0.5"]);
        assert_eq!(code, 0, "{out}");
    }
}

/// Kernels of 5 to 15 cells are fitted as far as their cells allow, not refused: a 5-cell line
/// is recovered; a 3 px oblique line in a handful of cells, which several lines reproduce
/// exactly (as many parameters as cells), is reproduced to rounding with the parameters its
/// cells cannot pin marked unresolved; a 3×3 binomial gets a fit and a verdict (exit 0 or 1).
#[test]
fn kernels_of_a_few_cells_are_fitted() {
    let f = best(&kernel("uniform:length=4", [0.5, 0.5]));
    assert_eq!((f.family, f.points), (Family::Uniform, 5), "{f:?}");
    assert!(near(f.extent, 4.0, 1e-9), "{f:?}");
    let small = kernel("uniform:length=3,angle=25", [0.5, 0.5]);
    assert!(small.len() <= 15, "{}", small.len());
    let f = best(&small);
    assert_eq!(f.family, Family::Uniform, "{f:?}");
    assert!(f.rms < 1e-15, "{f:?}");
    let dir = common::temp_dir("small-kernels");
    let (code, out) = {
        use ndarray_npy::WriteNpyExt;
        small
            .write_npy(std::fs::File::create(dir.join("small.npy")).unwrap())
            .unwrap();
        check(&dir, &["small.npy"])
    };
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("unresolved"), "{out}");
    std::fs::write(dir.join("binomial.csv"), "1,2,1\n2,4,2\n1,2,1\n").unwrap();
    let (code, out) = check(&dir, &["binomial.csv"]);
    assert!(code == 0 || code == 1, "{out}");
    assert!(out.contains("verdict:") && out.contains("3×3 cells"), "{out}");
}

/// Once a verdict is printed the run ends with it: a kernel too large to fit, held against a
/// model it is not, gets its verdict, a diagnosis saying why none was fitted, and status 1.
#[test]
fn a_verdict_is_never_followed_by_an_error() {
    let dir = common::temp_dir("verdict-then-fit");
    let (code, err) = common::run_in(&dir, &["psf", "disc:radius=70", "--out", "k.npy"]);
    assert_eq!(code, 0, "{err}");
    let (code, out) = check(&dir, &["k.npy", "--model", "disc:radius=69"]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("verdict: the kernel is not"), "{out}");
    assert!(
        out.contains("diagnosis: not attempted") && out.contains("141×141 cells"),
        "{out}"
    );
    assert!(!out.contains("error:"), "{out}");
}

/// How often the 95 % intervals cover the truth, over 200 seeds of white noise (σ = 2·10⁻⁴ a
/// cell) on a 10.4 px line at −12° and a Gaussian of σ 1.3 at an off-centre phase. The intervals
/// are linearised, and the cell integrals have kinks where a path's end crosses a cell edge, so
/// what is claimed (THEORY §3.3) is what was measured: at least 90 % and at most 95 %. An
/// interval covering 90 % of the time covers 167 or fewer of 200 with probability 1.5·10⁻³
/// (binomial); one covering 95 %, 199 or more with probability 4·10⁻⁴. The counts are printed
/// (run with `--nocapture`).
#[test]
fn the_intervals_cover_the_truth_as_often_as_they_claim() {
    let cases = [
        (Family::Uniform, "uniform:length=10.4,angle=-12", vec![10.4, -12.0]),
        (Family::Gauss, "gauss:sigma=1.3", vec![1.3]),
    ];
    for (family, spec, truth) in cases {
        let clean = kernel(spec, [0.3, 0.6]);
        let mut covered = vec![0; truth.len() + 2];
        for seed in 0..200 {
            let mut rng = Rng(seed + 1);
            let noisy = clean.mapv(|v| v + 2e-4 * rng.normal());
            let f = fit_family(&noisy, family).unwrap();
            let mut est = vec![(f.extent, truth[0])];
            if let (Some(a), Some(t)) = (f.angle, truth.get(1)) {
                est.push((a, *t));
            }
            est.push((f.phase[0], 0.3));
            est.push((f.phase[1], 0.6));
            for (k, (e, t)) in est.iter().enumerate() {
                if (e.value - t).abs() <= e.half_width {
                    covered[k] += 1;
                }
            }
        }
        eprintln!("{spec}: intervals covering the truth in 200 seeds (extent, [angle,] x, y): {covered:?}");
        for c in &covered {
            assert!((168..=198).contains(c), "{spec}: {covered:?} of 200");
        }
    }
}
