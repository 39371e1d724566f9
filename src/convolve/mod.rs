//! Convolution engines behind one trait, all computing the same *linear* convolution of several
//! bands with a [`Kernel`] (a rasterised PSF on the pixel grid), and a [`planner`] that predicts
//! each engine's time and error and picks one.
//!
//! Definition (the paper's discrete convolution (2-10); a point at pixel `p` spreads to `p + d`):
//! `out(y, x) = Σ k(dy, dx) src(y−dy, x−dx)`,
//! where `src` is the image extended past its edges by the [`Boundary`] rule and masked to the
//! region of interest. Every engine receives the same padded source window (built once by
//! [`Problem`]) and computes a *valid* convolution of it, so boundary handling and regions of
//! interest cannot differ between engines. Each engine predicts its own time and error
//! ([`Engine::estimate`]); adding an engine is one file (with its
//! `mod` line) and one line in [`ENGINES`].

/// Every engine run on one problem, measured beside the planner's prediction.
pub mod compare;
mod direct;
mod engine;
mod fft;
mod fft_costs;
mod kernel;
mod lattice;
mod model;
mod overlap_save;
mod picture;
/// Cost and error models, and the engine choice.
pub mod planner;
mod problem;
mod registry;
mod running;
mod separable;
mod sparse;

pub use direct::{compensated as compensated_reference, Direct};
pub use engine::Engine;
pub use fft::{full_frame, time_forward_transform, Fft, Precision, FFT, FFT32, FFT32_LARGE, FFT_LARGE};
pub use kernel::{stride, Kernel, Run, Stride};
pub use lattice::Lattice;
pub use overlap_save::{OverlapSave, TILE_CACHE};
pub use picture::{blur_picture, picture_problem};
pub use problem::{Boundary, Problem, Rect};
pub use registry::{EngineKind, ENGINES};
pub use running::Running;
pub use separable::Separable;
pub use sparse::Sparse;

use crate::bands::Bands;
use crate::error::{Error, Result};

/// Convolves `bands` with `kernel` using `engine`; returns full-size bands.
pub fn convolve(
    bands: &Bands,
    kernel: &Kernel,
    boundary: Boundary,
    roi: Option<Rect>,
    engine: EngineKind,
) -> Result<Bands> {
    let e = engine.engine();
    if !e.supports(kernel) {
        return Err(Error::Unsupported(format!(
            "engine `{}` cannot handle this kernel ({}×{}, {} non-zero)",
            e.name(),
            kernel.size().0,
            kernel.size().1,
            kernel.nonzeros()
        )));
    }
    let problem = Problem::new(bands, kernel.clone(), boundary, roi)?;
    let windows = e.run(&problem)?;
    Ok(problem.assemble(windows))
}

/// Convolves with the engine the planner picks for `relative_error` (the largest error
/// allowed, relative to the source's peak); returns the bands and the plan.
pub fn convolve_auto(
    bands: &Bands,
    kernel: &Kernel,
    boundary: Boundary,
    roi: Option<Rect>,
    relative_error: f64,
    costs: &planner::Costs,
) -> Result<(Bands, planner::Plan)> {
    let relative_error = crate::error::positive("relative-error", relative_error)?;
    let problem = Problem::new(bands, kernel.clone(), boundary, roi)?;
    let plan = planner::Planner::new(*costs).plan(&problem, relative_error);
    let windows = plan.run(&problem)?;
    Ok((problem.assemble(windows), plan))
}
