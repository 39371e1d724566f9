//! Running sums for kernels made of runs of constant weight: a uniform straight motion PSF, at
//! any angle, is in each row (for shallow lines; each column for steep ones) a run of cells of
//! equal weight with fractional weights at the two ends (NOTES §3: the cell integrals of a
//! segment). Each run costs two prefix-sum lookups and two end terms per output, whatever its
//! length, so the cost per pixel is `O(runs)`: constant for axis-aligned motion, and the minor
//! axis extent (not the length) for oblique motion.
//!
//! Prefix sums are kept in double-double (Knuth's TwoSum), so a run's sum is accurate to about
//! `ε·|run sum| + 2 n ε² max|x|` however long the row: long lines do not drift. When the source
//! is non-negative the output is clamped at 0, which only removes that last rounding (the exact
//! sum is ≥ 0).

use super::{Engine, Kernel, Problem};
use crate::error::{Error, Result};
use ndarray::Array2;
use rayon::prelude::*;

/// Running-sum engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Running;

/// One run along the scan axis: cells `first..=last` of kernel line `line`, interior weight
/// `inner`, end weights `w_first`, `w_last`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Kernel row (or column, for column runs).
    pub line: usize,
    /// First cell along the run.
    pub first: usize,
    /// Last cell along the run.
    pub last: usize,
    /// Weight of the first cell.
    pub w_first: f64,
    /// Weight of the last cell (equal to `w_first` for a single cell).
    pub w_last: f64,
    /// Weight of every interior cell.
    pub inner: f64,
}

/// A kernel as runs: `(runs, along_rows, L1 deviation of the interior weights from `inner`)`.
pub fn decompose(k: &Kernel) -> Option<(Vec<Run>, bool, f64)> {
    let by = |rows: bool| -> Option<(Vec<Run>, f64)> {
        let w = if rows {
            k.weights.clone()
        } else {
            k.weights.t().to_owned()
        };
        let mut runs = vec![];
        let mut dev = 0.0;
        for (line, row) in w.outer_iter().enumerate() {
            let nz: Vec<usize> = row
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, _)| i)
                .collect();
            let (Some(&first), Some(&last)) = (nz.first(), nz.last()) else {
                continue;
            };
            if last - first + 1 != nz.len() {
                return None; // gaps: not one run
            }
            let inner = if last > first + 1 {
                row.slice(ndarray::s![first + 1..last]).mean().unwrap()
            } else {
                0.0
            };
            let d: f64 = if last > first + 1 {
                row.slice(ndarray::s![first + 1..last])
                    .iter()
                    .map(|v| (v - inner).abs())
                    .sum()
            } else {
                0.0
            };
            if d > 1e-12 * row.iter().map(|v| v.abs()).sum::<f64>() {
                return None; // interior not constant
            }
            dev += d;
            runs.push(Run {
                line,
                first,
                last,
                w_first: row[first],
                w_last: row[last],
                inner,
            });
        }
        Some((runs, dev))
    };
    match (by(true), by(false)) {
        (Some((a, da)), Some((b, db))) => Some(if a.len() <= b.len() {
            (a, true, da)
        } else {
            (b, false, db)
        }),
        (Some((a, da)), None) => Some((a, true, da)),
        (None, Some((b, db))) => Some((b, false, db)),
        (None, None) => None,
    }
}

/// TwoSum: `a + b = s + e` exactly.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// Double-double prefix sums of `x`: `(hi[k], lo[k]) ≈ Σ_{m<k} x[m]`.
fn prefix(x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut hi = vec![0.0; x.len() + 1];
    let mut lo = vec![0.0; x.len() + 1];
    let (mut h, mut l) = (0.0, 0.0);
    for (k, &v) in x.iter().enumerate() {
        let (s, e) = two_sum(h, v);
        h = s;
        l += e;
        hi[k + 1] = h;
        lo[k + 1] = l;
    }
    (hi, lo)
}

impl Engine for Running {
    fn name(&self) -> &'static str {
        "running"
    }

    fn supports(&self, k: &Kernel) -> bool {
        decompose(k).is_some()
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let (runs, along_rows, _) = decompose(&p.kernel)
            .ok_or_else(|| Error::Unsupported("running: kernel is not made of constant runs".into()))?;
        let (kw, kh) = p.kernel.size();
        let (ow, oh) = (p.out.w, p.out.h);
        Ok(p.padded
            .iter()
            .map(|pad| {
                // Work along rows; for column runs transpose the source and the result.
                let transposed;
                let (src, (kw, kh), (ow, oh)) = if along_rows {
                    (pad.view(), (kw, kh), (ow, oh))
                } else {
                    transposed = pad.t().as_standard_layout().to_owned();
                    (transposed.view(), (kh, kw), (oh, ow))
                };
                let nonneg = src.iter().all(|v| *v >= 0.0);
                let prefixes: Vec<(Vec<f64>, Vec<f64>)> = src
                    .axis_iter(ndarray::Axis(0))
                    .into_par_iter()
                    .map(|r| prefix(r.as_slice().expect("contiguous")))
                    .collect();
                let mut out = Array2::<f64>::zeros((oh, ow));
                out.axis_iter_mut(ndarray::Axis(0))
                    .into_par_iter()
                    .enumerate()
                    .for_each(|(oy, mut row)| {
                        let row = row.as_slice_mut().expect("contiguous");
                        for run in &runs {
                            let py = oy + kh - 1 - run.line;
                            let (hi, lo) = &prefixes[py];
                            let srow = src.row(py);
                            let srow = srow.as_slice().expect("contiguous");
                            // Cell i of the run reads srow[ox + kw − 1 − i].
                            let first = &srow[kw - 1 - run.first..][..ow];
                            if run.last == run.first {
                                for (o, x) in row.iter_mut().zip(first) {
                                    *o += run.w_first * x;
                                }
                                continue;
                            }
                            let last = &srow[kw - 1 - run.last..][..ow];
                            if run.last == run.first + 1 {
                                for ((o, x), y) in row.iter_mut().zip(first).zip(last) {
                                    *o += run.w_first * x + run.w_last * y;
                                }
                                continue;
                            }
                            // Interior cells first+1 ..= last−1 read srow[ox + a .. ox + b).
                            let (a, b) = (kw - 1 - (run.last - 1), kw - 1 - (run.first + 1) + 1);
                            let (ha, hb) = (&hi[a..][..ow], &hi[b..][..ow]);
                            let (la, lb) = (&lo[a..][..ow], &lo[b..][..ow]);
                            for (ox, o) in row.iter_mut().enumerate() {
                                let interior = (hb[ox] - ha[ox]) + (lb[ox] - la[ox]);
                                *o += run.w_first * first[ox] + run.w_last * last[ox] + run.inner * interior;
                            }
                        }
                        if nonneg {
                            row.iter_mut().for_each(|v| *v = v.max(0.0));
                        }
                    });
                if along_rows {
                    out
                } else {
                    out.t().as_standard_layout().to_owned()
                }
            })
            .collect())
    }
}
