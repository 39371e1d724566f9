//! What the test files share: the CLI run hermetically.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The `blurlab` binary with an environment of its own: no `BLURLAB_CALIBRATION`, and `HOME`
/// and `XDG_CONFIG_HOME` in an empty folder, so no calibration file outside the checkout can
/// change what a test sees.
pub fn blurlab_command() -> Command {
    let home: PathBuf = std::env::temp_dir().join(format!("blurlab-test-home-{}", std::process::id()));
    std::fs::create_dir_all(&home).expect("temporary home");
    let mut c = Command::new(env!("CARGO_BIN_EXE_blurlab"));
    c.env_remove("BLURLAB_CALIBRATION")
        .env("HOME", &home)
        .env("XDG_CONFIG_HOME", &home);
    c
}

/// An empty folder of the test's own under the system's temporary folder.
#[allow(dead_code)] // Not every test file uses each helper.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("blurlab-rel-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the CLI in `dir`: its exit status (-1 for a signal) and stderr.
#[allow(dead_code)]
pub fn run_in(dir: &Path, args: &[&str]) -> (i32, String) {
    let o = blurlab_command().args(args).current_dir(dir).output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into())
}

/// Files under `dir` (recursively), relative, sorted.
#[allow(dead_code)]
pub fn files(dir: &Path) -> Vec<String> {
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

/// The blur across the edge: an LSF that is a B-spline (a box of width `width` convolved with
/// itself `order − 1` times; order 0 is no blur).
#[derive(Clone, Copy, Debug)]
#[allow(dead_code)]
pub struct Blur {
    /// Boxes convolved (0: no blur).
    pub order: u32,
    /// Width of each box, pixels.
    pub width: f64,
}

#[allow(dead_code)]
impl Blur {
    /// `|L̂(f)|`, f along the normal.
    pub fn transfer(&self, f: f64) -> f64 {
        blurlab::numeric::sinc(f * self.width).abs().powi(self.order as i32)
    }

    /// The second antiderivative of the ESF (step ⊛ LSF): the order-th central difference of
    /// `t₊^(order+2)/(order+2)!` (the step integrated twice more), divided by width^order.
    pub fn esf2(&self, s: f64) -> f64 {
        let k = self.order as i32;
        let fact: f64 = (1..=k + 2).map(f64::from).product();
        let q = |t: f64| t.max(0.0).powi(k + 2) / fact;
        let mut sum = 0.0;
        let mut binom = 1.0;
        for i in 0..=k {
            let shift = (k as f64 / 2.0 - i as f64) * self.width;
            sum += if i % 2 == 0 { binom } else { -binom } * q(s + shift);
            binom = binom * (k - i) as f64 / (i + 1) as f64;
        }
        sum / self.width.powi(k)
    }
}

/// A `w × h` picture of a straight edge through the centre, `angle` degrees from the vertical,
/// dark (0) left and bright (1) right, blurred across by `blur`: each pixel the exact integral
/// over its square, `[G(s₀+a+b) − G(s₀+a) − G(s₀+b) + G(s₀)]/(ab)` with `G` the ESF's second
/// antiderivative and `s = a(x − x₀) + b(y − y₀)` the signed distance.
#[allow(dead_code)]
pub fn edge_picture(w: usize, h: usize, angle: f64, blur: Blur) -> ndarray::Array2<f64> {
    let (a, b) = (angle.to_radians().cos(), -angle.to_radians().sin());
    let (x0, y0) = (w as f64 / 2.0 + 0.137, h as f64 / 2.0);
    ndarray::Array2::from_shape_fn((h, w), |(j, i)| {
        let s0 = a * (i as f64 - x0) + b * (j as f64 - y0);
        let g = |s: f64| blur.esf2(s);
        (g(s0 + a + b) - g(s0 + a) - g(s0 + b) + g(s0)) / (a * b)
    })
}
