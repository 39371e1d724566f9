//! Stable numeric primitives (THEORY §2.3): `sinpi`, `sinc`, the Dirichlet kernel, the Fresnel
//! transfer function of uniform acceleration, Bessel-based transfer functions and compensated sums.
//!
//! Special functions come from `spec_math` (a port of Cephes, accurate to a few ulp for the
//! arguments used here; `tests/numeric.rs` checks it against tabulated values). What is written
//! by hand are the combinations whose naive form cancels or divides 0 by 0: small-argument series
//! and argument reduction.

use num_complex::Complex64;
use std::f64::consts::PI;

/// `sin(πx)`, exact (±0) at every integer: the argument is reduced modulo 2 before π multiplies it.
/// Error: within 1 ulp of `sin(π·x)` for the reduced argument.
pub fn sinpi(x: f64) -> f64 {
    spec_math::cephes64::sinpi(x)
}

/// `cos(πx)`, exact (±0) at every half-integer.
pub fn cospi(x: f64) -> f64 {
    spec_math::cephes64::cospi(x)
}

/// Normalised sinc, `sin(πx)/(πx)`, with `sinc(0) = 1` and exact zeros at non-zero integers.
/// Near 0 a Taylor series avoids 0/0; relative error below 2e-16 everywhere.
pub fn sinc(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 1e-4 {
        let p2 = (PI * x) * (PI * x);
        1.0 - p2 / 6.0 * (1.0 - p2 / 20.0)
    } else {
        sinpi(x) / (PI * x)
    }
}

/// Dirichlet kernel `D_K(x) = sin(πKx) / (K sin(πx))`, the transfer function of `K` equally
/// spaced unit impulses (multiple exposure, THEORY §2.3). At integers `x = m` it is the limit
/// `(−1)^{(K−1)m}`. Evaluated as `(−1)^{(K−1)m} sinc(K r) / sinc(r)` with `x = m + r`,
/// `|r| ≤ 1/2`, which never divides by anything smaller than `2/π`.
pub fn dirichlet(k: u32, x: f64) -> f64 {
    let m = x.round();
    let r = x - m;
    let odd = ((k as f64 - 1.0) * m).rem_euclid(2.0) == 1.0;
    let sign = if odd { -1.0 } else { 1.0 };
    sign * sinc(k as f64 * r) / sinc(r)
}

/// Fresnel integrals `(S(x), C(x))` with `C(x) = ∫₀ˣ cos(πt²/2) dt` (Cephes `fresnl`).
pub fn fresnel(x: f64) -> (f64, f64) {
    spec_math::cephes64::fresnl(x)
}

/// `∫₀¹ exp(−j π z² s² / 2) ds = (C(z) − j S(z)) / z` for `z ≥ 0`: the transfer function of
/// uniform acceleration from rest (THEORY §2.3) with `z = 2√(uL)`. A series is used for `z < 0.25`
/// (the quotient form loses digits there); relative error below 1e-15.
pub fn fresnel_transfer(z: f64) -> Complex64 {
    let z = z.abs();
    if z < 0.25 {
        // Σ_n (−jπz²/2)^n / (n! (2n+1)); terms fall by ≥ 10x each, 12 terms reach 1e-17.
        let w = Complex64::new(0.0, -PI * z * z / 2.0);
        let mut term = Complex64::new(1.0, 0.0);
        let mut sum = Complex64::new(1.0, 0.0);
        for n in 1..12 {
            term = term * w / n as f64;
            sum += term / (2 * n + 1) as f64;
        }
        sum
    } else {
        let (s, c) = fresnel(z);
        Complex64::new(c / z, -s / z)
    }
}

/// Bessel function of the first kind, order 0 (Cephes `j0`).
pub fn bessel_j0(x: f64) -> f64 {
    spec_math::cephes64::j0(x)
}

/// Bessel function of the first kind, order 1 (Cephes `j1`).
pub fn bessel_j1(x: f64) -> f64 {
    spec_math::cephes64::j1(x)
}

/// Bessel function of the second kind, order 1 (Cephes `y1`); used to derive envelope constants.
pub fn bessel_y1(x: f64) -> f64 {
    spec_math::cephes64::y1(x)
}

/// `2 J1(x) / x`, the "jinc" shape of a uniform disc's transfer function, with value 1 at 0.
/// A series is used for `|x| < 1e-3`.
pub fn jinc(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 1e-3 {
        let x2 = x * x;
        1.0 - x2 / 8.0 * (1.0 - x2 / 24.0)
    } else {
        2.0 * bessel_j1(ax) / ax
    }
}

/// Sine integral `Si(x) = ∫₀ˣ sin t / t dt` (Cephes `sici`).
pub(crate) fn sine_integral(x: f64) -> f64 {
    spec_math::cephes64::sici(x).0
}

/// Neumaier's compensated summation: the error is bounded by `2ε Σ|xᵢ|` independent of the
/// count, so PSFs with millions of tiny weights still normalise to 1e-15.
#[derive(Debug, Default, Clone, Copy)]
pub struct CompensatedSum {
    sum: f64,
    compensation: f64,
}

impl CompensatedSum {
    /// Adds one term.
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.compensation += (self.sum - t) + x;
        } else {
            self.compensation += (x - t) + self.sum;
        }
        self.sum = t;
    }

    /// The compensated total.
    pub fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// TwoSum (Knuth): `a + b = s + e` exactly, `s` the rounded sum; the running-sum engines carry
/// `e` apart so long chains of additions do not drift.
pub fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// Compensated sum of an iterator of f64.
pub fn compensated_sum<I: IntoIterator<Item = f64>>(values: I) -> f64 {
    let mut s = CompensatedSum::default();
    for v in values {
        s.add(v);
    }
    s.value()
}

/// Finds `t` in `[a, b]` with `f(t) = target` for `f` monotone on `[a, b]` with `target` between
/// `f(a)` and `f(b)`, by bisection to the last representable `t` (at most ~1100 halvings, usually
/// about 60). Returns the bracket's midpoint; the error in `t` is below one ulp of `b − a`.
pub fn monotone_root<F: Fn(f64) -> f64>(f: F, mut a: f64, mut b: f64, target: f64) -> f64 {
    let increasing = f(b) >= f(a);
    for _ in 0..2000 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let below = f(m) < target;
        if below == increasing {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// A deterministic white-noise image in `[0, 1)` (xorshift64, seeded): test and benchmark data
/// that is the same on every machine.
pub fn uniform_noise(width: usize, height: usize, seed: u64) -> ndarray::Array2<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    ndarray::Array2::from_shape_fn((height, width), |_| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    })
}

/// The keyframe segment holding `t` among `n` strictly increasing times `time(0) < … <
/// time(n − 1)`: `Some(i)` with `time(i) ≤ t < time(i + 1)`, or `None` when `t` is at or outside
/// the first or last key (where keyframed paths hold still). Shared by the image-plane and the
/// 3-D keyframed motions, so both hold and interpolate alike.
pub(crate) fn keyframe_segment(n: usize, time: impl Fn(usize) -> f64, t: f64) -> Option<usize> {
    if n < 2 || t <= time(0) || t >= time(n - 1) {
        return None;
    }
    // Invariant: time(lo) ≤ t < time(hi).
    let (mut lo, mut hi) = (0, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if time(mid) <= t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// `a + s (b − a)`, component-wise.
pub(crate) fn lerp<const N: usize>(a: [f64; N], b: [f64; N], s: f64) -> [f64; N] {
    std::array::from_fn(|k| a[k] + s * (b[k] - a[k]))
}

/// The share of the unit disc whose first coordinate is below `z`:
/// `½ + (z√(1 − z²) + asin z)/π` (a chord's segment; 0 below −1, 1 above 1). The part of a
/// defocus disc beyond an edge, and of a lens's cone that a slit passes, are this share.
pub fn disc_share_below(z: f64) -> f64 {
    let z = z.clamp(-1.0, 1.0);
    0.5 + (z * (1.0 - z * z).sqrt() + z.asin()) / std::f64::consts::PI
}

/// The inverse of a small square matrix by Gauss–Jordan elimination with partial pivoting
/// (`None` if singular to working precision): the crate's one for the few normal equations it
/// solves (3 to 6 unknowns), where no linear-algebra crate without a system LAPACK does less.
pub(crate) fn invert(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut a = a.to_vec();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for c in 0..n {
        let pivot = (c..n).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[pivot][c].abs() <= 1e-13 * scale || scale == 0.0 {
            return None;
        }
        a.swap(c, pivot);
        inv.swap(c, pivot);
        let d = a[c][c];
        for k in 0..n {
            a[c][k] /= d;
            inv[c][k] /= d;
        }
        for r in 0..n {
            if r != c {
                let m = a[r][c];
                for k in 0..n {
                    a[r][k] -= m * a[c][k];
                    inv[r][k] -= m * inv[c][k];
                }
            }
        }
    }
    Some(inv)
}
