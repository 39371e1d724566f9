//! Overlap-save: the output window is cut into tiles; each tile's outputs are the valid part of
//! one circular convolution, on a cache-sized `n × m` grid, of the source block they depend on
//! (the tile grown by the kernel), with one kernel spectrum shared by all tiles. For large images
//! with moderate PSFs the transforms stay in a core's L2 and the work is `O(N log B)` instead of
//! `O(N log N)`.
//!
//! Why overlap-save and not overlap-add: every output cell comes from exactly one tile, so tiles
//! write disjoint parts of the output straight from their inverse transforms (no per-tile result
//! arrays, no summing into a shared frame, no ordering between tiles), and the tiles cover the
//! output window, not the padded source (1024² ⊛ 65²: 16 tiles of 324² instead of 25). Each
//! thread convolves whole tiles in its own buffers, sequentially, so a tile's spectrum never
//! leaves that core's cache and no parallel set-up is paid per tile.

use super::engine::Engine;
use super::fft::{fft_size, relative, Cells, Convolver, Real};
use super::model::{
    convolution_units, nlogn, spectrum_units, Calibration, Constant, Costs, KernelFacts, Precision, Shape, EPS32, EPS64,
};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::Result;
use crate::spectrum::{fft_convolution_bound, Norms};
use ndarray::{s, Array2};
use rayon::prelude::*;

/// Overlap-save engine, in f64 or f32 transforms.
#[derive(Debug, Clone, Copy)]
pub struct OverlapSave {
    /// Transform side of a tile; 0 picks [`OverlapSave::side_for`]'s default.
    pub side: usize,
    /// Transform precision.
    pub precision: Precision,
}

impl OverlapSave {
    /// f64 tiles sized for the kernel (`side = 0`).
    pub const AUTO: OverlapSave = OverlapSave {
        side: 0,
        precision: Precision::F64,
    };
    /// f32 tiles sized for the kernel.
    pub(crate) const AUTO32: OverlapSave = OverlapSave {
        side: 0,
        precision: Precision::F32,
    };

    /// Transform side `s` (rows and columns) of a tile for a kernel of `(kw, kh)` on `bands`
    /// bands of an `(ow, oh)` output window. The least side is the smallest `2^a 3^b` at least
    /// `max(256, 2k) + k − 1` (`k` the kernel's longer side), so a tile keeps at least half of
    /// its grid as output and its f64 half spectrum (8·s² bytes, 0.84 MB at 324²) stays in a
    /// core's L2 for kernels up to about 64 px. Among the `2^a 3^b` sides from there to the
    /// largest whose half spectrum fits [`TILE_CACHE`] (or to twice the least, when even that
    /// does not fit), the one with the fewest transform operations (transforms' worth of work
    /// × `s² log₂ s²`, as in the estimate) is taken: tiles that just miss the window's edge
    /// cost a whole extra row of tiles (a 161 px kernel on 1024²: sixteen 486² tiles against
    /// nine 512² ones; a 223 px kernel: four 768² tiles against one 1296²). Larger tiles are
    /// not taken past the cache budget on the count alone: tiles whose spectra leave the cache
    /// cost more per operation than the count says (`reports/convolution.md`). The side does not
    /// depend on the thread count, so neither do the results.
    pub fn side_for(&self, kw: usize, kh: usize, out: (usize, usize), bands: usize) -> usize {
        let k = kw.max(kh);
        if self.side > 0 {
            return self.side.max(k);
        }
        let least = fft_size((2 * k).max(256) + k - 1);
        let spectrum = |s: usize| (s * s * self.precision.bytes()) as f64;
        let most = if spectrum(least) <= TILE_CACHE {
            (TILE_CACHE / self.precision.bytes() as f64).sqrt() as usize
        } else {
            2 * least
        };
        let work = |s: usize| units((s, s), (kw, kh), out, bands) * nlogn(s, s);
        let mut best = least;
        let mut s = fft_size(least + 1);
        while s <= most {
            if work(s) < work(best) {
                best = s;
            }
            s = fft_size(s + 1);
        }
        best
    }

    /// The tile grid `(n, m)` and the output tile `(rows, columns)` each grid yields.
    fn tiling(&self, kw: usize, kh: usize, out: (usize, usize), bands: usize) -> ((usize, usize), (usize, usize)) {
        let s = self.side_for(kw, kh, out, bands);
        ((s, s), (s + 1 - kh, s + 1 - kw))
    }
}

/// Bytes of a tile's half spectrum (about `s²` reals) that stay in a core's L2 beside the
/// transforms' other buffers (2 MB L2 on the development machine).
pub const TILE_CACHE: f64 = 1.5e6;

/// Transforms' worth of work on `(n, m)` grids for a `(kw, kh)` kernel and `bands` bands of an
/// `(ow, oh)` window: per tile a forward transform of the rows its source block holds and an
/// inverse one of the rows it keeps (`model::convolution_units`: the tiles along the bottom edge
/// hold fewer), and one kernel spectrum (`model::spectrum_units`).
fn units(grid: (usize, usize), kernel: (usize, usize), out: (usize, usize), bands: usize) -> f64 {
    let ((n, m), (kw, kh), (ow, oh)) = (grid, kernel, out);
    let (bh, bw) = (n + 1 - kh, m + 1 - kw);
    let padded = oh + kh - 1;
    let row_of_tiles: f64 = (0..oh)
        .step_by(bh)
        .map(|y| convolution_units(n, padded - y, bh.min(oh - y)))
        .sum();
    bands as f64 * ow.div_ceil(bw) as f64 * row_of_tiles + spectrum_units(n, kh)
}

/// Seconds per `nm log₂(nm)` of an f64 overlap-save tile transform.
pub const OVERLAP_SAVE: Constant = Constant {
    key: "overlap-save",
    shipped: 1.41e-10,
    unit: "nm log2(nm) of an f64 tile transform",
};

/// Seconds per `nm log₂(nm)` of an f32 overlap-save tile transform.
pub const OVERLAP_SAVE32: Constant = Constant {
    key: "overlap-save32",
    shipped: 9.5e-11,
    unit: "nm log2(nm) of an f32 tile transform",
};

impl Engine for OverlapSave {
    fn name(&self) -> &'static str {
        match self.precision {
            Precision::F64 => "overlap-save",
            Precision::F32 => "overlap-save32",
        }
    }

    /// `c·U·nm log₂ nm` seconds on `n × m` tile grids, `U` the transforms' worth of work of
    /// every band's tiles and the kernel's spectrum; error the derived FFT bound of one tile's
    /// transform (THEORY §7.2; a tile's source block has norms at most the source's and at most
    /// those of `n·m` cells at the source's peak, and each output cell comes from exactly one
    /// tile), in the transforms' precision.
    fn constants(&self) -> &'static [Constant] {
        match self.precision {
            Precision::F64 => &[OVERLAP_SAVE],
            Precision::F32 => &[OVERLAP_SAVE32],
        }
    }

    fn calibration(&self) -> &'static [Calibration] {
        &[Calibration {
            kernel: "disc:radius=8",
            side: 512,
        }]
    }

    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (kw, kh) = k.size;
        let ((n, m), _) = self.tiling(kw, kh, p.out, p.bands);
        let (c, u, rounded) = match self.precision {
            Precision::F64 => (costs.get(&OVERLAP_SAVE), EPS64, false),
            Precision::F32 => (costs.get(&OVERLAP_SAVE32), EPS32, true),
        };
        let time = c * units((n, m), (kw, kh), p.out, p.bands) * nlogn(n, m);
        // A tile's source block holds at most n·m of the source's cells, none above its peak.
        let cells = (n * m) as f64;
        let block = Norms {
            peak: p.source.peak,
            l1: p.source.l1.min(p.source.peak * cells),
            l2: p.source.l2.min(p.source.peak * cells.sqrt()),
        };
        let tile = fft_convolution_bound(n * m, u, block, k.l1, k.l2, rounded);
        Some((time, relative(tile, p)))
    }

    fn run(&self, p: &Problem) -> Result<Bands> {
        match self.precision {
            Precision::F64 => self.run_typed::<f64>(p),
            Precision::F32 => self.run_typed::<f32>(p),
        }
    }
}

impl OverlapSave {
    /// Every band's tiles, in parallel, in transforms of type `T`.
    fn run_typed<T: Real>(&self, p: &Problem) -> Result<Bands> {
        let (kw, kh) = p.kernel.size();
        let (oh, ow) = (p.out.h, p.out.w);
        let ((n, m), (bh, bw)) = self.tiling(kw, kh, (ow, oh), p.padded.len());
        let tiles: Vec<(usize, usize, usize)> = (0..p.padded.len())
            .flat_map(|band| {
                (0..oh)
                    .step_by(bh)
                    .flat_map(move |y| (0..ow).step_by(bw).map(move |x| (band, y, x)))
            })
            .collect();
        // With fewer tiles than threads, a thread a tile would leave threads idle: the tiles
        // then run one after another, each transform's passes in parallel
        // ([`Convolver::apply_window`], the full-frame engine's path, whose per-row and
        // per-column arithmetic is the same, so the results are too).
        let threads = rayon::current_num_threads().max(1);
        let few = tiles.len() < threads;
        // Memory: the outputs, the kernel's spectrum (a T a grid cell: `m/2 + 1` complex values
        // a row), and one workspace per thread (the same spectrum plus a group of rows and
        // scratch, within 1.2 T a cell) or, with few tiles, one tile's parallel buffers (3 T a
        // cell, as the fft engine's), checked before any of it is allocated.
        let cells = (n * m) as f64;
        let t = std::mem::size_of::<T>() as f64;
        let working = if few {
            3.0
        } else {
            threads.min(tiles.len()) as f64 * 1.2
        };
        crate::budget::check(
            "engine",
            format!("{} ({} tiles of {n}×{m})", self.name(), tiles.len()),
            (p.padded.len() * oh * ow) as f64 * 8.0 + cells * t * (1.0 + working),
        )?;
        let conv = Convolver::<T>::new(&p.kernel.weights, n, m);
        let scale = conv.scale();
        let mut outputs: Vec<Vec<f64>> = p.padded.iter().map(|_| Vec::with_capacity(oh * ow)).collect();
        let targets: Vec<Cells<f64>> = outputs.iter_mut().map(|o| Cells(o.as_mut_ptr())).collect();
        // A tile's source block and the grid rows and columns it keeps: output rows `y .. y + th`
        // and columns `x .. x + tw` are the grid's rows `kh − 1 …` and columns `kw − 1 …` of the
        // block's circular convolution (the block starts at the same corner of the padded source).
        let window = |&(band, y, x): &(usize, usize, usize)| {
            let (th, tw) = (bh.min(oh - y), bw.min(ow - x));
            let pad = &p.padded[band];
            let block = pad.slice(s![y..(y + n).min(pad.nrows()), x..(x + m).min(pad.ncols())]);
            (block, kh - 1..kh - 1 + th, kw - 1..kw - 1 + tw)
        };
        // The output cells of a tile's kept row `i` (output row `y + i`, columns `x .. x + len`).
        let dst = |(band, y, x): (usize, usize, usize), i: usize, len: usize| {
            // SAFETY: callers pass `i < th ≤ oh − y` and `len = tw ≤ ow − x` (a kept row of the
            // tile), so the cells are below `oh·ow`, the capacity; the tiles of a band partition
            // its output window, so no other task writes these cells.
            unsafe { targets[band].row((y + i) * ow + x, len) }
        };
        if few {
            for tile in &tiles {
                let (block, rows, cols) = window(tile);
                let r = conv.apply_window(block, rows, cols);
                for (i, row) in r.rows().into_iter().enumerate() {
                    for (o, v) in dst(*tile, i, row.len()).iter_mut().zip(row) {
                        o.write(*v);
                    }
                }
            }
        } else {
            tiles.par_iter().for_each_init(
                || conv.workspace(),
                |ws, tile| {
                    let (block, rows, cols) = window(tile);
                    conv.tile(block, rows, cols, ws, |i, row| {
                        for (o, v) in dst(*tile, i, row.len()).iter_mut().zip(row) {
                            o.write(v.as_f64() * scale);
                        }
                    });
                },
            );
        }
        Ok(Bands::of(
            outputs
                .into_iter()
                .map(|mut o| {
                    // SAFETY: the band's tiles cover every cell of its `oh × ow` window, each
                    // wrote all of its cells, and the parallel loop has returned.
                    unsafe { o.set_len(oh * ow) };
                    Array2::from_shape_vec((oh, ow), o).expect("the shape matches the cells")
                })
                .collect(),
        ))
    }
}
