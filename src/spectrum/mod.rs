//! Numeric transfer functions: the zero-padded real FFT of a [`Psf`] (THEORY §3.1). Padding past the
//! PSF's support means the DFT samples the PSF's DTFT exactly (no wrap-around), so the only error
//! is the FFT's rounding, bounded by [`Spectrum::rounding_bound`].

mod mtf;

pub use mtf::{mtf_section, MtfRow, MAX_SECTION_WORK};

use crate::psf::Psf;
use crate::transfer::dtft::{cell_frequency, dtft};
use num_complex::Complex64;
use realfft::RealFftPlanner;
use rustfft::FftPlanner;

/// Smallest `n ≥ min` whose prime factors are 2, 3, 5 and 7 (fast sizes for rustfft).
pub(crate) fn fast_size(min: usize) -> usize {
    let mut n = min.max(1);
    loop {
        let mut m = n;
        for p in [2, 3, 5, 7] {
            while m.is_multiple_of(p) {
                m /= p;
            }
        }
        if m == 1 {
            return n;
        }
        n += 1;
    }
}

/// The DFT of a zero-padded PSF: `nx × ny` grid, stored as the `nx/2 + 1` non-negative `kx`
/// columns (the rest follow by conjugate symmetry).
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// `[ky][kx]` for `kx ≤ nx/2`.
    data: ndarray::Array2<Complex64>,
    nx: usize,
    ny: usize,
    pitch: f64,
    l2: f64,
}

impl Spectrum {
    /// FFT of `psf` padded to fast sizes of at least `pad ×` its extent (and at least 16).
    pub fn of(psf: &Psf, pad: usize) -> Spectrum {
        let (w, h) = psf.size();
        let nx = fast_size((w * pad.max(1)).max(16));
        let ny = fast_size((h * pad.max(1)).max(16));
        Self::with_size(psf, nx, ny)
    }

    /// FFT of `psf` zero-padded to exactly `nx × ny` (each at least the PSF's size).
    pub(crate) fn with_size(psf: &Psf, nx: usize, ny: usize) -> Spectrum {
        Self::of_array(psf.weights().view(), nx, ny, psf.pitch())
    }

    /// FFT of any real array zero-padded to `nx × ny` (each at least the array's size), with
    /// `pitch` pixels per cell.
    pub fn of_array(weights: ndarray::ArrayView2<f64>, nx: usize, ny: usize, pitch: f64) -> Spectrum {
        let (h, w) = weights.dim();
        assert!(nx >= w && ny >= h, "padding smaller than the array");
        let half = nx / 2 + 1;
        let mut rows = ndarray::Array2::<Complex64>::zeros((ny, half));
        let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(nx);
        let mut input = r2c.make_input_vec();
        let mut output = r2c.make_output_vec();
        for (j, row) in weights.outer_iter().enumerate() {
            input.iter_mut().for_each(|x| *x = 0.0);
            for (i, &x) in row.iter().enumerate() {
                input[i] = x;
            }
            r2c.process(&mut input, &mut output)
                .expect("buffer sizes match the plan");
            for (k, v) in output.iter().enumerate() {
                rows[[j, k]] = *v;
            }
        }
        let col_fft = FftPlanner::<f64>::new().plan_fft_forward(ny);
        let mut col = vec![Complex64::new(0.0, 0.0); ny];
        for k in 0..half {
            for j in 0..ny {
                col[j] = rows[[j, k]];
            }
            col_fft.process(&mut col);
            for j in 0..ny {
                rows[[j, k]] = col[j];
            }
        }
        let l2 = weights.iter().map(|x| x * x).sum::<f64>().sqrt();
        Spectrum {
            data: rows,
            nx,
            ny,
            pitch,
            l2,
        }
    }

    /// Grid size `(nx, ny)`.
    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// The value at integer frequency `(kx, ky)`, any `kx < nx`, `ky < ny`.
    pub fn at(&self, kx: usize, ky: usize) -> Complex64 {
        if kx <= self.nx / 2 {
            self.data[[ky, kx]]
        } else {
            self.data[[(self.ny - ky) % self.ny, self.nx - kx]].conj()
        }
    }

    /// `(u, v)` in cycles per pixel of index `(kx, ky)`.
    pub fn frequency(&self, kx: usize, ky: usize) -> (f64, f64) {
        (
            cell_frequency(kx, self.nx) / self.pitch,
            cell_frequency(ky, self.ny) / self.pitch,
        )
    }

    /// A priori bound on any entry's rounding error (THEORY §7.1): `c_N √N ‖w‖₂` with
    /// [`fft_constant`]'s `c_N` for this `N = nx·ny` transform (an entry is at most the error's
    /// 2-norm).
    pub fn rounding_bound(&self) -> f64 {
        let n = (self.nx * self.ny) as f64;
        fft_constant(self.nx * self.ny, f64::EPSILON / 2.0) * n.sqrt() * self.l2
    }

    /// `|X|` on the whole `ny × nx` grid (rows are `ky`).
    pub fn magnitude(&self) -> ndarray::Array2<f64> {
        ndarray::Array2::from_shape_fn((self.ny, self.nx), |(ky, kx)| self.at(kx, ky).norm())
    }

    /// MTF `|P|` and phase `arg P` at `(kx, ky)`.
    pub fn mtf_ptf(&self, kx: usize, ky: usize) -> (f64, f64) {
        let p = self.at(kx, ky);
        (p.norm(), p.arg())
    }
}

/// A 1D section through the origin along `angle_deg`: `n` points from 0 to `rho_max` cycles per
/// pixel, as `(ρ, P(ρ cos θ, ρ sin θ))` from the exact DTFT.
pub fn section(psf: &Psf, angle_deg: f64, rho_max: f64, n: usize) -> Vec<(f64, Complex64)> {
    let (c, s) = (
        crate::numeric::cospi(angle_deg / 180.0),
        crate::numeric::sinpi(angle_deg / 180.0),
    );
    (0..n)
        .map(|i| {
            let rho = rho_max * i as f64 / (n.max(2) - 1) as f64;
            (rho, dtft(psf, rho * c, rho * s))
        })
        .collect()
}

/// The one FFT error model (THEORY §7.1; Higham, *Accuracy and Stability of Numerical
/// Algorithms*, 2nd ed., Thm 24.2, applied to the row and column passes): a computed `N`-point
/// transform `ŷ` of `x` in arithmetic of unit roundoff `u` satisfies `‖ŷ − y‖₂ ≤ c_N ‖y‖₂` with
/// `c_N = L η / (1 − L η)`, `L = ⌈log₂ N⌉`, `η = μ + γ₄(√2 + μ)` and twiddle error `μ ≤ 2u`
/// (rustfft computes its twiddles directly). Used by [`Spectrum::rounding_bound`] and, through
/// [`fft_convolution_bound`], by the convolution planner.
pub fn fft_constant(cells: usize, u: f64) -> f64 {
    let mu = 2.0 * u;
    let gamma4 = 4.0 * u / (1.0 - 4.0 * u);
    let eta = mu + gamma4 * (2f64.sqrt() + mu);
    let lg = (cells.max(2) as f64).log2().ceil();
    lg * eta / (1.0 - lg * eta)
}

/// The norms of a convolution's source (per band, the largest over the bands) the FFT error
/// bound needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Norms {
    /// `max |x|`.
    pub peak: f64,
    /// `Σ |x|`.
    pub l1: f64,
    /// `(Σ x²)^½`.
    pub l2: f64,
}

/// A bound on `max |ŷ − y|` of a circular convolution `y = F⁻¹(F x ⊙ F k)` of `N` cells computed
/// by FFT in arithmetic of unit roundoff `u` (THEORY §7.2). With `c = c_N` of [`fft_constant`]
/// and `p = ‖x‖₂‖k‖₂`: the transforms' and the product's errors reach each output through a sum
/// over the frequencies bounded by Cauchy–Schwarz, `((1 + c)²(1 + √2 γ₂) − 1) p`; the inverse
/// transform's own rounding, read through its 2-norm, `c (1 + √2 γ₂)(1 + c) min(‖k‖₁ + c√N ‖k‖₂,
/// (‖x‖₁ + c√N ‖x‖₂) ‖k‖₂ / ‖x‖₂) ‖x‖₂`; the final scaling by a rounded `1/N`, `γ₂` of the
/// output's size.
/// `rounded_input`: the source and kernel were rounded to this arithmetic first (f32 transforms
/// of f64 data): `2u + u²` of `‖k‖₁ max|x|`, and norms of the rounded data up to `1 + u` larger.
pub fn fft_convolution_bound(cells: usize, u: f64, x: Norms, k_l1: f64, k_l2: f64, rounded_input: bool) -> f64 {
    let grow = if rounded_input { 1.0 + u } else { 1.0 };
    let (x, k_l1, k_l2) = (
        Norms {
            peak: x.peak * grow,
            l1: x.l1 * grow,
            l2: x.l2 * grow,
        },
        k_l1 * grow,
        k_l2 * grow,
    );
    let c = fft_constant(cells, u);
    let root = (cells as f64).sqrt();
    let product = 2f64.sqrt() * 2.0 * u / (1.0 - 2.0 * u);
    let through_sums = ((1.0 + c).powi(2) * (1.0 + product) - 1.0) * x.l2 * k_l2;
    let spectrum_peak = (k_l1 + c * root * k_l2) * x.l2;
    let source_peak = (x.l1 + c * root * x.l2) * k_l2;
    let inverse = c * (1.0 + product) * (1.0 + c) * spectrum_peak.min(source_peak);
    // The scaling multiplies by a rounded `1/N` (in f64, whatever the transforms' arithmetic).
    let output = k_l1 * x.peak + through_sums + inverse;
    let scaling = 2.0 * u / (1.0 - 2.0 * u) * output;
    let input = if rounded_input {
        (2.0 * u + u * u) * k_l1 * x.peak / grow.powi(2)
    } else {
        0.0
    };
    through_sums + inverse + scaling + input
}
