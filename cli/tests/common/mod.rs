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

/// A blur across an edge, known in closed form: its LSF's transfer function along the normal,
/// the second antiderivative of its ESF (step ⊛ LSF), which the exact pixel integral needs, and
/// how far from the edge it reaches.
#[allow(dead_code)]
pub trait EdgeBlur: Copy + std::fmt::Debug {
    /// `|L̂(f)|`, f along the normal, cycles per pixel.
    fn transfer(&self, f: f64) -> f64;
    /// `G(s) = ∫∫ e`, with `G = 0` left of the LSF's support.
    fn esf2(&self, s: f64) -> f64;
    /// Half the LSF's support, pixels.
    fn reach(&self) -> f64;
}

/// An LSF that is a B-spline: a box of width `width` convolved with itself `order − 1` times
/// (order 0 is no blur; order 1 uniform motion along the normal).
#[derive(Clone, Copy, Debug)]
#[allow(dead_code)]
pub struct Blur {
    /// Boxes convolved (0: no blur).
    pub order: u32,
    /// Width of each box, pixels.
    pub width: f64,
}

impl EdgeBlur for Blur {
    fn transfer(&self, f: f64) -> f64 {
        blurlab::numeric::sinc(f * self.width).abs().powi(self.order as i32)
    }

    /// The order-th central difference of `t₊^(order+2)/(order+2)!` (the step integrated twice
    /// more), divided by width^order.
    fn esf2(&self, s: f64) -> f64 {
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

    fn reach(&self) -> f64 {
        self.width * self.order as f64 / 2.0
    }
}

/// Harmonic vibration along the normal over whole periods, `p = A sin(2πt)`: the arcsine LSF
/// `1/(π√(A² − s²))`, transfer `J₀(2πAf)`.
#[derive(Clone, Copy, Debug)]
#[allow(dead_code)]
pub struct Harmonic {
    /// Amplitude, pixels.
    pub amplitude: f64,
}

impl EdgeBlur for Harmonic {
    fn transfer(&self, f: f64) -> f64 {
        blurlab::numeric::bessel_j0(2.0 * std::f64::consts::PI * self.amplitude * f).abs()
    }

    /// `s²/4 + [(s²/2 + A²/4) asin(s/A) + (3s/4)√(A² − s²)]/π + A²/8` inside, `s²/2 + A²/4`
    /// beyond.
    fn esf2(&self, s: f64) -> f64 {
        let a = self.amplitude;
        if s <= -a {
            0.0
        } else if s >= a {
            s * s / 2.0 + a * a / 4.0
        } else {
            let root = (a * a - s * s).max(0.0).sqrt();
            s * s / 4.0
                + ((s * s / 2.0 + a * a / 4.0) * (s / a).asin() + 0.75 * s * root) / std::f64::consts::PI
                + a * a / 8.0
        }
    }

    fn reach(&self) -> f64 {
        self.amplitude
    }
}

/// Uniform acceleration from rest along the normal, `p = L t²` over `[0, 1]`: the LSF
/// `1/(2√(Ls))` on `[0, L]` (centred on the edge by a shift of L/2), transfer
/// `|∫₀¹ exp(−2πi f L t²) dt|`, a Fresnel integral.
#[derive(Clone, Copy, Debug)]
#[allow(dead_code)]
pub struct Accel {
    /// Distance covered, pixels.
    pub length: f64,
}

impl EdgeBlur for Accel {
    fn transfer(&self, f: f64) -> f64 {
        blurlab::numeric::fresnel_transfer(2.0 * (f.abs() * self.length).sqrt()).norm()
    }

    /// `(4/15) s^(5/2)/√L` on `[0, L]`, then `4L²/15 + (2L/3)(s − L) + (s − L)²/2`.
    fn esf2(&self, s: f64) -> f64 {
        let l = self.length;
        let s = s + l / 2.0;
        if s <= 0.0 {
            0.0
        } else if s <= l {
            4.0 / 15.0 * s.powf(2.5) / l.sqrt()
        } else {
            4.0 / 15.0 * l * l + 2.0 / 3.0 * l * (s - l) + (s - l).powi(2) / 2.0
        }
    }

    fn reach(&self) -> f64 {
        self.length / 2.0
    }
}

/// A defocus disc of radius `R`: its projection onto the normal is the semicircle
/// `(2/(πR²))√(R² − s²)`, transfer `2J₁(2πRf)/(2πRf)`.
#[derive(Clone, Copy, Debug)]
#[allow(dead_code)]
pub struct Disc {
    /// Radius, pixels.
    pub radius: f64,
}

impl EdgeBlur for Disc {
    fn transfer(&self, f: f64) -> f64 {
        blurlab::numeric::jinc(2.0 * std::f64::consts::PI * self.radius * f).abs()
    }

    /// With `u = s/R`: `R²[u²/4 + ((u²/2 + 1/8) asin u + (13u/24 + u³/12)√(1 − u²))/π + 1/16]`
    /// inside, `s²/2 + R²/8` beyond.
    fn esf2(&self, s: f64) -> f64 {
        let r = self.radius;
        let u = s / r;
        if u <= -1.0 {
            0.0
        } else if u >= 1.0 {
            s * s / 2.0 + r * r / 8.0
        } else {
            let root = (1.0 - u * u).max(0.0).sqrt();
            r * r
                * (u * u / 4.0
                    + ((u * u / 2.0 + 0.125) * u.asin() + (13.0 * u / 24.0 + u.powi(3) / 12.0) * root)
                        / std::f64::consts::PI
                    + 1.0 / 16.0)
        }
    }

    fn reach(&self) -> f64 {
        self.radius
    }
}

/// A `w × h` picture of a straight edge through the centre, `angle` degrees from the vertical,
/// dark (0) left and bright (1) right, blurred across by `blur`: each pixel the exact integral
/// over its square, `[G(s₀+a+b) − G(s₀+a) − G(s₀+b) + G(s₀)]/(ab)` with `G` the ESF's second
/// antiderivative and `s = a(x − x₀) + b(y − y₀)` the signed distance.
#[allow(dead_code)]
pub fn edge_picture(w: usize, h: usize, angle: f64, blur: impl EdgeBlur) -> ndarray::Array2<f64> {
    let (a, b) = (angle.to_radians().cos(), -angle.to_radians().sin());
    let (x0, y0) = (w as f64 / 2.0 + 0.137, h as f64 / 2.0);
    ndarray::Array2::from_shape_fn((h, w), |(j, i)| {
        let s0 = a * (i as f64 - x0) + b * (j as f64 - y0);
        let g = |s: f64| blur.esf2(s);
        (g(s0 + a + b) - g(s0 + a) - g(s0 + b) + g(s0)) / (a * b)
    })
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
