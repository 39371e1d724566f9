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
use super::model::{nlogn, Costs, KernelFacts, Precision, Shape, EPS32, EPS64};
use super::problem::Problem;
use crate::error::Result;
use crate::spectrum::fft_convolution_bound;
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
    pub const AUTO32: OverlapSave = OverlapSave {
        side: 0,
        precision: Precision::F32,
    };

    /// Transform side `s` (rows and columns) of a tile for a kernel of `(kw, kh)`: the
    /// smallest `2^a 3^b` at least `max(256, 2k) + k − 1` (`k` the kernel's longer side), so a
    /// tile keeps at least half of its grid as output and its f64 half spectrum (8·s² bytes,
    /// 0.84 MB at 324²) stays in a core's L2 for kernels up to about 64 px.
    pub fn side_for(&self, kw: usize, kh: usize) -> usize {
        if self.side > 0 {
            self.side.max(kw.max(kh))
        } else {
            let k = kw.max(kh);
            fft_size((2 * k).max(256) + k - 1)
        }
    }

    /// The tile grid `(n, m)` and the output tile `(rows, columns)` each grid yields.
    fn tiling(&self, kw: usize, kh: usize) -> ((usize, usize), (usize, usize)) {
        let s = self.side_for(kw, kh);
        ((s, s), (s + 1 - kh, s + 1 - kw))
    }
}

impl Engine for OverlapSave {
    fn name(&self) -> &'static str {
        match self.precision {
            Precision::F64 => "overlap-save",
            Precision::F32 => "overlap-save32",
        }
    }

    /// `c·(2B·T + 1)·nm log₂ nm` seconds for `T` tiles on an `n × m` grid (forward and inverse
    /// per tile and band, one kernel spectrum); error the derived FFT bound of one tile's
    /// transform (THEORY §7.2; a tile's source block has norms at most the source's, and each
    /// output cell comes from exactly one tile), in the transforms' precision.
    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (kw, kh) = k.size;
        let ((n, m), (bh, bw)) = self.tiling(kw, kh);
        let (ow, oh) = p.out;
        let tiles = (oh.div_ceil(bh) * ow.div_ceil(bw)) as f64;
        let (c, u, rounded) = match self.precision {
            Precision::F64 => (costs.overlap_save, EPS64, false),
            Precision::F32 => (costs.overlap_save32, EPS32, true),
        };
        let time = c * (2.0 * p.bands as f64 * tiles + 1.0) * nlogn(n, m);
        let tile = fft_convolution_bound(n * m, u, p.source, k.l1, k.l2, rounded);
        Some((time, relative(tile, p)))
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        match self.precision {
            Precision::F64 => self.run_typed::<f64>(p),
            Precision::F32 => self.run_typed::<f32>(p),
        }
    }
}

impl OverlapSave {
    /// Every band's tiles, in parallel, in transforms of type `T`.
    fn run_typed<T: Real>(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let (kw, kh) = p.kernel.size();
        let ((n, m), (bh, bw)) = self.tiling(kw, kh);
        let (oh, ow) = (p.out.h, p.out.w);
        let tiles: Vec<(usize, usize, usize)> = (0..p.padded.len())
            .flat_map(|band| {
                (0..oh)
                    .step_by(bh)
                    .flat_map(move |y| (0..ow).step_by(bw).map(move |x| (band, y, x)))
            })
            .collect();
        // Memory: the outputs, the kernel's spectrum (a T a grid cell: `m/2 + 1` complex values
        // a row) and one workspace per thread (the same spectrum plus a group of rows and
        // scratch, within 1.2 T a cell), checked before any of it is allocated.
        let threads = rayon::current_num_threads().max(1).min(tiles.len().max(1));
        let cells = (n * m) as f64;
        let t = std::mem::size_of::<T>() as f64;
        crate::budget::check(
            "engine",
            format!("{} ({} tiles of {n}×{m})", self.name(), tiles.len()),
            (p.padded.len() * oh * ow) as f64 * 8.0 + cells * t + threads as f64 * cells * 1.2 * t,
        )?;
        let conv = Convolver::<T>::new(&p.kernel.weights, n, m);
        let scale = conv.scale();
        let mut outputs: Vec<Vec<f64>> = p.padded.iter().map(|_| Vec::with_capacity(oh * ow)).collect();
        let targets: Vec<Cells<f64>> = outputs.iter_mut().map(|o| Cells(o.as_mut_ptr())).collect();
        tiles.par_iter().for_each_init(
            || conv.workspace(),
            |ws, &(band, y, x)| {
                // Output rows `y .. y + th` and columns `x .. x + tw` are the grid's rows
                // `kh − 1 …` and columns `kw − 1 …` of the source block's circular convolution:
                // the block starts at the same corner of the padded source.
                let (th, tw) = (bh.min(oh - y), bw.min(ow - x));
                let pad = &p.padded[band];
                let block = pad.slice(s![y..(y + n).min(pad.nrows()), x..(x + m).min(pad.ncols())]);
                let out = targets[band];
                conv.tile(block, kh - 1..kh - 1 + th, kw - 1..kw - 1 + tw, ws, |i, row| {
                    for (c, v) in row.iter().enumerate() {
                        // SAFETY: `(y + i)·ow + x + c < oh·ow`, the capacity (`i < th ≤ oh − y`,
                        // `c < tw ≤ ow − x`); the tiles of a band partition its output window,
                        // so no other task writes this cell.
                        unsafe { out.write((y + i) * ow + x + c, v.as_f64() * scale) };
                    }
                });
            },
        );
        Ok(outputs
            .into_iter()
            .map(|mut o| {
                // SAFETY: the band's tiles cover every cell of its `oh × ow` window, each wrote
                // all of its cells, and the parallel loop has returned.
                unsafe { o.set_len(oh * ow) };
                Array2::from_shape_vec((oh, ow), o).expect("the shape matches the cells")
            })
            .collect())
    }
}
