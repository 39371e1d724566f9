//! Rank-1 kernels (`w = c rᵀ`, e.g. axis-aligned motion, boxes) as two 1D passes: cost per
//! output `kw + kh` instead of `kw·kh`. Rank 1 is detected from the weights, not declared: the
//! factorisation is accepted when its residual is below `1e-12 Σ|w|`, and that residual is part
//! of the error model. Each pass is `direct`'s blocked, vectorised row sum (the same order as a
//! pass per weight, so the same bits).

use super::direct::accumulate_row;
use super::engine::Engine;
use super::kernel::rank1;
use super::model::{gamma, Calibration, Constant, Costs, KernelFacts, Shape};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::{Error, Result};
use ndarray::Array2;
use rayon::prelude::*;

/// Separable engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Separable;

/// Seconds per cell of each 1-D pass.
pub const SEPARABLE: Constant = Constant {
    key: "separable",
    shipped: 5.5e-11,
    unit: "cell of each 1-D pass",
};

impl Engine for Separable {
    fn name(&self) -> &'static str {
        "separable"
    }

    /// Rank 1 only: `c·B·(P_h·O_w·nnz_r + O·nnz_c)` seconds (`P_h` padded rows); error
    /// `γ_{kw+kh} Σ|w|` plus the rank-1 residual.
    fn constants(&self) -> &'static [Constant] {
        &[SEPARABLE]
    }

    fn calibration(&self) -> &'static [Calibration] {
        &[Calibration {
            kernel: "uniform:length=64",
            side: 512,
        }]
    }

    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let (nr, nc, res) = k.rank1?;
        let (_, ph) = p.padded(k.size);
        let time = costs.get(&SEPARABLE) * p.bands as f64 * ((ph * p.out.0) as f64 * nr as f64 + p.cells() * nc as f64);
        Some((time, gamma((k.size.0 + k.size.1) as f64) * k.l1 + res))
    }

    fn requirement(&self) -> &'static str {
        "rank 1"
    }

    fn run(&self, p: &Problem) -> Result<Bands> {
        let (_, _, res) = rank1(&p.kernel);
        if res > 1e-12 * p.kernel.l1().max(f64::MIN_POSITIVE) {
            return Err(Error::Unsupported("separable: kernel is not rank 1".into()));
        }
        let (c, r, _) = rank1(&p.kernel);
        let (kw, kh) = p.kernel.size();
        let (ow, oh) = (p.out.w, p.out.h);
        Ok(p.padded.map(|pad| {
            // Horizontal pass over every padded row, then vertical.
            let ph = pad.nrows();
            let mut tmp = Array2::<f64>::zeros((ph, ow));
            tmp.axis_iter_mut(ndarray::Axis(0))
                .into_par_iter()
                .enumerate()
                .for_each(|(py, mut row)| {
                    let src = pad.row(py).to_slice().expect("contiguous");
                    let terms: Vec<(&[f64], f64)> = r
                        .iter()
                        .enumerate()
                        .filter(|t| *t.1 != 0.0)
                        .map(|(i, &wi)| (&src[kw - 1 - i..kw - 1 - i + ow], wi))
                        .collect();
                    accumulate_row(row.as_slice_mut().expect("contiguous"), &terms);
                });
            let mut out = Array2::<f64>::zeros((oh, ow));
            out.axis_iter_mut(ndarray::Axis(0))
                .into_par_iter()
                .enumerate()
                .for_each(|(oy, mut row)| {
                    let terms: Vec<(&[f64], f64)> = c
                        .iter()
                        .enumerate()
                        .filter(|t| *t.1 != 0.0)
                        .map(|(j, &cj)| (tmp.row(oy + kh - 1 - j).to_slice().expect("contiguous"), cj))
                        .collect();
                    accumulate_row(row.as_slice_mut().expect("contiguous"), &terms);
                });
            out
        }))
    }
}
