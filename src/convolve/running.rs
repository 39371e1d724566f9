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
use super::model::{Calibration, Constant, Costs, KernelFacts, Shape, EPS64};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::{Error, Result};
use crate::numeric::two_sum;
use ndarray::Array2;
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// Running-sum engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Running;

/// Rows whose prefix sums run together: each row's sum is a chain of dependent additions, so
/// one row at a time waits on the adder's latency; four independent chains keep it busy.
const CHAINS: usize = 4;

/// Double-double prefix sums along every row of `pad`: `(hi, lo)` of shape `(ph, pw + 1)` with
/// `hi[r][k] + lo[r][k] ≈ Σ_{m<k} pad[r][m]`, in parallel over groups of rows.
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
        .for_each(|((hi, lo), src)| prefix_rows_into(src, pw, hi, lo));
    // SAFETY: the chunks partition the `ph·line` cells and prefix_rows_into wrote every cell.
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

/// Double-double prefix sums of the rows of `src` (`pw` cells each) on the calling thread, in
/// two new buffers of `pw + 1` cells a row.
fn prefix_rows(src: &[f64], pw: usize) -> (Vec<f64>, Vec<f64>) {
    let cells = src.len() / pw.max(1) * (pw + 1);
    let (mut hi, mut lo) = (Vec::<f64>::with_capacity(cells), Vec::<f64>::with_capacity(cells));
    if pw > 0 {
        prefix_rows_into(
            src,
            pw,
            &mut hi.spare_capacity_mut()[..cells],
            &mut lo.spare_capacity_mut()[..cells],
        );
    }
    // SAFETY: prefix_rows_into wrote every one of the `cells` cells.
    unsafe {
        hi.set_len(cells);
        lo.set_len(cells);
    }
    (hi, lo)
}

/// Writes every cell of `hi`, `lo` (`pw + 1` a row: the empty sum, then each prefix) for the
/// rows of `src`. Rows are summed [`CHAINS`] at a time, interleaved element by element; each
/// row's arithmetic is the same as alone, so results do not depend on the grouping, the
/// blocking or the thread count.
fn prefix_rows_into(src: &[f64], pw: usize, hi: &mut [MaybeUninit<f64>], lo: &mut [MaybeUninit<f64>]) {
    let line = pw + 1;
    for ((src, hi), lo) in src
        .chunks(CHAINS * pw)
        .zip(hi.chunks_mut(CHAINS * line))
        .zip(lo.chunks_mut(CHAINS * line))
    {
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
    }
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

/// Seconds per output cell and run of constant weight.
pub const RUNNING: Constant = Constant {
    key: "running",
    shipped: 3.2e-10,
    unit: "output cell and run",
};

/// Seconds per padded source cell (the running engine's prefix sums).
pub(crate) const RUNNING_PREFIX: Constant = Constant {
    key: "running-prefix",
    shipped: 1.7e-9,
    unit: "padded source cell (prefix sums)",
};

impl Engine for Running {
    fn name(&self) -> &'static str {
        "running"
    }

    /// Kernels made of constant runs only: `c·B·O·runs + c'·B·P` seconds (`P` padded cells,
    /// the prefix sums); error `4ε` per run times `Σ|w|` plus the interior-weight deviation.
    fn constants(&self) -> &'static [Constant] {
        &[RUNNING, RUNNING_PREFIX]
    }

    fn calibration(&self) -> &'static [Calibration] {
        &[
            Calibration {
                kernel: "uniform:length=64",
                side: 512,
            },
            Calibration {
                kernel: "uniform:length=64,angle=30",
                side: 512,
            },
        ]
    }

    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (runs, dev) = k.runs?;
        let (pw, ph) = p.padded(k.size);
        let b = p.bands as f64;
        let time =
            costs.get(&RUNNING) * b * p.cells() * runs as f64 + costs.get(&RUNNING_PREFIX) * b * (ph * pw) as f64;
        Some((time, 4.0 * EPS64 * runs as f64 * k.l1 + dev))
    }

    fn requirement(&self) -> &'static str {
        "made of constant runs"
    }

    fn run(&self, p: &Problem) -> Result<Bands> {
        let (runs, along_rows, _) = decompose(&p.kernel)
            .ok_or_else(|| Error::Unsupported("running: kernel is not made of constant runs".into()))?;
        Ok(p.padded.map(|pad| {
            if along_rows {
                row_runs(pad, &runs, p)
            } else {
                column_runs(pad, &runs, p)
            }
        }))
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

/// Output rows a row-runs task computes from its own prefix sums: enough that the `kh − 1`
/// prefix rows it shares with the next task add at most a quarter (`4(kh − 1)`, at least 16),
/// unless its prefix rows would then pass [`TASK_BYTES`].
fn task_rows(kh: usize, line: usize) -> Option<usize> {
    let rows = (4 * (kh - 1)).max(16);
    ((rows + kh - 1) * line * 16 <= TASK_BYTES).then_some(rows)
}

/// The most a row-runs task keeps of prefix sums (hi and lo): within a core's L2 with its
/// source rows and output.
const TASK_BYTES: usize = 1 << 20;

/// Runs along kernel rows: prefix sums along each padded row. Where the kernel is short enough
/// ([`task_rows`]), each task sums the rows its block of output rows reads into its own
/// buffers and uses them while they are in cache (a 1-row kernel then reads each prefix once,
/// from L2, instead of writing two frames of prefixes to memory and reading them back);
/// otherwise the frame's prefixes are made first. The arithmetic is the same either way.
fn row_runs(pad: &Array2<f64>, runs: &[Run], p: &Problem) -> Array2<f64> {
    let (kw, kh) = p.kernel.size();
    let (ow, oh) = (p.out.w, p.out.h);
    let nonneg = non_negative(pad);
    let pw = pad.ncols();
    let src = pad.as_slice().expect("padded windows are in standard layout");
    let one_row = |row: &mut [f64], oy: usize, hi: &[f64], lo: &[f64], p0: usize| {
        let line = pw + 1;
        for run in runs {
            let py = oy + kh - 1 - run.line;
            let (hi, lo) = (&hi[(py - p0) * line..][..line], &lo[(py - p0) * line..][..line]);
            let srow = &src[py * pw..][..pw];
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
    };
    match task_rows(kh, pw + 1) {
        Some(rows) => output_blocks(oh, ow, rows, nonneg, |oy0, block| {
            let count = block.len() / ow.max(1);
            let (hi, lo) = prefix_rows(&src[oy0 * pw..(oy0 + count + kh - 1) * pw], pw);
            for (i, row) in block.chunks_mut(ow).enumerate() {
                one_row(row, oy0 + i, &hi, &lo, oy0);
            }
        }),
        None => {
            let (hi, lo) = row_prefixes(pad);
            let (hi, lo) = (hi.as_slice().expect("standard"), lo.as_slice().expect("standard"));
            output_blocks(oh, ow, 1, nonneg, |oy, row| one_row(row, oy, hi, lo, 0))
        }
    }
}

/// An `oh × ow` output whose blocks of `rows` rows `fill(first row, block)` computes in
/// parallel (each row's arithmetic in a fixed order: thread-count independent), clamped at 0
/// when the source is non-negative. Each block is summed in a task-local buffer that stays in
/// cache and is written to the output once, so the output is never zeroed in memory first.
fn output_blocks(
    oh: usize,
    ow: usize,
    rows: usize,
    nonneg: bool,
    fill: impl Fn(usize, &mut [f64]) + Sync,
) -> Array2<f64> {
    let cells = oh * ow;
    let mut out = Vec::<f64>::with_capacity(cells);
    if ow > 0 {
        out.spare_capacity_mut()[..cells]
            .par_chunks_mut(rows * ow)
            .enumerate()
            .for_each_init(Vec::new, |acc, (b, block)| {
                acc.clear();
                acc.resize(block.len(), 0.0);
                fill(b * rows, acc);
                for (d, v) in block.iter_mut().zip(acc.iter()) {
                    d.write(if nonneg { v.max(0.0) } else { *v });
                }
            });
    }
    // SAFETY: the blocks partition the `oh·ow` cells and every cell of each was written.
    unsafe { out.set_len(cells) };
    Array2::from_shape_vec((oh, ow), out).expect("the shape matches the cells")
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
    output_blocks(oh, ow, 1, nonneg, |oy, row| {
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
