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
/// used for 1D sections along arbitrary directions.
pub fn dtft(psf: &Psf, u: f64, v: f64) -> Complex64 {
    let (f, g) = (u * psf.pitch(), v * psf.pitch());
    let mut sum = Complex64::new(0.0, 0.0);
    for ((j, i), &w) in psf.weights().indexed_iter() {
        if w != 0.0 {
            let ph = 2.0 * (f * i as f64 + g * j as f64);
            sum += Complex64::new(cospi(ph), -sinpi(ph)) * w;
        }
    }
    sum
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
