//! Running sums along a lattice step: a kernel `K` that repeats itself along a short integer
//! step `v` (`K(c) = K(c − v)` except near its ends) is the running sum along `v` of its sparse
//! difference `D = K − K(· − v)`: `K = Σ_{n≥0} D(· − n v)` (the sum telescopes, exactly, since
//! `K` has finite support). So `K ⊛ x` is the running sum along `v` of the sparse convolution
//! `D ⊛ x`: `out(p) = (D ⊛ x)(p) + out(p − v)`, `nnz(D) + 1` operations per cell whatever the
//! kernel's length (THEORY §7.4); the length still costs through the cells computed, the window
//! widened by the chains' [`extension`] (`k_w − 1` columns where `v_x ≠ 0`).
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
//! Each output's chain starts from a seed, summed directly, in the first `v_y` rows, or from an
//! exact zero past the chains' extension (a chain entering from the side starts `kw − 1`
//! columns out, where the kernel's footprint lies past the padded source); every later cell
//! adds `D ⊛ x` to its predecessor in place. The seeds are summed first, in parallel over blocks
//! of columns; then chains run in strips of whole chains, one a thread, so nothing waits and the
//! result does not depend on the thread count. The error, a
//! seed's rounding plus each step's rounding and dropped differences carried along the chain
//! (a dropped `δ` at `d` is a `−δ` at every `d + n v`), is [`error_bound`]'s, relative to the
//! source's peak. Chains are as long as the image is tall over `v_y`; for the 512 px 45° line
//! on 4096 rows the bound is `5.5·10⁻¹¹`, and its largest part is not the chain's own rounding
//! (`5.6·10⁻¹⁶` a step) but the dropped differences (`1.3·10⁻¹⁴` a step: rasterised weights that
//! should be equal and differ by rounding). A compensated chain would remove only the first, at
//! the cost of a pass as dear as the differences' sums, so the sum is not compensated.

use super::engine::Engine;
use super::kernel::Stride;
use super::model::{gamma, Calibration, Constant, Costs, KernelFacts, Shape};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::{Error, Result};
use ndarray::Array2;
use rayon::prelude::*;

/// The error bound relative to the source's peak for chains of `n` steps (module doc, THEORY
/// §7.4): a seed is a sum of `nnz(K)` products (`γ_{nnz(K)}‖K‖₁`); each step adds `nnz(D)`
/// products to a predecessor no larger than an output (`γ_{nnz(D)+1}(‖K‖₁ + ‖D‖₁)`) and
/// leaves out the dropped differences; errors carried along the chain grow by at most
/// `1 + γ_{nnz(D)+1}` a step, `1 + γ_{n(nnz(D)+1)}` in all.
fn error_bound(s: &Stride, k: &KernelFacts, n: f64) -> f64 {
    let m = s.diff.len() as f64 + 1.0;
    let step = gamma(m) * (k.l1 + s.diff_l1) + s.dropped;
    (1.0 + gamma(n * m)) * (gamma(k.nonzeros as f64) * k.l1 + n * step)
}

/// Lattice running-sum engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lattice;

/// Seconds per multiply-add of the lattice engine's `D ⊛ x` or seeds, and per cell it copies
/// out.
pub const LATTICE: Constant = Constant {
    key: "lattice",
    shipped: 1.05e-10,
    unit: "multiply-add of the difference or the seeds, and cell copied out",
};

impl Engine for Lattice {
    fn name(&self) -> &'static str {
        "lattice"
    }

    /// Kernels with a sparse difference along a short step: `c_l·B·((C − S)·(nnz(D) + 1) +
    /// S·nnz(K))` seconds (`C` cells computed: the output window widened by the chains'
    /// extension; `S = v_y·C_w` seed cells summed directly; a multiply-add of `D ⊛ x` or of a
    /// seed, or a cell's copy out, costs the lattice constant `c_l`); error: the chain bound of
    /// THEORY §7.4 (the module doc).
    fn constants(&self) -> &'static [Constant] {
        &[LATTICE]
    }

    fn calibration(&self) -> &'static [Calibration] {
        &[Calibration {
            kernel: "disc:radius=8",
            side: 512,
        }]
    }

    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let s = k.stride.as_ref()?;
        let (vx, vy) = s.step;
        let vy = vy.max(1) as f64;
        let (el, er) = extension(vx, k.size.0);
        let (w, h) = ((p.out.0 + el + er) as f64, p.out.1 as f64);
        let seeds = (vy * w).min(w * h);
        let nnz = s.diff.len() as f64;
        let ops = (w * h - seeds) * (nnz + 1.0) + seeds * k.nonzeros as f64;
        let time = costs.get(&LATTICE) * p.bands as f64 * ops;
        Some((time, error_bound(s, k, (h / vy).ceil())))
    }

    fn requirement(&self) -> &'static str {
        "repeating along a step of at most 8 cells (e.g. straight motion at a slope p/q, p, q ≤ 8)"
    }

    fn run(&self, p: &Problem) -> Result<Bands> {
        let s = p
            .stride()
            .ok_or_else(|| Error::Unsupported("lattice: kernel does not repeat along a short step".into()))?;
        let (ow, oh) = (p.out.w, p.out.h);
        // Per band the output, f64, and while a band runs its seed rows (a strip's ring holds
        // only its last v_y rows).
        let cells = (ow * oh) as f64;
        let (el, er) = extension(s.step.0, p.kernel.size().0);
        let seeds = (s.step.1.max(1) as usize).min(oh) as f64 * (ow + el + er) as f64;
        crate::budget::check(
            "engine",
            format!("lattice ({} bands of {ow}×{oh})", p.padded.len()),
            (cells * p.padded.len() as f64 + seeds) * 8.0,
        )?;
        Ok(p.padded
            .map(|pad| along_step(pad, s, p.nonzero_cells(), p.kernel.size(), (ow, oh))))
    }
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
    let (lo, hi) = reach(out.len(), src.len(), shift);
    if hi > lo {
        let from = (lo as i64 + shift) as usize;
        for (o, x) in out[lo..hi].iter_mut().zip(&src[from..from + hi - lo]) {
            *o += w * x;
        }
    }
}

/// Where `add_row(out, src, w, shift)` reads: the cells `[lo, hi)` of `out` (empty when `hi ≤ lo`).
fn reach(out_len: usize, src_len: usize, shift: i64) -> (usize, usize) {
    let lo = (-shift).max(0) as usize;
    let hi = (src_len as i64 - shift).clamp(0, out_len as i64) as usize;
    (lo.min(hi), hi)
}

/// `add_row` of every term `(src, w, shift)` in turn, in one pass where all of them read: each
/// cell's additions are the same, in the same order, as one pass a term (so the results are
/// bit for bit those), but the cell is loaded and stored once instead of once a term (on the
/// 512 px 45° line's four-term difference, one pass instead of four over each row).
fn add_rows(out: &mut [f64], terms: &[(&[f64], f64, i64)]) {
    let (mut lo, mut hi) = (0, out.len());
    for &(src, _, shift) in terms {
        let (a, b) = reach(out.len(), src.len(), shift);
        lo = lo.max(a);
        hi = hi.min(b);
    }
    let fused = match terms.len() {
        1 => fuse::<1>(out, terms, lo, hi),
        2 => fuse::<2>(out, terms, lo, hi),
        3 => fuse::<3>(out, terms, lo, hi),
        4 => fuse::<4>(out, terms, lo, hi),
        5 => fuse::<5>(out, terms, lo, hi),
        6 => fuse::<6>(out, terms, lo, hi),
        7 => fuse::<7>(out, terms, lo, hi),
        8 => fuse::<8>(out, terms, lo, hi),
        _ => false,
    };
    let (lo, hi) = if fused { (lo, hi) } else { (0, 0) };
    // The cells outside the common reach, a term at a time.
    for &(src, w, shift) in terms {
        add_row(&mut out[..lo], src, w, shift);
        let tail = hi as i64;
        add_row(&mut out[hi..], src, w, shift + tail);
    }
}

/// Cells `[lo, hi)` of `out`, which every one of the `N` terms reads, in one pass; `false` (and
/// nothing done) when the range is empty or `N` is not the terms' count.
fn fuse<const N: usize>(out: &mut [f64], terms: &[(&[f64], f64, i64)], lo: usize, hi: usize) -> bool {
    if hi <= lo || terms.len() != N {
        return false;
    }
    let len = hi - lo;
    let srcs: [&[f64]; N] = std::array::from_fn(|t| {
        let (src, _, shift) = terms[t];
        let from = (lo as i64 + shift) as usize;
        &src[from..from + len]
    });
    let ws: [f64; N] = std::array::from_fn(|t| terms[t].1);
    for (k, o) in out[lo..hi].iter_mut().enumerate() {
        let mut v = *o;
        for t in 0..N {
            v += ws[t] * srcs[t][k];
        }
        *o = v;
    }
    true
}

/// Strips of chains run in parallel: `u = v_y·J − v_x·y` is the same at every cell of a chain
/// (`(J, y)` and its predecessor `(J − v_x, y − v_y)`), so a range of `u` holds whole chains and
/// strips never wait on each other. One strip a thread, at most one per `256·v_y` values of `u`,
/// cut to equal work ([`Sweep::cuts`]): wide strips keep each row's sums long and contiguous,
/// which the 512 px 45° line on 1024² ran fastest with (medians of 15 interleaved runs on one
/// thread: 3.8–4.4 ms with one strip, 4.3–5.8 ms with four, 5.7–6.3 ms with nineteen). How many
/// only spreads the work: each chain's arithmetic is the same whatever the partition, so results
/// do not depend on it, nor on the thread count.
fn strips(u_range: i64, vy: i64) -> i64 {
    (u_range / (256 * vy)).clamp(1, rayon::current_num_threads() as i64)
}

/// Cuts `[u0, u1)` into `n` ranges of about equal work: `before(u)`, rising with `u`, is the work
/// of the cells below `u`; each cut is the first `u` past its share (a binary search).
fn balanced(u0: i64, u1: i64, n: i64, before: impl Fn(i64) -> f64) -> Vec<i64> {
    let total = before(u1);
    let mut bounds = vec![u0];
    for k in 1..n {
        let share = total * k as f64 / n as f64;
        let (mut lo, mut hi) = (*bounds.last().expect("u0"), u1);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if before(mid) < share {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        bounds.push(lo);
    }
    bounds.push(u1);
    bounds
}

/// `⌈a / b⌉` for `b > 0`.
fn ceil_div(a: i64, b: i64) -> i64 {
    a.div_euclid(b) + i64::from(a.rem_euclid(b) != 0)
}

/// The output, written by the strips in disjoint pieces.
struct Output(*mut f64);
// SAFETY: the strips write disjoint cells (each cell's `u` lies in one strip).
unsafe impl Sync for Output {}

/// One band's sweep: the padded source, the kernel's non-zeros (for the seeds) and difference,
/// and where the computed cells lie. Computed column `J` is window column `J − el`; it runs
/// over the window and the chains' [`extension`], `w` columns in all.
struct Sweep<'a> {
    pad: &'a Array2<f64>,
    s: &'a Stride,
    nonzeros: &'a [(usize, usize, f64)],
    kernel: (usize, usize),
    out: (usize, usize),
    step: (i64, i64),
    el: i64,
    w: i64,
    /// The seeds: the first `min(v_y, oh)` rows' computed cells, `w` a row ([`Sweep::seeds`]).
    seeds: Vec<f64>,
}

impl Sweep<'_> {
    /// Computed column `J` reads padded column `J + shift(c)` for a kernel column `c`.
    fn shift(&self, c: i64) -> i64 {
        self.kernel.0 as i64 - 1 - c - self.el
    }

    /// The operations of row `y`'s computed cells left of column `x` in a strip: a seed's copy,
    /// or each difference's reads that fall in the padded row, and a copy out of each window
    /// cell.
    fn row_ops(&self, y: i64, x: i64) -> f64 {
        let x = x.clamp(0, self.w);
        let overlap = |a: i64, b: i64| (x.min(b) - a.max(0)).max(0) as f64;
        let copies = overlap(self.el, self.el + self.out.0 as i64);
        if y < self.step.1 {
            // The seeds were summed before the strips ([`Sweep::seeds`]); a strip copies them.
            return copies + x as f64;
        }
        let pw = self.pad.ncols() as i64;
        copies
            + self
                .s
                .diff
                .iter()
                .map(|&(_, dc, _)| overlap(-self.shift(dc), pw - self.shift(dc)))
                .sum::<f64>()
    }

    /// The strips' bounds in `u`: the range over the computed cells (its extremes are at the
    /// corners) cut into [`strips`] of about equal operations ([`balanced`], on at most 64 rows
    /// sampled evenly: the split need only be about even).
    fn cuts(&self) -> Vec<i64> {
        let ((vx, vy), h) = (self.step, self.out.1 as i64);
        let corners = [0, vy * (self.w - 1), -vx * (h - 1), vy * (self.w - 1) - vx * (h - 1)];
        let (u0, u1) = (*corners.iter().min().expect("4"), *corners.iter().max().expect("4") + 1);
        let every = self.out.1.div_ceil(64).max(1);
        balanced(u0, u1, strips(u1 - u0, vy), |u| {
            (0..h)
                .step_by(every)
                .map(|y| self.row_ops(y, ceil_div(u + vx * y, vy)))
                .sum()
        })
    }

    /// The first `v_y` rows' computed cells, each a direct sum of the kernel's non-zeros in
    /// `direct::accumulate`'s order, in parallel over blocks of columns. Summed here and not in
    /// the strips: a long kernel's seeds are a thousand products a cell, all in one or two rows,
    /// and in the strips they were the work of whichever strip held those rows (a 512 px 45°
    /// line on 1024²: one of two strips had twice the other's operations and time). Each cell's
    /// sum is the same however the columns are blocked.
    fn seeds(&self) -> Vec<f64> {
        let (kh, w) = (self.kernel.1 as i64, self.w as usize);
        let rows = self.step.1.min(self.out.1 as i64) as usize;
        let mut seeds = vec![0.0; rows * w];
        const BLOCK: usize = 256;
        seeds.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            row.par_chunks_mut(BLOCK).enumerate().for_each(|(b, cells)| {
                let lo = (b * BLOCK) as i64;
                for &(j, c, wt) in self.nonzeros {
                    let src = self.pad.row((y as i64 + kh - 1 - j as i64) as usize);
                    add_row(
                        cells,
                        src.as_slice().expect("contiguous"),
                        wt,
                        lo + self.shift(c as i64),
                    );
                }
            });
        });
        seeds
    }

    /// The chains with `u` in `[ua, ub)`, row after row, each row's window cells written to
    /// `target`. Row `y`'s cells are `J ∈ [a, a + cols)`, `a = ⌈(ua + v_x·y)/v_y⌉`; a ring of
    /// `v_y` slots holds them, and row `y` finds its predecessors, cell for cell, in row
    /// `y − v_y`'s slot (the same slot), whose columns are exactly `v_x` to the side.
    fn strip(&self, ua: i64, ub: i64, target: &Output) {
        let (kh, (ow, oh), (vx, vy)) = (self.kernel.1 as i64, self.out, self.step);
        let len = ceil_div(ub - ua, vy) as usize;
        let mut ring = vec![0.0; vy as usize * len];
        let mut terms: Vec<(&[f64], f64, i64)> = Vec::with_capacity(self.s.diff.len());
        for y in 0..oh as i64 {
            let a = ceil_div(ua + vx * y, vy);
            let cols = (ceil_div(ub + vx * y, vy) - a) as usize;
            let slot = &mut ring[(y % vy) as usize * len..][..cols];
            // The strip's cells in this row that are computed: [lo, hi) of J.
            let (lo, hi) = (a.max(0), (a + cols as i64).min(self.w));
            if hi <= lo {
                slot.fill(0.0);
                continue;
            }
            let (klo, khi) = ((lo - a) as usize, (hi - a) as usize);
            // Past the extension the chains are exact zeros.
            slot[..klo].fill(0.0);
            slot[khi..].fill(0.0);
            let live = &mut slot[klo..khi];
            let row = |r: i64| self.pad.row(r as usize);
            if y < vy {
                let w = self.w as usize;
                live.copy_from_slice(&self.seeds[y as usize * w..][lo as usize..hi as usize]);
            } else {
                // D ⊛ x, onto the predecessor (D's rows lie within v_y rows above the kernel's).
                terms.clear();
                terms.extend(self.s.diff.iter().map(|&(dr, dc, wt)| {
                    let src = row(y + kh - 1 - dr).to_slice().expect("contiguous");
                    (src, wt, lo + self.shift(dc))
                }));
                add_rows(live, &terms);
            }
            let (xlo, xhi) = (lo.max(self.el), hi.min(self.el + ow as i64));
            if xhi > xlo {
                let from = &slot[(xlo - a) as usize..(xhi - a) as usize];
                // SAFETY: row y's columns [xlo, xhi) − el are this strip's alone (their u lies
                // in [ua, ub)), within the ow·oh cells reserved; each is written once.
                let to = unsafe {
                    std::slice::from_raw_parts_mut(target.0.add(y as usize * ow + (xlo - self.el) as usize), from.len())
                };
                to.copy_from_slice(from);
            }
        }
    }
}

/// One band. Over the window's columns and the chains' [`extension`], every cell of the first
/// `v_y` rows is a seed summed directly with the kernel's non-zeros ([`Sweep::seeds`], first),
/// and every other cell is its predecessor `p − v` (`v_y` rows up; past the extension an exact
/// zero) plus `D ⊛ x`, added in place, in strips of whole chains ([`strips`]) run in parallel.
fn along_step(
    pad: &Array2<f64>,
    s: &Stride,
    nonzeros: &[(usize, usize, f64)],
    kernel: (usize, usize),
    out: (usize, usize),
) -> Array2<f64> {
    let (ow, oh) = out;
    if ow == 0 || oh == 0 {
        return Array2::zeros((oh, ow));
    }
    let step = (s.step.0, s.step.1.max(1));
    let (el, er) = extension(step.0, kernel.0);
    let sweep = Sweep {
        pad,
        s,
        nonzeros,
        kernel,
        out,
        step,
        el: el as i64,
        w: (ow + el + er) as i64,
        seeds: vec![],
    };
    let sweep = Sweep {
        seeds: sweep.seeds(),
        ..sweep
    };
    let mut cells = Vec::<f64>::with_capacity(ow * oh);
    let target = Output(cells.as_mut_ptr());
    sweep
        .cuts()
        .par_windows(2)
        .for_each(|b| sweep.strip(b[0], b[1], &target));
    // SAFETY: the strips' u ranges cover every computed cell, so every window cell was written.
    unsafe { cells.set_len(ow * oh) };
    Array2::from_shape_vec((oh, ow), cells).expect("the shape matches the cells")
}
