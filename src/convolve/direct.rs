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
    shipped: 4.4e-11,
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

/// Valid convolution of one padded band: the shared inner loop of `direct` and `sparse`. Output
/// rows are independent and computed in parallel; every output sums its kernel cells in the
/// cells' order from zero, one multiply and one add a cell (no fused multiply-add), so results
/// are bit-identical for any thread count and any instruction set.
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
            let terms: Vec<(&[f64], f64)> = cells
                .iter()
                .map(|&(j, i, w)| {
                    let src = pad.row(oy + kh - 1 - j).to_slice().expect("contiguous");
                    (&src[kw - 1 - i..kw - 1 - i + ow], w)
                })
                .collect();
            accumulate_row(orow, &terms);
        });
    out
}

/// Outputs a block holds in registers while every kernel cell is added to them: 32 f64, eight
/// AVX2 registers (independent sums, so the adds' latency overlaps), four AVX-512 ones. Each
/// cell then costs one load, one multiply and one add per output, where a pass of the whole row
/// per cell had cost two loads and a store. Measured on this project's 2-core AVX2 machine, one
/// thread (`convolution peers-time case NAME ENGINE 1`): 16 outputs 0.45 s on the 64² disc
/// (direct), 32 outputs 0.37 s, 64 outputs (spilling) 0.46–0.57 s.
const BLOCK: usize = 32;

/// `out[x] = Σ_k w_k · src_k[x]` in the terms' order, with the widest vector instructions the
/// machine has (chosen at run time: the binary is built for the baseline x86-64; `std`'s
/// feature detection, no crate needed for one function compiled three ways).
pub(super) fn accumulate_row(out: &mut [f64], terms: &[(&[f64], f64)]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, checked on the line above.
            return unsafe { accumulate_row_avx512(out, terms) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked on the line above.
            return unsafe { accumulate_row_avx2(out, terms) };
        }
    }
    accumulate_blocks(out, terms)
}

/// [`accumulate_blocks`] compiled for AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn accumulate_row_avx512(out: &mut [f64], terms: &[(&[f64], f64)]) {
    accumulate_blocks(out, terms)
}

/// [`accumulate_blocks`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn accumulate_row_avx2(out: &mut [f64], terms: &[(&[f64], f64)]) {
    accumulate_blocks(out, terms)
}

/// The blocked sum, written so that the compiler vectorises the block (a fixed-size array
/// updated lane by lane); the last `len % BLOCK` outputs one by one, in the same order.
#[inline(always)]
fn accumulate_blocks(out: &mut [f64], terms: &[(&[f64], f64)]) {
    let full = out.len() / BLOCK * BLOCK;
    for x0 in (0..full).step_by(BLOCK) {
        let mut acc = [0.0f64; BLOCK];
        for &(src, w) in terms {
            let s: &[f64; BLOCK] = src[x0..x0 + BLOCK].try_into().expect("a block");
            for l in 0..BLOCK {
                acc[l] += w * s[l];
            }
        }
        out[x0..x0 + BLOCK].copy_from_slice(&acc);
    }
    for (x, o) in out.iter_mut().enumerate().skip(full) {
        let mut a = 0.0;
        for &(src, w) in terms {
            a += w * src[x];
        }
        *o = a;
    }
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
