//! FFT convolution (realfft along rows, rustfft along columns), in f64 or f32. The source window
//! is padded to sizes `2^a 3^b` at least its own size ([`fft_size`]), so the circular
//! convolution's valid part is the linear convolution (no wrap-around). Plans are cached by the
//! planners (one per precision, process-wide); rows and columns run in parallel with rayon, each
//! transform in a fixed order, so results do not depend on the thread count.
//!
//! Error model (used by the planner): the derived bound of `spectrum::fft_convolution_bound`
//! (THEORY §7.2) from the source's and kernel's norms; `tests/convolve.rs` checks measured
//! errors against it, on a 4096² image in f32.

use super::engine::Engine;
use super::model::{nlogn, Costs, KernelFacts, Shape, EPS32, EPS64};
use super::problem::Problem;
use crate::error::Result;
use crate::spectrum::fft_convolution_bound;
use ndarray::Array2;
use num_complex::Complex;
use rayon::prelude::*;
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::{Fft as ComplexFft, FftPlanner};
use std::sync::{Arc, Mutex, OnceLock};

/// Arithmetic of the transforms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// f64 throughout.
    F64,
    /// f32 transforms (input and output converted at the edges).
    F32,
}

/// The FFT engine.
#[derive(Debug, Clone, Copy)]
pub struct Fft {
    /// Transform precision.
    pub precision: Precision,
}

/// Floating types the FFT runs in, with their process-wide plan caches.
pub trait Real: realfft::FftNum + Default {
    /// Plan caches for this type.
    fn planners() -> &'static Mutex<(RealFftPlanner<Self>, FftPlanner<Self>)>;
    /// Conversion from f64 (rounding to nearest).
    fn of(x: f64) -> Self;
    /// Conversion to f64 (exact).
    fn as_f64(self) -> f64;
}

macro_rules! real_impl {
    ($t:ty) => {
        impl Real for $t {
            fn planners() -> &'static Mutex<(RealFftPlanner<$t>, FftPlanner<$t>)> {
                static P: OnceLock<Mutex<(RealFftPlanner<$t>, FftPlanner<$t>)>> = OnceLock::new();
                P.get_or_init(|| Mutex::new((RealFftPlanner::new(), FftPlanner::new())))
            }
            fn of(x: f64) -> Self {
                x as $t
            }
            fn as_f64(self) -> f64 {
                self as f64
            }
        }
    };
}
real_impl!(f32);
real_impl!(f64);

/// A prepared circular convolver on an `n × m` grid (rows × columns) holding the kernel's
/// spectrum, reused across bands and blocks.
pub struct Convolver<T: Real> {
    n: usize,
    m: usize,
    r2c: Arc<dyn RealToComplex<T>>,
    c2r: Arc<dyn realfft::ComplexToReal<T>>,
    col_fwd: Arc<dyn ComplexFft<T>>,
    col_inv: Arc<dyn ComplexFft<T>>,
    /// Kernel spectrum, transposed: `[column k][row]`.
    kernel: Vec<Vec<Complex<T>>>,
}

impl<T: Real> Convolver<T> {
    /// Prepares `n × m` transforms and the spectrum of `kernel` (zero-padded, at the origin).
    pub fn new(kernel: &Array2<f64>, n: usize, m: usize) -> Convolver<T> {
        let (r2c, c2r, col_fwd, col_inv) = {
            let mut p = T::planners().lock().unwrap_or_else(|e| e.into_inner());
            let (r2c, c2r) = (p.0.plan_fft_forward(m), p.0.plan_fft_inverse(m));
            (r2c, c2r, p.1.plan_fft_forward(n), p.1.plan_fft_inverse(n))
        };
        let mut c = Convolver {
            n,
            m,
            r2c,
            c2r,
            col_fwd,
            col_inv,
            kernel: vec![],
        };
        c.kernel = c.forward(kernel.view());
        c
    }

    /// Spectrum of `x` zero-padded to `n × m`, transposed (`[column][row]`).
    fn forward(&self, x: ndarray::ArrayView2<f64>) -> Vec<Vec<Complex<T>>> {
        let half = self.m / 2 + 1;
        let rows: Vec<Vec<Complex<T>>> = (0..self.n)
            .into_par_iter()
            .map(|j| {
                let mut input = vec![T::default(); self.m];
                if j < x.nrows() {
                    for (i, v) in x.row(j).iter().enumerate() {
                        input[i] = T::of(*v);
                    }
                }
                let mut out = self.r2c.make_output_vec();
                if j < x.nrows() {
                    self.r2c.process(&mut input, &mut out).expect("sizes match the plan");
                }
                out
            })
            .collect();
        (0..half)
            .into_par_iter()
            .map(|k| {
                let mut col: Vec<Complex<T>> = rows.iter().map(|r| r[k]).collect();
                self.col_fwd.process(&mut col);
                col
            })
            .collect()
    }

    /// The circular convolution of `x` (zero-padded) with the kernel on the `n × m` grid.
    pub fn apply(&self, x: ndarray::ArrayView2<f64>) -> Array2<f64> {
        let half = self.m / 2 + 1;
        let mut spec = self.forward(x);
        spec.par_iter_mut().zip(&self.kernel).for_each(|(col, kcol)| {
            for (a, b) in col.iter_mut().zip(kcol) {
                *a = *a * *b;
            }
            self.col_inv.process(col);
        });
        let scale = 1.0 / (self.n * self.m) as f64;
        let mut out = Array2::<f64>::zeros((self.n, self.m));
        out.axis_iter_mut(ndarray::Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(j, mut row)| {
                let mut input: Vec<Complex<T>> = (0..half).map(|k| spec[k][j]).collect();
                // The inverse real transform needs exactly real DC (and Nyquist for even m).
                input[0].im = T::default();
                if self.m.is_multiple_of(2) {
                    input[half - 1].im = T::default();
                }
                let mut output = self.c2r.make_output_vec();
                self.c2r.process(&mut input, &mut output).expect("sizes match the plan");
                for (o, v) in row.iter_mut().zip(output) {
                    *o = v.as_f64() * scale;
                }
            });
        out
    }
}

/// Smallest `2^a 3^b ≥ min`: rustfft's radix-2/3 kernels are markedly faster than its radix-5/7
/// ones (measured on 1024² + 64: 1152 = 2⁷3² took 24 ms where 1125 = 3²5³ took 36 ms), and
/// consecutive such sizes are at most 4/3 apart.
pub fn fft_size(min: usize) -> usize {
    let min = min.max(1);
    let mut best = usize::MAX;
    let mut p2 = 1usize;
    while p2 < 2 * min {
        let mut n = p2;
        while n < min {
            n *= 3;
        }
        best = best.min(n);
        p2 *= 2;
    }
    best
}

/// Valid convolution of every band by one FFT of the whole padded window per band.
fn run_typed<T: Real>(p: &Problem) -> Vec<Array2<f64>> {
    let (kw, kh) = p.kernel.size();
    let (ph, pw) = p.padded[0].dim();
    let (n, m) = (fft_size(ph), fft_size(pw));
    let conv = Convolver::<T>::new(&p.kernel.weights, n, m);
    p.padded
        .iter()
        .map(|pad| {
            let full = conv.apply(pad.view());
            full.slice(ndarray::s![kh - 1..kh - 1 + p.out.h, kw - 1..kw - 1 + p.out.w])
                .to_owned()
        })
        .collect()
}

impl Fft {
    /// The f64 engine.
    pub const F64: Fft = Fft {
        precision: Precision::F64,
    };
    /// The f32 engine.
    pub const F32: Fft = Fft {
        precision: Precision::F32,
    };
}

/// An absolute error bound relative to the source's peak (0 for an all-zero source).
pub(crate) fn relative(bound: f64, p: &Shape) -> f64 {
    if p.source.peak > 0.0 {
        bound / p.source.peak
    } else {
        0.0
    }
}

impl Engine for Fft {
    fn name(&self) -> &'static str {
        match self.precision {
            Precision::F64 => "fft",
            Precision::F32 => "fft32",
        }
    }

    /// `c·(2B + 1)·N log₂ N` seconds (`B` forward and inverse transforms, one of the kernel) on
    /// the fast `n × m` size covering the padded source; error the derived FFT bound
    /// ([`fft_convolution_bound`], THEORY §7.2) in the transforms' precision, relative to the
    /// source's peak.
    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (pw, ph) = p.padded(k.size);
        let (n, m) = (fft_size(ph), fft_size(pw));
        let (c, u, rounded) = match self.precision {
            Precision::F64 => (costs.fft, EPS64, false),
            Precision::F32 => (costs.fft32, EPS32, true),
        };
        let time = c * (2.0 * p.bands as f64 + 1.0) * nlogn(n, m);
        Some((
            time,
            relative(fft_convolution_bound(n * m, u, p.source, k.l1, k.l2, rounded), p),
        ))
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        // What is held while a band is transformed: every band's window (the problem's), the
        // outputs made so far (all of them, at the end), and per transform cell the kernel's
        // spectrum, the band's row and column spectra with the transforms' scratch, and the full
        // f64 result: 6 T + 8 bytes, measured (11 bands of 3072×288 in f64 peaked at 137.8 MiB
        // against 141 MiB predicted with the caller's layers and the program's baseline).
        let (ph, pw) = p.padded.first().map_or((0, 0), |a| a.dim());
        let cells = (fft_size(ph) * fft_size(pw)) as f64;
        let t = match self.precision {
            Precision::F64 => 8.0,
            Precision::F32 => 4.0,
        };
        let windows = (p.padded.len() * ph * pw) as f64 * 8.0;
        let outputs = (p.padded.len() * p.out.w * p.out.h) as f64 * 8.0;
        crate::budget::check(
            "engine",
            format!(
                "{} ({} bands of {}×{} transforms)",
                self.name(),
                p.padded.len(),
                fft_size(pw),
                fft_size(ph)
            ),
            windows + cells * (6.0 * t + 8.0) + outputs,
        )?;
        Ok(match self.precision {
            Precision::F64 => run_typed::<f64>(p),
            Precision::F32 => run_typed::<f32>(p),
        })
    }
}
