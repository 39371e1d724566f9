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

/// A `w × h` picture of a straight edge through the centre, `angle` degrees from the vertical,
/// dark (0) left and bright (1) right, blurred across by `blur`, each pixel its exact area
/// integral (the library's [`blurlab::chart::SlantedEdge`]).
#[allow(dead_code)]
pub fn edge_picture(w: usize, h: usize, angle: f64, blur: blurlab::chart::EdgeBlur) -> ndarray::Array2<f64> {
    blurlab::chart::SlantedEdge::centred(w, h, angle, blur)
        .picture(w, h)
        .expect("a slanted edge")
}

/// SplitMix64: the tests' own seeded numbers, the same on every platform.
#[allow(dead_code)]
pub struct Rng(pub u64);

#[allow(dead_code)]
impl Rng {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller on two uniforms).
    pub fn normal(&mut self) -> f64 {
        let (a, b) = (self.next().max(1e-300), self.next());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// `fspecial('motion', len, theta)` as MATLAB writes it: a segment of `len − 1` px between cell
/// centres through the middle, at `theta` counter-clockwise (so `−theta` in blurlab's y-down
/// angles), each cell weighted `max(0, 1 − d)` by its distance `d` to the segment.
#[allow(dead_code)]
pub fn fspecial_motion(len: f64, theta: f64) -> ndarray::Array2<f64> {
    let half = (len - 1.0).max(0.0) / 2.0;
    let r = half.ceil() as i64 + 1;
    let (c, s) = (theta.to_radians().cos(), -theta.to_radians().sin());
    let n = (2 * r + 1) as usize;
    let k = ndarray::Array2::from_shape_fn((n, n), |(y, x)| {
        let (px, py) = (x as f64 - r as f64, y as f64 - r as f64);
        let along = (px * c + py * s).clamp(-half, half);
        (1.0 - (px - along * c).hypot(py - along * s)).max(0.0)
    });
    let sum: f64 = k.iter().sum();
    k / sum
}

/// Each `(arguments, words the message must hold)` run in `dir` must exit 2 with one line that
/// holds every word, and leave the folder's files as they were.
#[allow(dead_code)]
pub fn assert_refused(dir: &Path, cases: &[(&[&str], &[&str])]) {
    for (args, needles) in cases {
        let before = files(dir);
        let (code, err) = run_in(dir, args);
        assert_eq!(code, 2, "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: the message does not name {n}: {err}");
        }
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
        assert_eq!(files(dir), before, "{args:?} left files behind");
    }
}
