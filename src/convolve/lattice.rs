//! Running sums along a lattice step: a kernel `K` that repeats itself along a short integer
//! step `v` (`K(c) = K(c − v)` except near its ends) is the running sum along `v` of its sparse
//! difference `D = K − K(· − v)`: `K = Σ_{n≥0} D(· − n v)` (the sum telescopes, exactly, since
//! `K` has finite support). So `K ⊛ x` is the running sum along `v` of the sparse convolution
//! `D ⊛ x`: `out(p) = (D ⊛ x)(p) + out(p − v)`, `nnz(D) + 1` operations per output whatever the
//! kernel's length (THEORY §7.4).
//!
//! Which kernels: the pixel-integrated segment of a uniform straight motion repeats along `v`
//! exactly when its slope is `v_y / v_x` (cell integrals depend only on where the segment
//! crosses a cell, and that is invariant under `v`): vertical and 45° motion, 2:1, 3:2 and so
//! on (horizontal motion is the running engine's). The step is found from the weights (not
//! declared): the `v` with `|v_x|, |v_y| ≤ MAX_STEP`, `v_y ≥ 1`, whose difference has the fewest
//! non-zeros. Differences below
//! `1e-12·max|K|` count as zero (rasterised weights that should be equal differ by rounding);
//! what that drops enters the error model. A slope with no short period (30°: `tan 30°` is
//! irrational) has no sparse difference and the engine declines.
//!
//! The running sum is compensated (TwoSum, the error terms summed apart), so its own rounding
//! does not grow with the chain's length; what does is the rounding of each `D ⊛ x` term and
//! the dropped differences, each repeated along the whole chain (a dropped `δ` at `d` is a
//! `−δ` at every `d + n v`). The first rows of each block of rows are summed directly (the
//! seeds), so blocks run in parallel; a chain entering from the side starts from an exact zero
//! past the padded source, and each row is read and written once from cache-resident buffers.
//! Error `≤ N (γ_{nnz(D)+1}‖D‖₁ + ‖D_dropped‖₁) + 2ε‖K‖₁ + γ_{nnz(K)}‖K‖₁` relative to the
//! source's peak, `N` the steps of the longest chain within a block.

use super::engine::Engine;
use super::kernel::{stride, Stride};
use super::model::{gamma, Costs, KernelFacts, Shape, EPS64};
use super::problem::Problem;
use crate::error::{Error, Result};
use crate::numeric::two_sum;
use ndarray::Array2;
use rayon::prelude::*;

/// Lattice running-sum engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lattice;

impl Engine for Lattice {
    fn name(&self) -> &'static str {
        "lattice"
    }

    /// Kernels with a sparse difference along a short step: `c_d·B·((C − S)·nnz(D) + S·nnz(K)) +
    /// c_p·B·C` seconds (`C` cells computed: the output window widened by the chains'
    /// extension; `S = blocks·v_y·C_w` seed cells summed directly; the sparse sum's constant
    /// `direct`, and for the running sum, one sequential compensated addition a cell, the running
    /// engine's prefix-sum constant); error `N (γ_{nnz(D)+1}‖D‖₁ + ‖D_dropped‖₁) + 2ε‖K‖₁ +
    /// γ_{nnz(K)}‖K‖₁` (module doc; the last term the seeds'), `N` the steps of the longest chain,
    /// which restarts at each block.
    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let s = k.stride.as_ref()?;
        let (vx, vy) = s.step;
        let vy = vy.unsigned_abs().max(1) as usize;
        let rows = block_rows(vy, k.nonzeros, s.diff.len());
        let (el, er) = extension(vx, k.size.0);
        let (w, h) = ((p.out.0 + el + er) as f64, p.out.1 as f64);
        let blocks = p.out.1.div_ceil(rows).max(1) as f64;
        let seeds = (blocks * vy as f64 * w).min(w * h);
        let b = p.bands as f64;
        let nnz = s.diff.len() as f64;
        let time =
            b * (costs.direct * ((w * h - seeds) * nnz + seeds * k.nonzeros as f64) + costs.running_prefix * w * h);
        // A chain restarts at each block's seeds, so it takes at most a block's rows over v_y steps.
        let n = (rows.min(p.out.1) as f64 / vy as f64).ceil();
        let error =
            n * (gamma(nnz + 1.0) * s.diff_l1 + s.dropped) + 2.0 * EPS64 * k.l1 + gamma(k.nonzeros as f64) * k.l1;
        Some((time, error))
    }

    fn requirement(&self) -> &'static str {
        "repeating along a step of at most 8 cells (e.g. straight motion at a slope p/q, p, q ≤ 8)"
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let s = stride(&p.kernel)
            .ok_or_else(|| Error::Unsupported("lattice: kernel does not repeat along a short step".into()))?;
        let (ow, oh) = (p.out.w, p.out.h);
        // Per band: the output and the running sum's error terms, f64 each.
        let cells = (ow * oh) as f64;
        crate::budget::check(
            "engine",
            format!("lattice ({} bands of {ow}×{oh})", p.padded.len()),
            cells * 8.0 * (p.padded.len() as f64 + 2.0),
        )?;
        let nonzeros = p.kernel.nonzero_cells();
        Ok(p.padded
            .iter()
            .map(|pad| along_step(pad, &s, &nonzeros, p.kernel.size(), (ow, oh)))
            .collect())
    }
}

/// Output rows of one block for a step of `vy` rows, a kernel of `nnz_k` non-zeros and a
/// difference of `nnz_d`: each block's first `v_y` rows are seeds summed directly, so blocks run in
/// parallel, and a block is tall enough that its seed rows cost at most a quarter of its running
/// sums (`v_y·nnz(K)` against `rows·(nnz(D) + 3)` a column, the 3 for the compensated step).
/// It depends on the problem alone, so the result does not depend on the thread count.
pub(super) fn block_rows(vy: usize, nnz_k: usize, nnz_d: usize) -> usize {
    (4 * vy * nnz_k).div_ceil(nnz_d + 3).max(4 * vy).max(1)
}

/// Columns the chains run through beyond the output window, left and right: a chain entering
/// the window from the side (`v_x ≠ 0`) starts `kw − 1` columns out, where the kernel's
/// footprint lies past the padded source and the output is exactly zero (the recurrence holds
/// for the source extended by zeros, whatever the boundary: only window outputs are kept).
fn extension(vx: i64, kw: usize) -> (usize, usize) {
    let e = kw.saturating_sub(1);
    match vx.signum() {
        1 => (e, 0),
        -1 => (0, e),
        _ => (0, 0),
    }
}

/// `out[J] += w·x` for the computed columns `J` whose source column `J − el + kw − 1 − c` lies in
/// the padded row `src` (the source is zero past it).
fn add_row(out: &mut [f64], src: &[f64], w: f64, shift: i64) {
    // out[J] reads src[J + shift].
    let lo = (-shift).max(0) as usize;
    let hi = (src.len() as i64 - shift).clamp(0, out.len() as i64) as usize;
    if hi > lo {
        let from = (lo as i64 + shift) as usize;
        for (o, x) in out[lo..hi].iter_mut().zip(&src[from..from + hi - lo]) {
            *o += w * x;
        }
    }
}

/// The `w` cells of a ring buffer from `from` (the predecessors, read) and from `slot` (the row
/// being written); the two ranges do not overlap.
fn previous_and_next(buf: &mut [f64], from: usize, slot: usize, w: usize) -> (&[f64], &mut [f64]) {
    if from < slot {
        let (a, b) = buf.split_at_mut(slot);
        (&a[from..from + w], &mut b[..w])
    } else {
        let (a, b) = buf.split_at_mut(from);
        (&b[..w], &mut a[slot..slot + w])
    }
}

/// One band, in blocks of [`block_rows`] output rows run in parallel. Within a block, row after
/// row, over the window's columns and the chains' [`extension`]: the block's first `v_y` rows
/// are seeds summed directly with the kernel's non-zeros; every other cell is `D ⊛ x` plus its
/// predecessor `p − v`, `v_y` rows up, in a compensated running sum whose two parts live only
/// for the last `v_y` rows (a predecessor past the extension is an exact zero). Each row is read
/// and written once, from cache-resident buffers.
fn along_step(
    pad: &Array2<f64>,
    s: &Stride,
    nonzeros: &[(usize, usize, f64)],
    kernel: (usize, usize),
    out: (usize, usize),
) -> Array2<f64> {
    let (kw, kh) = kernel;
    let (ow, oh) = out;
    let (vx, vy) = s.step;
    let vy = (vy as usize).max(1);
    let (el, er) = extension(vx, kw);
    let w = ow + el + er;
    let ax = vx.unsigned_abs() as usize;
    // Ring rows hold `ax` zero cells on the side predecessors come from past the extension.
    let (stride_w, off) = (w + ax, if vx > 0 { ax } else { 0 });
    let rows = block_rows(vy, nonzeros.len(), s.diff.len());
    let mut result = Array2::<f64>::zeros((oh, ow));
    if ow == 0 || oh == 0 {
        return result;
    }
    // Computed column J reads padded column J + shift for a kernel column c.
    let shift = |c: i64| kw as i64 - 1 - c - el as i64;
    result
        .axis_chunks_iter_mut(ndarray::Axis(0), rows)
        .into_par_iter()
        .enumerate()
        .for_each(|(b, mut block)| {
            // Row r's two parts sit in slot r % (v_y + 1), apart from its predecessor's.
            let (mut hi, mut lo) = (vec![0.0; (vy + 1) * stride_w], vec![0.0; (vy + 1) * stride_w]);
            let mut d = vec![0.0; w];
            for r in 0..block.nrows() {
                let i = b * rows + r;
                let slot = (r % (vy + 1)) * stride_w + off;
                let mut row = block.row_mut(r);
                let row = row.as_slice_mut().expect("contiguous");
                d.fill(0.0);
                if r < vy {
                    // A seed row: the direct sum, in `direct::accumulate`'s order.
                    for &(j, c, wt) in nonzeros {
                        let src = pad.row(i + kh - 1 - j);
                        add_row(&mut d, src.as_slice().expect("contiguous"), wt, shift(c as i64));
                    }
                    hi[slot..slot + w].copy_from_slice(&d);
                    lo[slot..slot + w].fill(0.0);
                    row.copy_from_slice(&d[el..el + ow]);
                    continue;
                }
                // D ⊛ x (its rows lie within v_y rows above the kernel's: THEORY §7.4).
                for &(dr, dc, wt) in &s.diff {
                    let src = pad.row((i as i64 + kh as i64 - 1 - dr) as usize);
                    add_row(&mut d, src.as_slice().expect("contiguous"), wt, shift(dc));
                }
                let from = (((r - vy) % (vy + 1)) * stride_w + off) as i64 - vx;
                let from = from as usize;
                let (done, new) = previous_and_next(&mut hi, from, slot, w);
                let (ldone, lnew) = previous_and_next(&mut lo, from, slot, w);
                for ((((h, l), &a), &la), &x) in new.iter_mut().zip(lnew.iter_mut()).zip(done).zip(ldone).zip(&d) {
                    let (sum, e) = two_sum(a, x);
                    *h = sum;
                    *l = la + e;
                }
                for ((o, h), l) in row.iter_mut().zip(&new[el..el + ow]).zip(&lnew[el..el + ow]) {
                    *o = h + l;
                }
            }
        });
    result
}
