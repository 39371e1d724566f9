//! Dense direct convolution: every kernel cell, zero or not. The f64 reference the other
//! engines are tested against; error per output ≤ γ_K Σ|w| max|x| (K cells).

use super::planner::{gamma, Costs, KernelFacts, Shape};
use super::{accumulate, Engine, Problem};
use crate::error::Result;
use ndarray::Array2;

/// Dense direct engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Direct;

impl Engine for Direct {
    fn name(&self) -> &'static str {
        "direct"
    }

    /// `c·B·O·K` seconds (`K` kernel cells); error `γ_K Σ|w|`.
    fn estimate(&self, p: &Shape, k: &KernelFacts, costs: &Costs) -> Option<(f64, f64)> {
        let cells = (k.size.0 * k.size.1) as f64;
        Some((costs.direct * p.bands as f64 * p.cells() * cells, gamma(cells) * k.l1))
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let cells: Vec<(usize, usize, f64)> = p.kernel.weights.indexed_iter().map(|((j, i), &w)| (j, i, w)).collect();
        Ok(p.padded
            .iter()
            .map(|pad| accumulate(pad.view(), &cells, p.kernel.size(), (p.out.w, p.out.h)))
            .collect())
    }
}
