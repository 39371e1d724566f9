//! The one trait every convolution engine implements: run a problem, and predict its own time
//! and error so the planner needs nothing engine-specific.

use super::kernel::Kernel;
use super::model::{Calibration, Constant, Costs, KernelFacts, Shape};
use super::problem::Problem;
use crate::bands::Bands;
use crate::error::Result;

/// A convolution engine: computes, for every band, the valid convolution of `padded` with the
/// kernel (an `out.h × out.w` window), and predicts its own time and error, so the planner needs
/// nothing engine-specific. Its time constants and their calibration problems live with it
/// ([`Engine::constants`], [`Engine::calibration`]), so adding an engine is its file (with its
/// `mod` line) and one line in [`super::ENGINES`]; neither the planner, nor [`Costs`], nor the
/// calibration changes.
pub trait Engine: Send + Sync {
    /// Short name, as used on the command line.
    fn name(&self) -> &'static str;
    /// Predicted `(seconds, max error relative to the source's peak)` for `problem` under the
    /// time constants `costs`, before the base cost every engine pays; `None` if the engine
    /// cannot run this kernel.
    fn estimate(&self, problem: &Shape, kernel: &KernelFacts, costs: &Costs) -> Option<(f64, f64)>;
    /// The time constants this engine's model reads from [`Costs`] (besides the overhead and
    /// the per-output cost every engine pays); an engine sharing another's constant declares
    /// none of its own.
    fn constants(&self) -> &'static [Constant] {
        &[]
    }
    /// The problems `blurlab calibrate` times to measure [`Engine::constants`], one per
    /// constant.
    fn calibration(&self) -> &'static [Calibration] {
        &[]
    }
    /// The window results, one per band.
    fn run(&self, problem: &Problem) -> Result<Bands>;
    /// What the engine needs of a kernel, for `--explain` when it cannot run one.
    fn requirement(&self) -> &'static str {
        "any kernel"
    }
    /// Whether the engine can handle this kernel (e.g. rank-1 only for `separable`).
    fn supports(&self, kernel: &Kernel) -> bool {
        let shape = Shape::unit();
        self.estimate(&shape, &KernelFacts::of(kernel), &Costs::default())
            .is_some()
    }
}
