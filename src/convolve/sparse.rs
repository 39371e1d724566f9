//! Direct convolution over the non-zero weights only: motion PSFs are thin curves, so the cost
//! grows with the path length, not the bounding box's area. Same error as `direct` (fewer terms).

use super::direct::{accumulate, DIRECT};
use super::engine::Engine;
use super::model::{gamma, Costs, KernelFacts, Shape};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::Result;

/// Sparse direct engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Sparse;

impl Engine for Sparse {
    fn name(&self) -> &'static str {
        "sparse"
    }

    /// `c·B·O·nnz` seconds (the same inner loop and constant as `direct`); error `γ_nnz Σ|w|`.
    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let nnz = k.nonzeros as f64;
        Some((costs.get(&DIRECT) * p.bands as f64 * p.cells() * nnz, gamma(nnz) * k.l1))
    }

    fn run(&self, p: &Problem) -> Result<Bands> {
        Ok(p.padded
            .map(|pad| accumulate(pad.view(), p.nonzero_cells(), p.kernel.size(), (p.out.w, p.out.h))))
    }
}
