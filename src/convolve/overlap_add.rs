//! Overlap-add: the padded source is cut into `block × block` tiles; each tile's full linear
//! convolution with the kernel is computed by an FFT of size `fast(block + k − 1)` (one kernel
//! spectrum shared by all tiles) and added into the output at the tile's offset. For large images
//! with moderate PSFs the transforms stay small (cache-resident) and the work is `O(N log B)`
//! instead of `O(N log N)`. Tiles are computed in parallel and added in a fixed order.

use super::fft::fft_size as fast_size;
use super::fft::Convolver;
use super::{Engine, Kernel, Problem};
use crate::error::Result;
use ndarray::{s, Array2};
use rayon::prelude::*;

/// Overlap-add engine (f64).
#[derive(Debug, Clone, Copy, Default)]
pub struct OverlapAdd {
    /// Tile side; 0 picks `max(256, 2 × kernel side)` rounded to a fast size.
    pub block: usize,
}

impl OverlapAdd {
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

    fn supports(&self, _: &Kernel) -> bool {
        true
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let (kw, kh) = p.kernel.size();
        let b = self.block_for(kw, kh);
        let (n, m) = (fast_size(b + kh - 1), fast_size(b + kw - 1));
        let conv = Convolver::<f64>::new(&p.kernel.weights, n, m);
        Ok(p.padded
            .iter()
            .map(|pad| {
                let (ph, pw) = pad.dim();
                let tiles: Vec<(usize, usize)> = (0..ph)
                    .step_by(b)
                    .flat_map(|y| (0..pw).step_by(b).map(move |x| (y, x)))
                    .collect();
                let results: Vec<Array2<f64>> = tiles
                    .par_iter()
                    .map(|&(y, x)| {
                        let tile = pad.slice(s![y..(y + b).min(ph), x..(x + b).min(pw)]);
                        conv.apply(tile)
                    })
                    .collect();
                // Full linear convolution of the window, then its valid part.
                let mut full = Array2::<f64>::zeros((ph + kh - 1, pw + kw - 1));
                for (&(y, x), r) in tiles.iter().zip(&results) {
                    let th = ((y + b).min(ph) - y) + kh - 1;
                    let tw = ((x + b).min(pw) - x) + kw - 1;
                    let mut dst = full.slice_mut(s![y..y + th, x..x + tw]);
                    dst += &r.slice(s![..th, ..tw]);
                }
                full.slice(s![kh - 1..kh - 1 + p.out.h, kw - 1..kw - 1 + p.out.w])
                    .to_owned()
            })
            .collect())
    }
}
