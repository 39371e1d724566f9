//! Running sums for kernels made of runs of constant weight: a uniform straight motion PSF, at
//! any angle, is in each row (for shallow lines; each column for steep ones) a run of cells of
//! equal weight with fractional weights at the two ends (THEORY §2.3: the cell integrals of a
//! segment). Each run costs two prefix-sum lookups and two end terms per output, whatever its
//! length, so the cost per pixel is `O(runs)`: constant for axis-aligned motion, and the minor
//! axis extent (not the length) for oblique motion.
//!
//! Prefix sums are kept in double-double (Knuth's TwoSum), so a run's sum is accurate to about
//! `ε·|run sum| + 2 n ε² max|x|` however long the row: long lines do not drift. When the source
//! is non-negative the output is clamped at 0, which only removes that last rounding (the exact
//! sum is ≥ 0).

use super::engine::Engine;
use super::kernel::{decompose, Run};
use super::model::{Costs, KernelFacts, Shape, EPS64};
use super::problem::Problem;
use crate::error::{Error, Result};
use crate::numeric::two_sum;
use ndarray::Array2;
use rayon::prelude::*;

/// Running-sum engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Running;

/// Rows whose prefix sums run together: each row's sum is a chain of dependent additions, so
/// one row at a time waits on the adder's latency; four independent chains keep it busy.
const CHAINS: usize = 4;

/// Double-double prefix sums along every row of `pad`: `(hi, lo)` of shape `(ph, pw + 1)` with
/// `hi[r][k] + lo[r][k] ≈ Σ_{m<k} pad[r][m]`. Rows are summed [`CHAINS`] at a time, interleaved
/// element by element; each row's arithmetic is the same as alone, so results do not depend on
/// the grouping or the thread count.
fn row_prefixes(pad: &Array2<f64>) -> (Array2<f64>, Array2<f64>) {
    let (ph, pw) = pad.dim();
    let line = pw + 1;
    if ph == 0 || pw == 0 {
        return (Array2::zeros((ph, line)), Array2::zeros((ph, line)));
    }
    let src = pad.as_slice().expect("padded windows are in standard layout");
    // Every cell is written below (column 0 with the empty sum), so nothing is zeroed first.
    let (mut hi, mut lo) = (
        Vec::<f64>::with_capacity(ph * line),
        Vec::<f64>::with_capacity(ph * line),
    );
    hi.spare_capacity_mut()[..ph * line]
        .par_chunks_mut(CHAINS * line)
        .zip(lo.spare_capacity_mut()[..ph * line].par_chunks_mut(CHAINS * line))
        .zip(src.par_chunks(CHAINS * pw))
        .for_each(|((hi, lo), src)| {
            let rows = src.len() / pw;
            let (mut h, mut l) = ([0.0; CHAINS], [0.0; CHAINS]);
            for j in 0..rows {
                hi[j * line].write(0.0);
                lo[j * line].write(0.0);
            }
            for k in 0..pw {
                for j in 0..rows {
                    let (s, e) = two_sum(h[j], src[j * pw + k]);
                    h[j] = s;
                    l[j] += e;
                    hi[j * line + k + 1].write(s);
                    lo[j * line + k + 1].write(l[j]);
                }
            }
        });
    // SAFETY: the chunks partition the `ph·line` cells and every cell of each was written.
    unsafe {
        hi.set_len(ph * line);
        lo.set_len(ph * line);
    }
    let shape = (ph, line);
    (
        Array2::from_shape_vec(shape, hi).expect("the shape matches the cells"),
        Array2::from_shape_vec(shape, lo).expect("the shape matches the cells"),
    )
}

/// Whether every source value is non-negative (then the exact sums are, and outputs are clamped
/// at 0); a plain slice scan where the window is contiguous, since ndarray's general iterator
/// costs several times as much.
fn non_negative(pad: &Array2<f64>) -> bool {
    match pad.as_slice() {
        Some(s) => s.iter().all(|v| *v >= 0.0),
        None => pad.iter().all(|v| *v >= 0.0),
    }
}

impl Engine for Running {
    fn name(&self) -> &'static str {
        "running"
    }

    /// Kernels made of constant runs only: `c·B·O·runs + c'·B·P` seconds (`P` padded cells,
    /// the prefix sums); error `4ε` per run times `Σ|w|` plus the interior-weight deviation.
    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (runs, dev) = k.runs?;
        let (pw, ph) = p.padded(k.size);
        let b = p.bands as f64;
        let time = costs.running * b * p.cells() * runs as f64 + costs.running_prefix * b * (ph * pw) as f64;
        Some((time, 4.0 * EPS64 * runs as f64 * k.l1 + dev))
    }

    fn requirement(&self) -> &'static str {
        "made of constant runs"
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let (runs, along_rows, _) = decompose(&p.kernel)
            .ok_or_else(|| Error::Unsupported("running: kernel is not made of constant runs".into()))?;
        Ok(p.padded
            .iter()
            .map(|pad| {
                if along_rows {
                    row_runs(pad, &runs, p)
                } else {
                    column_runs(pad, &runs, p)
                }
            })
            .collect())
    }
}

/// Prefix sums bracketing a run's interior: `(hi at a, hi at b, lo at a, lo at b)`.
type Bracket<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a [f64]);

/// Adds one run's contribution to an output line: `first`, `last` are the source values under
/// the end cells, `(ha, hb, la, lb)` the prefix sums bracketing the interior.
#[inline]
fn add_run(out: &mut [f64], run: &Run, first: &[f64], last: &[f64], prefix: Option<Bracket<'_>>) {
    match prefix {
        None if run.last == run.first => out.iter_mut().zip(first).for_each(|(o, x)| *o += run.w_first * x),
        None => out
            .iter_mut()
            .zip(first)
            .zip(last)
            .for_each(|((o, x), y)| *o += run.w_first * x + run.w_last * y),
        Some((ha, hb, la, lb)) => {
            for (k, o) in out.iter_mut().enumerate() {
                let interior = (hb[k] - ha[k]) + (lb[k] - la[k]);
                *o += run.w_first * first[k] + run.w_last * last[k] + run.inner * interior;
            }
        }
    }
}

/// Runs along kernel rows: prefix sums along each padded row.
fn row_runs(pad: &Array2<f64>, runs: &[Run], p: &Problem) -> Array2<f64> {
    let (kw, kh) = p.kernel.size();
    let (ow, oh) = (p.out.w, p.out.h);
    let nonneg = non_negative(pad);
    let (his, los) = row_prefixes(pad);
    output_rows(oh, ow, nonneg, |oy, row| {
        for run in runs {
            let py = oy + kh - 1 - run.line;
            let (hi, lo) = (his.row(py), los.row(py));
            let (hi, lo) = (hi.as_slice().expect("contiguous"), lo.as_slice().expect("contiguous"));
            let srow = pad.row(py);
            let srow = srow.as_slice().expect("contiguous");
            // Cell i of the run reads srow[ox + kw − 1 − i].
            let first = &srow[kw - 1 - run.first..][..ow];
            let last = &srow[kw - 1 - run.last..][..ow];
            let interior = (run.last > run.first + 1).then(|| {
                // Interior cells first+1 ..= last−1 read srow[ox + a .. ox + b).
                let (a, b) = (kw - 1 - (run.last - 1), kw - 1 - (run.first + 1) + 1);
                (&hi[a..][..ow], &hi[b..][..ow], &lo[a..][..ow], &lo[b..][..ow])
            });
            add_run(row, run, first, last, interior);
        }
    })
}

/// An `oh × ow` output whose rows `fill(oy, row)` computes in parallel (each row's arithmetic in
/// a fixed order: thread-count independent), clamped at 0 when the source is non-negative.
fn output_rows(oh: usize, ow: usize, nonneg: bool, fill: impl Fn(usize, &mut [f64]) + Sync) -> Array2<f64> {
    let mut out = Array2::<f64>::zeros((oh, ow));
    out.axis_iter_mut(ndarray::Axis(0))
        .into_par_iter()
        .enumerate()
        .for_each(|(oy, mut row)| {
            let row = row.as_slice_mut().expect("contiguous");
            fill(oy, row);
            if nonneg {
                row.iter_mut().for_each(|v| *v = v.max(0.0));
            }
        });
    out
}

/// `m[r][c0 .. c0 + len]` as a slice.
fn segment(m: &Array2<f64>, r: usize, c0: usize, len: usize) -> &[f64] {
    &m.row(r).to_slice().expect("contiguous")[c0..c0 + len]
}

/// Runs along kernel columns: prefix sums down each padded column, kept as whole rows so every
/// access is contiguous (no transposes).
fn column_runs(pad: &Array2<f64>, runs: &[Run], p: &Problem) -> Array2<f64> {
    let (kw, kh) = p.kernel.size();
    let (ow, oh) = (p.out.w, p.out.h);
    let (ph, pw) = pad.dim();
    let nonneg = non_negative(pad);
    // hi[r], lo[r] ≈ Σ_{q<r} pad[q] per column, in double-double.
    let mut hi = Array2::<f64>::zeros((ph + 1, pw));
    let mut lo = Array2::<f64>::zeros((ph + 1, pw));
    {
        let (hs, ls) = (
            hi.as_slice_mut().expect("standard layout"),
            lo.as_slice_mut().expect("standard layout"),
        );
        let ps = pad.as_slice().expect("standard layout");
        for r in 0..ph {
            let (h0, h1) = hs[r * pw..(r + 2) * pw].split_at_mut(pw);
            let (l0, l1) = ls[r * pw..(r + 2) * pw].split_at_mut(pw);
            for c in 0..pw {
                let (s, e) = two_sum(h0[c], ps[r * pw + c]);
                h1[c] = s;
                l1[c] = l0[c] + e;
            }
        }
    }
    output_rows(oh, ow, nonneg, |oy, row| {
        for run in runs {
            // Column i = run.line of the kernel reads source column ox + kw − 1 − i; its cell j
            // reads source row oy + kh − 1 − j.
            let c0 = kw - 1 - run.line;
            let first = segment(pad, oy + kh - 1 - run.first, c0, ow);
            let last = segment(pad, oy + kh - 1 - run.last, c0, ow);
            let interior = (run.last > run.first + 1).then(|| {
                let (a, b) = (oy + kh - 1 - (run.last - 1), oy + kh - 1 - (run.first + 1) + 1);
                (
                    segment(&hi, a, c0, ow),
                    segment(&hi, b, c0, ow),
                    segment(&lo, a, c0, ow),
                    segment(&lo, b, c0, ow),
                )
            });
            add_run(row, run, first, last, interior);
        }
    })
}
