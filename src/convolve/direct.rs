//! Dense direct convolution: every kernel cell, zero or not. The f64 reference the other
//! engines are tested against; error per output ≤ γ_K Σ|w| max|x| (K cells).

use super::{accumulate, Engine, Kernel, Problem};
use crate::error::Result;
use ndarray::Array2;

/// Dense direct engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Direct;

impl Engine for Direct {
    fn name(&self) -> &'static str {
        "direct"
    }

    fn supports(&self, _: &Kernel) -> bool {
        true
    }

    fn run(&self, p: &Problem) -> Result<Vec<Array2<f64>>> {
        let cells: Vec<(usize, usize, f64)> = p.kernel.weights.indexed_iter().map(|((j, i), &w)| (j, i, w)).collect();
        Ok(p.padded
            .iter()
            .map(|pad| accumulate(pad.view(), &cells, p.kernel.size(), (p.out.w, p.out.h)))
            .collect())
    }
}
