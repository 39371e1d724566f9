//! Overlap-add: the padded source is cut into `block × block` tiles; each tile's full linear
//! convolution with the kernel is computed by an FFT of size `fast(block + k − 1)` (one kernel
//! spectrum shared by all tiles) and added into the output at the tile's offset. For large images
//! with moderate PSFs the transforms stay small (cache-resident) and the work is `O(N log B)`
//! instead of `O(N log N)`. Tiles are computed in parallel and added in a fixed order.

use super::engine::Engine;
use super::fft::fft_size as fast_size;
use super::fft::relative;
use super::fft::Convolver;
use super::model::{nlogn, Costs, KernelFacts, Shape, EPS64};
use super::problem::Problem;
use crate::error::Result;
use crate::spectrum::fft_convolution_bound;
use ndarray::{s, Array2};
use rayon::prelude::*;

/// Overlap-add engine (f64).
#[derive(Debug, Clone, Copy, Default)]
pub struct OverlapAdd {
    /// Tile side; 0 picks `max(256, 2 × kernel side)` rounded to a fast size.
    pub block: usize,
}

impl OverlapAdd {
    /// Tiles sized for the kernel (`block = 0`).
    pub const AUTO: OverlapAdd = OverlapAdd { block: 0 };

    /// Tile side used for a kernel of `(kw, kh)`.
    pub fn block_for(&self, kw: usize, kh: usize) -> usize {
        if self.block > 0 {
            self.block
        } else {
            let k = kw.max(kh);
            fast_size((2 * k).max(256) + k - 1) + 1 - k
        }
    }
}

impl Engine for OverlapAdd {
    fn name(&self) -> &'static str {
        "overlap-add"
    }

    /// `c·(2B·T + 1)·N_b log₂ N_b` seconds for `T` tiles of fast size `N_b`; error the derived
    /// FFT bound of one tile's transform (the tile's norms are at most the source's) times the
    /// number of tiles whose outputs overlap at a pixel.
    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (kw, kh) = k.size;
        let (pw, ph) = p.padded(k.size);
        let block = self.block_for(kw, kh);
        let (bn, bm) = (fast_size(block + kh - 1), fast_size(block + kw - 1));
        let tiles = (ph.div_ceil(block) * pw.div_ceil(block)) as f64;
        let time = costs.overlap_add * (2.0 * p.bands as f64 * tiles + 1.0) * nlogn(bn, bm);
        let overlapping = ((kh - 1).div_ceil(block) + 1) * ((kw - 1).div_ceil(block) + 1);
        let tile = fft_convolution_bound(bn * bm, EPS64, p.source, k.l1, k.l2, false);
        Some((time, relative(overlapping as f64 * tile, p)))
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let (kw, kh) = p.kernel.size();
        let b = self.block_for(kw, kh);
        let (n, m) = (fast_size(b + kh - 1), fast_size(b + kw - 1));
        // Tiles are transformed a batch at a time (one per thread) and added into the output
        // as each batch ends, so memory is the output, the kernel's spectrum and one batch of
        // tile results and transforms (about 24 bytes a tile cell), checked before any of it.
        let batch = rayon::current_num_threads().max(1);
        let (ph0, pw0) = p.padded.first().map_or((0, 0), |a| a.dim());
        let tiles_per_band = ph0.div_ceil(b) * pw0.div_ceil(b);
        let cells = (n * m) as f64;
        let out_cells = (p.out.w * p.out.h) as f64;
        crate::budget::check(
            "engine",
            format!("overlap-add ({} tiles of {n}×{m})", tiles_per_band * p.padded.len()),
            out_cells * 16.0 + cells * 16.0 + batch.min(tiles_per_band) as f64 * cells * 24.0,
        )?;
        let conv = Convolver::<f64>::new(&p.kernel.weights, n, m);
        Ok(p.padded
            .iter()
            .map(|pad| {
                let (ph, pw) = pad.dim();
                let tiles: Vec<(usize, usize)> = (0..ph)
                    .step_by(b)
                    .flat_map(|y| (0..pw).step_by(b).map(move |x| (y, x)))
                    .collect();
                // Each tile's full linear convolution, clipped to the output window (rows
                // `kh − 1 …` and columns `kw − 1 …` of the window's full convolution): only the
                // kept rows are transformed back, and they are added straight into the output.
                let (oh, ow) = (p.out.h, p.out.w);
                let mut out = Array2::<f64>::zeros((oh, ow));
                let clip = |start: usize, len: usize, origin: usize, keep: usize| {
                    let lo = start.max(origin);
                    let hi = (start + len).min(origin + keep);
                    (lo - start)..hi.max(lo) - start
                };
                for group in tiles.chunks(batch) {
                    let results: Vec<(usize, usize, Array2<f64>)> = group
                        .par_iter()
                        .map(|&(y, x)| {
                            let tile = pad.slice(s![y..(y + b).min(ph), x..(x + b).min(pw)]);
                            // The tile's full linear convolution: its size grown by the kernel.
                            let (th, tw) = (tile.nrows() + kh - 1, tile.ncols() + kw - 1);
                            let rows = clip(y, th, kh - 1, oh);
                            let cols = clip(x, tw, kw - 1, ow);
                            let (r0, c0) = (y + rows.start + 1 - kh, x + cols.start + 1 - kw);
                            (r0, c0, conv.apply_window(tile, rows, cols))
                        })
                        .collect();
                    for (r0, c0, r) in &results {
                        let (rh, rw) = r.dim();
                        let mut dst = out.slice_mut(s![*r0..r0 + rh, *c0..c0 + rw]);
                        dst += r;
                    }
                }
                out
            })
            .collect())
    }
}
