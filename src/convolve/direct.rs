//! Dense direct convolution: every kernel cell, zero or not. The f64 reference the other
//! engines are tested against; error per output ≤ γ_K Σ|w| max|x| (K cells).

use super::engine::Engine;
use super::model::{gamma, Calibration, Constant, Costs, KernelFacts, Shape};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::Result;
use ndarray::{Array2, ArrayView2};

/// Dense direct engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Direct;

/// Seconds per output cell and kernel cell summed: `direct` sums every cell, `sparse` the
/// non-zero ones, in one inner loop, hence one constant.
pub const DIRECT: Constant = Constant {
    key: "direct",
    shipped: 9.0e-11,
    unit: "output cell and kernel cell summed (direct and sparse)",
};

impl Engine for Direct {
    fn name(&self) -> &'static str {
        "direct"
    }

    /// `c·B·O·K` seconds (`K` kernel cells); error `γ_K Σ|w|`.
    fn constants(&self) -> &'static [Constant] {
        &[DIRECT]
    }

    fn calibration(&self) -> &'static [Calibration] {
        &[Calibration {
            kernel: "disc:radius=8",
            side: 512,
        }]
    }

    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let cells = (k.size.0 * k.size.1) as f64;
        Some((
            costs.get(&DIRECT) * p.bands as f64 * p.cells() * cells,
            gamma(cells) * k.l1,
        ))
    }

    fn run(&self, p: &Problem) -> Result<Bands> {
        let cells: Vec<(usize, usize, f64)> = p.kernel.weights.indexed_iter().map(|((j, i), &w)| (j, i, w)).collect();
        Ok(p.padded
            .map(|pad| accumulate(pad.view(), &cells, p.kernel.size(), (p.out.w, p.out.h))))
    }
}

/// Valid convolution of one padded band, accumulating `w · shifted row` per kernel cell: the
/// shared inner loop of `direct` and `sparse` (contiguous rows, so it vectorises). Output rows
/// are independent and computed in parallel; each row's sum order is fixed, so results are
/// bit-identical for any thread count.
pub(super) fn accumulate(
    pad: ArrayView2<f64>,
    cells: &[(usize, usize, f64)],
    kernel_size: (usize, usize),
    out_size: (usize, usize),
) -> Array2<f64> {
    use rayon::prelude::*;
    let (kw, kh) = kernel_size;
    let (ow, oh) = out_size;
    let mut out = Array2::<f64>::zeros((oh, ow));
    out.axis_iter_mut(ndarray::Axis(0))
        .into_par_iter()
        .enumerate()
        .for_each(|(oy, mut row)| {
            let orow = row.as_slice_mut().expect("contiguous");
            for &(j, i, w) in cells {
                let src = pad.row(oy + kh - 1 - j);
                let src = &src.as_slice().expect("contiguous")[kw - 1 - i..kw - 1 - i + ow];
                for (o, s) in orow.iter_mut().zip(src) {
                    *o += w * s;
                }
            }
        });
    out
}

/// Every band's convolution summed as a compensated dot product (Ogita, Rump & Oishi's Dot2:
/// TwoProduct by fused multiply-add, TwoSum), each output within `ε|y| + γ_n² Σ|w x|` of the
/// exact sum (`n` the kernel's non-zeros): a reference whose own error is far below every
/// engine's, for *measuring* their errors (the convolution report). A TwoProduct and a TwoSum a
/// term where the sparse sum has one multiply-add, so nothing in the pipeline runs it.
pub fn compensated(p: &Problem) -> Bands {
    use rayon::prelude::*;
    let (kw, kh) = p.kernel.size();
    let (ow, oh) = (p.out.w, p.out.h);
    let cells = p.nonzero_cells();
    p.padded.map(|pad| {
        let mut out = Array2::<f64>::zeros((oh, ow));
        out.axis_iter_mut(ndarray::Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(oy, mut row)| {
                for (ox, o) in row.iter_mut().enumerate() {
                    let (mut s, mut c) = (0.0, 0.0);
                    for &(j, i, w) in cells {
                        let x = pad[[oy + kh - 1 - j, ox + kw - 1 - i]];
                        let prod = w * x;
                        let (t, e) = crate::numeric::two_sum(s, prod);
                        s = t;
                        c += w.mul_add(x, -prod) + e;
                    }
                    *o = s + c;
                }
            });
        out
    })
}
