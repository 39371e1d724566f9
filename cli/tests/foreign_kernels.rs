//! Kernels written the way other tools write them, through `blurlab check`: MATLAB's
//! `fspecial('motion', len, theta)` (a line drawn by distance-weighted anti-aliasing) and
//! Boracchi & Foi's random-trajectory generator (a sampled trajectory splatted bilinearly onto
//! the grid). Neither is a pixel-cell integral, so neither is blurlab's model within its bound,
//! and the verdict says what each is instead; the fit recovers a kernel's parameters (the
//! coverage of its intervals is measured in `kernel_identification.rs`).

mod common;

use blurlab::check::fit::{fit, Family};
use common::Rng;
use ndarray::Array2;

/// A kernel as Boracchi & Foi's generator makes one: a trajectory of `steps` positions whose
/// velocity changes by a random (Gaussian, `shake`) amount each step, scaled to `length`
/// pixels of travel; each position splatted onto the four cells around it by bilinear weights;
/// normalised. `shake = 0` is a straight line at constant speed along `angle`.
fn boracchi_foi(length: f64, angle: f64, shake: f64, seed: u64) -> Array2<f64> {
    let steps = 2000;
    let mut rng = Rng(seed);
    let (mut v, mut p) = ([angle.to_radians().cos(), angle.to_radians().sin()], [0.0f64, 0.0]);
    let mut points = vec![p];
    for _ in 0..steps {
        v = [v[0] + shake * rng.normal(), v[1] + shake * rng.normal()];
        let n = v[0].hypot(v[1]);
        v = [v[0] / n, v[1] / n];
        p = [p[0] + v[0], p[1] + v[1]];
        points.push(p);
    }
    let travel = steps as f64;
    let pts: Vec<[f64; 2]> = points
        .iter()
        .map(|q| [q[0] * length / travel, q[1] * length / travel])
        .collect();
    let (lo_x, lo_y) = pts
        .iter()
        .fold((f64::MAX, f64::MAX), |a, q| (a.0.min(q[0]), a.1.min(q[1])));
    let (hi_x, hi_y) = pts
        .iter()
        .fold((f64::MIN, f64::MIN), |a, q| (a.0.max(q[0]), a.1.max(q[1])));
    let (w, h) = ((hi_x - lo_x).ceil() as usize + 3, (hi_y - lo_y).ceil() as usize + 3);
    let mut k = Array2::zeros((h, w));
    for q in &pts {
        let (x, y) = (q[0] - lo_x + 1.0, q[1] - lo_y + 1.0);
        let (i, j) = (x.floor() as usize, y.floor() as usize);
        let (fx, fy) = (x - i as f64, y - j as f64);
        k[[j, i]] += (1.0 - fx) * (1.0 - fy);
        k[[j, i + 1]] += fx * (1.0 - fy);
        k[[j + 1, i]] += (1.0 - fx) * fy;
        k[[j + 1, i + 1]] += fx * fy;
    }
    let sum: f64 = k.iter().sum();
    k.mapv_inplace(|v| v / sum);
    k
}

/// Writes `k` as MATLAB's `writematrix` writes a CSV (up to 15 significant digits).
fn write_csv(path: &std::path::Path, k: &Array2<f64>) {
    let text: String = k
        .rows()
        .into_iter()
        .map(|r| r.iter().map(|v| format!("{v:.14e}")).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(path, text).unwrap();
}

fn check(dir: &std::path::Path, args: &[&str]) -> (i32, String) {
    let o = common::blurlab_command()
        .arg("check")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stdout).into())
}

/// fspecial's line is uniform motion's density but not its cell integrals: against the uniform
/// model it fails with "density … but not its pixel-cell integrals"; against acceleration from
/// rest it fails as "closer to constant speed than to the model's family, a path that accelerates"; and
/// of the three families the fit finds uniform motion best.
#[test]
fn fspecial_kernels_are_told_from_the_model_and_from_acceleration() {
    let dir = common::temp_dir("fspecial");
    write_csv(&dir.join("fspecial.csv"), &common::fspecial_motion(12.0, 30.0));
    let (code, out) = check(&dir, &["fspecial.csv", "--model", "uniform:length=12,angle=-30"]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("verdict: the kernel is not"), "{out}");
    assert!(
        out.contains("the model's density, but not its pixel-cell integrals"),
        "{out}"
    );
    let (code, out) = check(&dir, &["fspecial.csv", "--model", "accel:length=12,angle=-30"]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("diagnosis: the kernel is closer to constant speed")
            && out.contains("than to the model's family, a path that accelerates"),
        "{out}"
    );
    let fits = fit(&common::fspecial_motion(12.0, 30.0)).unwrap();
    assert_eq!(fits[0].family, Family::Uniform, "{fits:?}");
}

/// Boracchi–Foi kernels: a shaken trajectory is none of the families (the verdict names the
/// closest); a straight, constant-speed one has uniform motion's density but, splatted rather
/// than integrated over cells, is not its kernel.
#[test]
fn boracchi_foi_kernels_are_not_pixel_integrals() {
    let dir = common::temp_dir("boracchi-foi");
    let straight = boracchi_foi(10.0, -25.0, 0.0, 1);
    let npy = |name: &str, k: &Array2<f64>| {
        use ndarray_npy::WriteNpyExt;
        k.write_npy(std::fs::File::create(dir.join(name)).unwrap()).unwrap();
    };
    npy("straight.npy", &straight);
    npy("shaken.npy", &boracchi_foi(14.0, 10.0, 0.3, 7));
    let (code, out) = check(&dir, &["straight.npy", "--model", "uniform:length=10,angle=-25"]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("but not its pixel-cell integrals"), "{out}");
    assert_eq!(fit(&straight).unwrap()[0].family, Family::Uniform);
    let (code, out) = check(&dir, &["shaken.npy", "--model", "uniform:length=14,angle=10"]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("diagnosis:"), "{out}");
}

/// A kernel blurlab rasterised is recovered exactly: `check` without `--model` fits every
/// family, names the right one first with its parameters, and passes the check against it.
#[test]
fn check_without_a_model_recovers_the_kernels_parameters() {
    let dir = common::temp_dir("fit-exact");
    let o = common::blurlab_command()
        .args([
            "psf",
            "accel:length=12.7,angle=33",
            "--origin",
            "0.2,0.6",
            "--out",
            "k.npy",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    let (code, out) = check(&dir, &["k.npy"]);
    assert_eq!(code, 0, "{out}");
    let first = out.lines().nth(1).unwrap();
    assert!(
        first.trim_start().starts_with("accel") && first.contains("length 12.7000"),
        "{out}"
    );
    assert!(
        first.contains("angle 33.000") && first.contains("origin (0.200"),
        "{out}"
    );
    assert!(out.contains("verdict: the kernel is `accel:"), "{out}");
}

/// A kernel too large to fit in reasonable time is refused before the fit starts, naming its
/// size and what to do instead (status 2, as bad input); with a model it is checked as before.
#[test]
fn a_kernel_too_large_to_fit_is_refused_naming_its_size() {
    let dir = common::temp_dir("fit-large");
    let o = common::blurlab_command()
        .args(["psf", "disc:radius=70", "--out", "k.npy"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = common::blurlab_command()
        .args(["check", "k.npy"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("141×141 cells") && err.contains("at most 16384 cells"),
        "{err}"
    );
    let (code, out) = check(&dir, &["k.npy", "--model", "disc:radius=70"]);
    assert_eq!(code, 0, "{out}");
}
