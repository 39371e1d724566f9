//! The discrete-time Fourier transform of grid weights, evaluated exactly where it is asked
//! for: at any frequency (sections along any direction) or at an FFT grid frequency with
//! integer-reduced twiddles. The analytic side of the validation evaluates closed-form weights
//! this way, and `spectrum` takes its sections with it; no FFT is involved.

use crate::numeric::{cospi, sinpi};
use crate::psf::Psf;
use ndarray::Array2;
use num_complex::Complex64;

/// Signed frequency in cycles per grid cell of index `k` on an `n`-point axis, in `[−½, ½)`.
pub(crate) fn cell_frequency(k: usize, n: usize) -> f64 {
    let k = k as f64;
    let n = n as f64;
    if k >= n / 2.0 {
        (k - n) / n
    } else {
        k / n
    }
}

/// The exact DTFT of `psf` at `(u, v)` cycles per pixel (any frequency, not only the FFT grid):
/// used for 1D sections along arbitrary directions. The phasor is separable,
/// `e^{−2πi(f i + g j)} = e^{−2πi f i} · e^{−2πi g j}`, so each column's and each row's phasor is
/// evaluated once and a cell costs one complex multiply-add: a 1000² disc's section had spent
/// 80 % of its 27 s in a sine, a cosine and a range reduction per cell. Each term's phasor is then
/// off by at most [`phasor_error`] (the two factors' rounding and their product's), where the
/// per-cell evaluation had the same argument rounding and one rounding less.
pub fn dtft(psf: &Psf, u: f64, v: f64) -> Complex64 {
    let (f, g) = (u * psf.pitch(), v * psf.pitch());
    let w = psf.weights();
    let phasor = |freq: f64, k: usize| {
        let ph = 2.0 * freq * k as f64;
        Complex64::new(cospi(ph), -sinpi(ph))
    };
    let columns: Vec<Complex64> = (0..w.ncols()).map(|i| phasor(f, i)).collect();
    let mut sum = Complex64::new(0.0, 0.0);
    for (j, row) in w.outer_iter().enumerate() {
        let mut along = Complex64::new(0.0, 0.0);
        for (&x, e) in row.iter().zip(&columns) {
            along += e * x;
        }
        if along != Complex64::new(0.0, 0.0) {
            sum += along * phasor(g, j);
        }
    }
    sum
}

/// Largest error of one term's phasor in [`dtft`] at `(u, v)` over a `(rows, cols)` grid of pitch
/// `pitch`, relative to the term's weight: the phase `2 f k` is rounded with error at most
/// `ε·|2 f k|`, which moves the phasor by `π` times that; `cospi` and `sinpi` round once each (at
/// most `ε` in modulus for a unit phasor, `√2 ε` for the pair); their product rounds again
/// (`√2 ε`, the complex multiply's bound). So `π ε (|2f|(cols−1) + |2g|(rows−1)) + 5ε` bounds it.
pub fn phasor_error(u: f64, v: f64, pitch: f64, (rows, cols): (usize, usize)) -> f64 {
    let (f, g) = ((u * pitch).abs(), (v * pitch).abs());
    let spread = 2.0 * f * cols.saturating_sub(1) as f64 + 2.0 * g * rows.saturating_sub(1) as f64;
    f64::EPSILON * (std::f64::consts::PI * spread + 5.0)
}

/// DTFT `Σ w[j, i] e^{−j2π(kx·i/nx + ky·j/ny)}` at an FFT grid frequency, with twiddles reduced
/// exactly in integers (so the only rounding is in the sum: error ≤ `γ_n ‖w‖₁`, `n` the count).
pub fn dtft_on_grid(w: &Array2<f64>, kx: usize, nx: usize, ky: usize, ny: usize) -> Complex64 {
    let tw = |k: usize, i: usize, n: usize| {
        let r = ((k as u128 * i as u128) % n as u128) as f64 / n as f64;
        Complex64::new(cospi(2.0 * r), -sinpi(2.0 * r))
    };
    let ex: Vec<Complex64> = (0..w.ncols()).map(|i| tw(kx, i, nx)).collect();
    let mut sum = Complex64::new(0.0, 0.0);
    for (j, row) in w.outer_iter().enumerate() {
        let mut rs = Complex64::new(0.0, 0.0);
        for (x, e) in row.iter().zip(&ex) {
            if *x != 0.0 {
                rs += e * *x;
            }
        }
        sum += rs * tw(ky, j, ny);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The separable evaluation against the per-cell one (each cell's phase rounded and its phasor
    /// evaluated on its own), on a lopsided grid so that a swapped axis or a lost sign shows: the
    /// two differ by at most both evaluations' phasor errors and sums' rounding.
    #[test]
    fn the_separable_phasors_agree_with_the_per_cell_sum() {
        let (rows, cols) = (37, 91);
        let w = Array2::from_shape_fn((rows, cols), |(j, i)| {
            ((j * 7 + i * 13) % 17) as f64 * if i > 60 { 3.0 } else { 1.0 } / (rows * cols) as f64
        });
        let psf = Psf::new(w, [3.0, 5.0], 0.7, 0.0);
        let w = psf.weights();
        let mass: f64 = w.iter().sum();
        for (u, v) in [
            (0.0, 0.0),
            (0.31, 0.0),
            (0.0, -0.44),
            (0.17, 0.52),
            (-0.5, 0.29),
            (0.713, -0.05),
        ] {
            let (f, g) = (u * 0.7, v * 0.7);
            let direct: Complex64 = w
                .indexed_iter()
                .map(|((j, i), &x)| {
                    let ph = 2.0 * (f * i as f64 + g * j as f64);
                    Complex64::new(cospi(ph), -sinpi(ph)) * x
                })
                .sum();
            let got = dtft(&psf, u, v);
            let n = (rows * cols) as f64;
            let bound = (2.0 * phasor_error(u, v, 0.7, (rows, cols)) + 4.0 * n * f64::EPSILON) * mass;
            assert!(
                (got - direct).norm() <= bound,
                "({u}, {v}): {got} against {direct}, bound {bound:.2e}"
            );
            if u != 0.0 || v != 0.0 {
                assert!(
                    (got - direct).norm() < 1e-3 * direct.norm().max(1e-3),
                    "not the same sum"
                );
            }
        }
    }
}
