//! A convolution kernel (a rasterised PSF on the pixel grid) and the structure the cheaper
//! engines exploit: a rank-1 factorisation (`separable`), constant runs (`running`) and a
//! sparse difference along a short step (`lattice`, THEORY §7.4), all found from the weights,
//! not declared.

use crate::error::{Error, Result};
use crate::psf::Psf;
use ndarray::Array2;

/// A convolution kernel: dense f64 weights and the cell holding displacement zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    /// Weights `[row, column]`.
    pub weights: Array2<f64>,
    /// `(column, row)` of displacement zero.
    pub anchor: (usize, usize),
}

impl Kernel {
    /// The kernel of a PSF on the pixel grid (`pitch` 1).
    pub fn from_psf(psf: &Psf) -> Result<Kernel> {
        if psf.pitch() != 1.0 {
            return Err(Error::invalid(
                "psf.pitch",
                psf.pitch(),
                "a PSF rasterised on the pixel grid (supersample = 1)",
            ));
        }
        let o = psf.origin();
        let (w, h) = (psf.weights().ncols() as f64, psf.weights().nrows() as f64);
        let cell = [o[0].floor(), o[1].floor()];
        // Displacement zero may lie off the PSF's support (content seen only later, as under a
        // travelling curtain): the kernel is padded with zeros out to its cell. In f64 until the
        // size is known to fit: an origin 10¹⁹ cells away must be refused, not wrapped.
        let (left, top) = ((-cell[0]).max(0.0), (-cell[1]).max(0.0));
        let (right, bottom) = ((cell[0] + 1.0 - w).max(0.0), (cell[1] + 1.0 - h).max(0.0));
        let cells = (w + left + right) * (h + top + bottom);
        if cells.is_nan() || cells > crate::psf::MAX_CELLS as f64 {
            return Err(Error::invalid(
                "psf.origin",
                format!("{o:?}"),
                format!("an origin within {} cells of the support", crate::psf::MAX_CELLS),
            ));
        }
        let mut weights = ndarray::Array2::zeros(((h + top + bottom) as usize, (w + left + right) as usize));
        weights
            .slice_mut(ndarray::s![
                top as usize..(top + h) as usize,
                left as usize..(left + w) as usize
            ])
            .assign(psf.weights());
        Ok(Kernel {
            weights,
            anchor: ((cell[0] + left) as usize, (cell[1] + top) as usize),
        })
    }

    /// A kernel from weights a user brings (`[row, column]`, rows are y) with displacement zero
    /// at cell `anchor` `(column, row)`: refused, naming `field`, where a weight is not finite,
    /// every weight is zero or the anchor lies outside the weights (an engine would read past
    /// its padded window).
    pub fn new(field: &str, weights: Array2<f64>, anchor: (usize, usize)) -> Result<Kernel> {
        let (h, w) = weights.dim();
        if h == 0 || w == 0 {
            return Err(Error::invalid(
                field,
                format!("{w}×{h}"),
                "a kernel with at least one cell",
            ));
        }
        if let Some(((j, i), v)) = weights.indexed_iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::invalid(
                format!("{field} cell (column {i}, row {j})"),
                v,
                "a finite weight",
            ));
        }
        if weights.iter().all(|v| *v == 0.0) {
            return Err(Error::invalid(
                field,
                "all weights zero",
                "a kernel with a non-zero weight",
            ));
        }
        if anchor.0 >= w || anchor.1 >= h {
            return Err(Error::invalid(
                format!("{field}-origin"),
                format!("{},{}", anchor.0, anchor.1),
                format!("a cell of the {w}×{h} kernel: column below {w}, row below {h}"),
            ));
        }
        Ok(Kernel { weights, anchor })
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.weights.ncols(), self.weights.nrows())
    }

    /// Non-zero weights.
    pub fn nonzeros(&self) -> usize {
        self.weights.iter().filter(|w| **w != 0.0).count()
    }

    /// The non-zero cells `(row, column, weight)`, row-major: what the sparse sums visit.
    pub fn nonzero_cells(&self) -> Vec<(usize, usize, f64)> {
        self.weights
            .indexed_iter()
            .filter(|(_, &w)| w != 0.0)
            .map(|((j, i), &w)| (j, i, w))
            .collect()
    }

    /// `Σ |w|`.
    pub fn l1(&self) -> f64 {
        self.weights.iter().map(|w| w.abs()).sum()
    }
}

/// `(column factor c, row factor r, L1 residual)` of the best rank-1 fit through the row of
/// largest norm.
pub(crate) fn rank1(k: &Kernel) -> (Vec<f64>, Vec<f64>, f64) {
    let w = &k.weights;
    let (best, _) = w
        .outer_iter()
        .enumerate()
        .map(|(j, r)| (j, r.iter().map(|x| x * x).sum::<f64>()))
        .fold((0, -1.0), |a, b| if b.1 > a.1 { b } else { a });
    let r: Vec<f64> = w.row(best).to_vec();
    let rr: f64 = r.iter().map(|x| x * x).sum();
    let c: Vec<f64> = w
        .outer_iter()
        .map(|row| {
            if rr > 0.0 {
                row.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>() / rr
            } else {
                0.0
            }
        })
        .collect();
    let residual = w.indexed_iter().map(|((j, i), x)| (x - c[j] * r[i]).abs()).sum();
    (c, r, residual)
}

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
pub(crate) fn decompose(k: &Kernel) -> Option<(Vec<Run>, bool, f64)> {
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

/// Longest step component searched: periods up to 8 cells along either axis (slopes `p/q` with
/// `p, q ≤ 8`). Longer steps make `D` as dense as the kernel's ends are long.
const MAX_STEP: i64 = 8;

/// A kernel as the running sum of its difference along a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Stride {
    /// The step `(v_x, v_y)`, with `v_y ≥ 1` (a step along rows, `v_y = 0`, would make the
    /// running sum sequential within a row; the running engine covers those kernels).
    pub step: (i64, i64),
    /// The difference's non-zero cells `(row, column, weight)`, in kernel coordinates (they
    /// may lie up to one step outside the kernel's box).
    pub diff: Vec<(i64, i64, f64)>,
    /// `Σ|D|` of the kept cells.
    pub diff_l1: f64,
    /// `Σ|D|` of the cells counted as zero.
    pub dropped: f64,
}

/// Relative size below which a difference counts as zero.
const ZERO: f64 = 1e-12;

/// The difference of `k` along `step`, or `None` once it has more than `limit` non-zeros.
fn difference(k: &Kernel, nonzeros: &[(i64, i64)], peak: f64, step: (i64, i64), limit: usize) -> Option<Stride> {
    let (kw, kh) = (k.weights.ncols() as i64, k.weights.nrows() as i64);
    let at = |r: i64, c: i64| -> f64 {
        if (0..kh).contains(&r) && (0..kw).contains(&c) {
            k.weights[[r as usize, c as usize]]
        } else {
            0.0
        }
    };
    let (vx, vy) = step;
    let mut diff = vec![];
    let (mut kept, mut dropped) = (0.0, 0.0);
    let mut record = |r: i64, c: i64, d: f64| -> bool {
        if d.abs() <= ZERO * peak {
            dropped += d.abs();
        } else {
            kept += d.abs();
            diff.push((r, c, d));
        }
        diff.len() <= limit
    };
    // D is non-zero only on K's support, and one step past it (where K is zero and K(· − v)
    // is not); each cell is visited once.
    for &(r, c) in nonzeros {
        let w = at(r, c);
        if !record(r, c, w - at(r - vy, c - vx)) {
            return None;
        }
        if at(r + vy, c + vx) == 0.0 && !record(r + vy, c + vx, -w) {
            return None;
        }
    }
    Some(Stride {
        step,
        diff,
        diff_l1: kept,
        dropped,
    })
}

/// The sparsest difference of `k` along a step of components at most `MAX_STEP` = 8 (ties: the
/// first found, shortest `v_y` first), if it has at most half the kernel's non-zeros (less
/// saving than that is not worth the running sum's sequential pass).
pub fn stride(k: &Kernel) -> Option<Stride> {
    let nonzeros: Vec<(i64, i64)> = k
        .weights
        .indexed_iter()
        .filter(|(_, w)| **w != 0.0)
        .map(|((r, c), _)| (r as i64, c as i64))
        .collect();
    let peak = k.weights.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let mut best: Option<Stride> = None;
    let mut limit = nonzeros.len() / 2;
    for vy in 1..=MAX_STEP {
        for vx in -MAX_STEP..=MAX_STEP {
            if gcd(vx.unsigned_abs(), vy.unsigned_abs()) != 1 {
                continue;
            }
            if let Some(s) = difference(k, &nonzeros, peak, (vx, vy), limit) {
                limit = s.diff.len().saturating_sub(1);
                best = Some(s);
            }
        }
    }
    best
}

/// Greatest common divisor (a step and its multiples give the same kernel, so only coprime
/// steps are searched).
fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
