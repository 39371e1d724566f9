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
pub use super::fft_costs::{full_frame, FFT, FFT32, FFT32_LARGE, FFT_LARGE};
pub use super::model::Precision;
use super::model::{
    convolution_units, nlogn, spectrum_units, Calibration, Constant, Costs, KernelFacts, Shape, EPS32, EPS64,
};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::Result;
use crate::spectrum::fft_convolution_bound;
use ndarray::Array2;
use num_complex::Complex;
use rayon::prelude::*;
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::{Fft as ComplexFft, FftPlanner};
use std::sync::{Arc, Mutex, OnceLock};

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

/// Columns a task transforms at once: a block of `COLS × n` spectrum cells stays in L2 through
/// its forward transform, the kernel product and the inverse transform (16 columns of 1152 in
/// f64 are 288 KiB).
const COLS: usize = 16;

/// Rows a task transforms forward at once before scattering them into column-major order: their
/// half spectra stay in L2 while they are scattered, and each column receives `ROWS` consecutive
/// cells (four cache lines in f64) per visit.
const ROWS: usize = 16;

/// An array under construction that parallel tasks write without locks: the column-major
/// spectrum (each row task writes only its own rows' cells, see [`Convolver::rows_forward`]), or
/// an output image (each tile task only its own tile's cells). Every user states why its tasks'
/// cells are disjoint.
#[derive(Clone, Copy)]
pub(super) struct Cells<T>(pub(super) *mut T);

// SAFETY: the tasks write pairwise disjoint cells of one allocation that outlives them, and
// nothing reads it until all have finished (each user's contract).
unsafe impl<T> Send for Cells<T> {}
// SAFETY: as above.
unsafe impl<T> Sync for Cells<T> {}

impl<T> Cells<T> {
    /// Cells `start .. start + len` as a slice to fill (a method, so that closures capture the
    /// whole `Cells`, which is `Sync`): one address computation a row, so the copy is a tight
    /// loop (writing cell by cell through a pointer reloaded the target and its index for every
    /// cell, 14 % of an overlap-save run's profile).
    ///
    /// # Safety
    /// The cells are inside the allocation and no other task writes or reads them while the
    /// slice lives.
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn row(&self, start: usize, len: usize) -> &mut [std::mem::MaybeUninit<T>] {
        // SAFETY: the caller's contract; `MaybeUninit<T>` has `T`'s layout.
        unsafe { std::slice::from_raw_parts_mut(self.0.add(start).cast(), len) }
    }
}

/// A prepared circular convolver on an `n × m` grid (rows × columns) holding the kernel's
/// spectrum, reused across bands and blocks.
///
/// Layout (why it is fast): the row transforms run `ROWS` rows at a time into a task-local
/// buffer, which is scattered straight into the column-major spectrum while it is in cache, so
/// no row-major spectrum is ever written to memory, read back and transposed (that round trip
/// and its two zeroed buffers were two thirds of a 1152² transform's time). Each column
/// transform then runs on contiguous memory, with forward transform, kernel product and inverse
/// transform while a block of columns is in cache. Only rows that hold data are transformed
/// forward, and only the rows and columns the caller keeps are transformed back and written.
/// Every transform reuses its task's scratch (no allocation per transform).
pub(crate) struct Convolver<T: Real> {
    n: usize,
    m: usize,
    r2c: Arc<dyn RealToComplex<T>>,
    c2r: Arc<dyn realfft::ComplexToReal<T>>,
    col_fwd: Arc<dyn ComplexFft<T>>,
    col_inv: Arc<dyn ComplexFft<T>>,
    /// Kernel spectrum, column-major: cell `(row j, column k)` at `k·n + j`.
    kernel: Vec<Complex<T>>,
}

impl<T: Real> Convolver<T> {
    /// Prepares `n × m` transforms and the spectrum of `kernel` (zero-padded, at the origin).
    pub fn new(kernel: &Array2<f64>, n: usize, m: usize) -> Convolver<T> {
        let mut c = Convolver::plans(n, m);
        c.kernel = c.transform(kernel.view());
        c
    }

    /// The `n × m` transforms' plans (from the process-wide caches), with no kernel yet.
    fn plans(n: usize, m: usize) -> Convolver<T> {
        let mut p = T::planners().lock().unwrap_or_else(|e| e.into_inner());
        let (r2c, c2r) = (p.0.plan_fft_forward(m), p.0.plan_fft_inverse(m));
        Convolver {
            n,
            m,
            r2c,
            c2r,
            col_fwd: p.1.plan_fft_forward(n),
            col_inv: p.1.plan_fft_inverse(n),
            kernel: vec![],
        }
    }

    /// The 2-D real transform of `x` zero-padded to `n × m`: the half spectrum, column-major
    /// (cell `(row j, column k)` at `k·n + j`, `k ≤ m/2`).
    fn transform(&self, x: ndarray::ArrayView2<f64>) -> Vec<Complex<T>> {
        let mut cols = self.rows_forward(x);
        cols.par_chunks_mut(self.n * COLS).for_each_init(
            || vec![Complex::<T>::default(); self.column_scratch()],
            |scratch, block| self.col_fwd.process_with_scratch(block, scratch),
        );
        cols
    }

    fn half(&self) -> usize {
        self.m / 2 + 1
    }

    /// Real transforms of `x`'s rows (zero-padded to `m`; rows past `x`'s end are zero), in
    /// column-major order: `(m/2 + 1) × n`, cell `(row j, column k)` at `k·n + j`.
    fn rows_forward(&self, x: ndarray::ArrayView2<f64>) -> Vec<Complex<T>> {
        let (n, half) = (self.n, self.half());
        let mut cols: Vec<Complex<T>> = Vec::with_capacity(half * n);
        let cells = Cells(cols.as_mut_ptr());
        (0..n.div_ceil(ROWS)).into_par_iter().for_each_init(
            || {
                let local = vec![Complex::<T>::default(); ROWS * half];
                (vec![T::default(); self.m], self.r2c.make_scratch_vec(), local)
            },
            |(input, scratch, local), g| {
                let j0 = g * ROWS;
                let count = ROWS.min(n - j0);
                self.forward_group(x, j0, count, input, scratch, local);
                for k in 0..half {
                    // SAFETY: `k·n + j0 + count ≤ half·n`, the capacity; the groups partition
                    // the rows `0..n`, so no other task writes these cells.
                    let dst = unsafe { cells.row(k * n + j0, count) };
                    for (d, v) in dst.iter_mut().zip(local.iter().skip(k).step_by(half)) {
                        d.write(*v);
                    }
                }
            },
        );
        // SAFETY: every cell `k·n + j` (`k < half`, `j < n`) was written above, by the one group
        // holding row `j`, and the parallel loop has returned.
        unsafe { cols.set_len(half * n) };
        cols
    }

    /// Real transforms of `x`'s rows `j0 .. j0 + count` (zero past `x`'s end) into `local`,
    /// row-major, `half` cells a row.
    fn forward_group(
        &self,
        x: ndarray::ArrayView2<f64>,
        j0: usize,
        count: usize,
        input: &mut [T],
        scratch: &mut [Complex<T>],
        local: &mut [Complex<T>],
    ) {
        let data = count.min(x.nrows().min(self.n).saturating_sub(j0));
        for (i, out) in local.chunks_mut(self.half()).take(count).enumerate() {
            if i < data {
                fill_row(input, x.row(j0 + i));
                self.r2c
                    .process_with_scratch(input, out, scratch)
                    .expect("sizes match the plan");
            } else {
                out.fill(Complex::<T>::default());
            }
        }
    }

    /// Forward column transform, kernel product and inverse column transform of a block of
    /// whole columns (`block.len() / n` of them) starting at column `k0`.
    fn columns_product(&self, block: &mut [Complex<T>], k0: usize, scratch: &mut [Complex<T>]) {
        let n = self.n;
        self.col_fwd.process_with_scratch(block, scratch);
        let kernel = &self.kernel[k0 * n..k0 * n + block.len()];
        for (a, k) in block.iter_mut().zip(kernel) {
            *a = *a * *k;
        }
        self.col_inv.process_with_scratch(block, scratch);
    }

    /// One inverse real row transform of the half spectrum `input` (destroyed) into `output`.
    fn inverse_row(&self, input: &mut [Complex<T>], output: &mut [T], scratch: &mut [Complex<T>]) {
        // The inverse real transform needs exactly real DC (and Nyquist for even m).
        input[0].im = T::default();
        if self.m.is_multiple_of(2) {
            input[self.half() - 1].im = T::default();
        }
        self.c2r
            .process_with_scratch(input, output, scratch)
            .expect("sizes match the plan");
    }

    /// The factor that scales an inverse transform's output to the convolution.
    pub fn scale(&self) -> f64 {
        1.0 / (self.n * self.m) as f64
    }

    /// Buffers for [`Convolver::tile`] on this grid, one per thread.
    pub fn workspace(&self) -> Workspace<T> {
        let half = self.half();
        Workspace {
            spec: vec![Complex::<T>::default(); half * self.n],
            local: vec![Complex::<T>::default(); ROWS * half],
            row: vec![T::default(); self.m],
            forward: self.r2c.make_scratch_vec(),
            inverse: self.c2r.make_scratch_vec(),
            columns: vec![Complex::<T>::default(); self.column_scratch()],
        }
    }

    /// [`Convolver::apply_window`] on the calling thread, in `ws`'s buffers (no allocation):
    /// for tiles that many threads convolve at once. `emit(i, values)` receives kept row `i`
    /// (`rows.start + i` of the grid), columns `cols`, unscaled (multiply by
    /// [`Convolver::scale`]).
    pub fn tile(
        &self,
        x: ndarray::ArrayView2<f64>,
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
        ws: &mut Workspace<T>,
        mut emit: impl FnMut(usize, &[T]),
    ) {
        let (n, half) = (self.n, self.half());
        assert!(rows.end <= n && cols.end <= self.m, "window inside the grid");
        let Workspace {
            spec,
            local,
            row,
            forward,
            inverse,
            columns,
        } = ws;
        for j0 in (0..n).step_by(ROWS) {
            let count = ROWS.min(n - j0);
            self.forward_group(x, j0, count, row, forward, local);
            for k in 0..half {
                spec[k * n + j0..k * n + j0 + count]
                    .iter_mut()
                    .zip(local.iter().skip(k).step_by(half))
                    .for_each(|(d, v)| *d = *v);
            }
        }
        for (b, block) in spec.chunks_mut(n * COLS).enumerate() {
            self.columns_product(block, b * COLS, columns);
        }
        // The kept rows, `ROWS` at a time, gathered back into row-major order (each column
        // gives `ROWS` consecutive cells) and transformed.
        for j0 in rows.clone().step_by(ROWS) {
            let count = ROWS.min(rows.end - j0);
            for k in 0..half {
                let column = &spec[k * n + j0..k * n + j0 + count];
                for (i, v) in column.iter().enumerate() {
                    local[i * half + k] = *v;
                }
            }
            for (i, input) in local.chunks_mut(half).take(count).enumerate() {
                self.inverse_row(input, row, inverse);
                emit(j0 - rows.start + i, &row[cols.clone()]);
            }
        }
    }

    /// Scratch length that serves every column transform.
    fn column_scratch(&self) -> usize {
        self.col_fwd
            .get_inplace_scratch_len()
            .max(self.col_inv.get_inplace_scratch_len())
    }

    /// Rows `rows` and columns `cols` of the circular convolution of `x` (zero-padded) with the
    /// kernel on the `n × m` grid.
    pub(crate) fn apply_window(
        &self,
        x: ndarray::ArrayView2<f64>,
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
    ) -> Array2<f64> {
        let (n, half) = (self.n, self.half());
        assert!(rows.end <= n && cols.end <= self.m, "window inside the grid");
        let width = cols.len();
        if width == 0 || rows.is_empty() {
            return Array2::zeros((rows.len(), width));
        }
        let mut spec = self.rows_forward(x);
        // Forward column transform, kernel product and inverse column transform per block,
        // while the block is in cache; then the block's kept rows are scattered into row-major
        // order (`COLS` consecutive cells of each row), so the inverse row transforms read
        // contiguous rows instead of gathering across every column from memory.
        let kept = rows.len();
        let mut back: Vec<Complex<T>> = Vec::with_capacity(kept * half);
        let cells = Cells(back.as_mut_ptr());
        spec.par_chunks_mut(n * COLS).enumerate().for_each_init(
            || vec![Complex::<T>::default(); self.column_scratch()],
            |scratch, (b, block)| {
                self.columns_product(block, b * COLS, scratch);
                let (k0, count) = (b * COLS, block.len() / n);
                for (i, j) in rows.clone().enumerate() {
                    // SAFETY: `i·half + k0 + count ≤ kept·half`, the capacity; the blocks
                    // partition the columns `0..half`, so no other task writes these cells.
                    let dst = unsafe { cells.row(i * half + k0, count) };
                    for (d, v) in dst.iter_mut().zip(block.iter().skip(j).step_by(n)) {
                        d.write(*v);
                    }
                }
            },
        );
        // SAFETY: every cell `i·half + k` (`i < kept`, `k < half`) was written above, by the one
        // block holding column `k`, and the parallel loop has returned.
        unsafe { back.set_len(kept * half) };
        drop(spec);
        let scale = self.scale();
        let mut flat: Vec<f64> = Vec::with_capacity(kept * width);
        // Inverse row transforms of the kept rows only, `ROWS` rows per task, each straight
        // into its output row (no zeroed output to overwrite).
        flat.spare_capacity_mut()[..kept * width]
            .par_chunks_mut(width * ROWS)
            .zip(back.par_chunks_mut(half * ROWS))
            .for_each_init(
                || (self.c2r.make_output_vec(), self.c2r.make_scratch_vec()),
                |(output, scratch), (chunk, spectra)| {
                    for (input, dst) in spectra.chunks_mut(half).zip(chunk.chunks_mut(width)) {
                        self.inverse_row(input, output, scratch);
                        for (o, v) in dst.iter_mut().zip(&output[cols.clone()]) {
                            o.write(v.as_f64() * scale);
                        }
                    }
                },
            );
        // SAFETY: the chunks partition the `kept·width` cells and every one was written.
        unsafe { flat.set_len(kept * width) };
        Array2::from_shape_vec((kept, width), flat).expect("the shape matches the cells")
    }
}

/// One thread's buffers for [`Convolver::tile`]: the column-major half spectrum, a group of
/// rows, one real row and the transforms' scratch (about `8·n·m` bytes in f64: a 324² tile's
/// 0.84 MB stays in a core's L2 through all three passes).
pub(crate) struct Workspace<T> {
    spec: Vec<Complex<T>>,
    local: Vec<Complex<T>>,
    row: Vec<T>,
    forward: Vec<Complex<T>>,
    inverse: Vec<Complex<T>>,
    columns: Vec<Complex<T>>,
}

/// Seconds (median of `reps`, after one warm-up) of the engines' forward 2-D real transform of
/// an `n × m` f64 array in precision `T`, on the calling thread pool: for comparing the raw
/// transform with other libraries (`analysis/peers` against FFTW).
pub fn time_forward_transform<T: Real>(x: &Array2<f64>, reps: usize) -> f64 {
    let (n, m) = x.dim();
    let c = Convolver::<T>::plans(n, m);
    let _ = c.transform(x.view());
    let mut t: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let s = std::time::Instant::now();
            std::hint::black_box(c.transform(x.view()));
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// `dst` ← `row` converted, zero past its end. The contiguous case is a plain slice loop (it
/// vectorises, where ndarray's general iterator does not).
fn fill_row<T: Real>(dst: &mut [T], row: ndarray::ArrayView1<f64>) {
    let len = row.len().min(dst.len());
    match row.as_slice() {
        Some(src) => {
            for (d, v) in dst[..len].iter_mut().zip(&src[..len]) {
                *d = T::of(*v);
            }
        }
        None => {
            for (d, v) in dst[..len].iter_mut().zip(row.iter()) {
                *d = T::of(*v);
            }
        }
    }
    dst[len..].fill(T::default());
}

/// Smallest `2^a 3^b ≥ min` with `a ≥ 1` (above 2): rustfft's radix-2/3 kernels are markedly
/// faster than its radix-5/7 ones, and pure powers of 3 are slower again (`convolution
/// peers-time transform` measures them). Consecutive such sizes are at most 4/3 apart.
pub(crate) fn fft_size(min: usize) -> usize {
    let min = min.max(1);
    if min <= 2 {
        return min;
    }
    let mut best = usize::MAX;
    let mut p2 = 2usize;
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
fn run_typed<T: Real>(p: &Problem) -> Bands {
    let (kw, kh) = p.kernel.size();
    let (ph, pw) = p.padded.dim();
    let (n, m) = (fft_size(ph), fft_size(pw));
    let conv = Convolver::<T>::new(&p.kernel.weights, n, m);
    p.padded
        .map(|pad| conv.apply_window(pad.view(), kh - 1..kh - 1 + p.out.h, kw - 1..kw - 1 + p.out.w))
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

    /// `c(N)·U·N log₂ N` seconds on the fast `n × m` size covering the padded source, `c(N)`
    /// the size-dependent constant of [`full_frame`] and `U` the transforms' worth of
    /// work: per band a forward transform of the padded rows and an inverse one of the kept
    /// rows (`model::convolution_units`), and the kernel's spectrum (`model::spectrum_units`);
    /// error the derived FFT bound ([`fft_convolution_bound`], THEORY §7.2) in the transforms'
    /// precision, relative to the source's peak.
    fn constants(&self) -> &'static [Constant] {
        match self.precision {
            Precision::F64 => &[FFT, FFT_LARGE],
            Precision::F32 => &[FFT32, FFT32_LARGE],
        }
    }

    fn calibration(&self) -> &'static [Calibration] {
        &[
            Calibration {
                kernel: "disc:radius=8",
                side: 512,
            },
            Calibration {
                kernel: "disc:radius=8",
                side: 2048,
            },
        ]
    }

    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (pw, ph) = p.padded(k.size);
        let (n, m) = (fft_size(ph), fft_size(pw));
        let c = full_frame(costs, self.precision, n * m);
        let (u, rounded) = match self.precision {
            Precision::F64 => (EPS64, false),
            Precision::F32 => (EPS32, true),
        };
        let units = p.bands as f64 * convolution_units(n, ph, p.out.1) + spectrum_units(n, k.size.1);
        let time = c * units * nlogn(n, m);
        Some((
            time,
            relative(fft_convolution_bound(n * m, u, p.source, k.l1, k.l2, rounded), p),
        ))
    }

    fn run(&self, p: &Problem) -> Result<Bands> {
        // What is held while a band is transformed: every band's window (the problem's), the
        // outputs made so far (all of them, at the end), and per transform cell about one T
        // each for the kernel's spectrum and the band's column-major spectrum (half spectra:
        // (m/2 + 1)·n complex values ≈ m·n reals), with one T spare for the per-task rows,
        // scratch and gathered inverse rows: 3 T a cell.
        let (ph, pw) = p.padded.dim();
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
            windows + cells * 3.0 * t + outputs,
        )?;
        Ok(match self.precision {
            Precision::F64 => run_typed::<f64>(p),
            Precision::F32 => run_typed::<f32>(p),
        })
    }
}
