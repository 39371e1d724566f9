//! Convolution engines behind one trait, all computing the same *linear* convolution of several
//! bands with a [`Kernel`] (a rasterised PSF on the pixel grid), and a [`planner`] that predicts
//! each engine's time and error and picks one.
//!
//! Definition (a point at pixel `p` spreads to `p + d`): `out(y, x) = Σ k(dy, dx) src(y−dy, x−dx)`,
//! where `src` is the image extended past its edges by the [`Boundary`] rule and masked to the
//! region of interest. Every engine receives the same padded source window (built once by
//! [`Problem`]) and computes a *valid* convolution of it, so boundary handling and regions of
//! interest cannot differ between engines. Each engine predicts its own time and error
//! ([`Engine::estimate`]); adding an engine is one file and one line in [`ENGINES`].

mod direct;
mod fft;
mod overlap_add;
mod picture;
/// Cost and error models, and the engine choice.
pub mod planner;
mod running;
mod separable;
mod sparse;

pub use direct::Direct;
pub use fft::{fft_size, Fft, Precision};
pub use overlap_add::OverlapAdd;
pub use picture::blur_picture;
pub use running::{decompose as runs_of, Run, Running};
pub use separable::{rank1, Separable};
pub use sparse::Sparse;

use crate::error::{Error, Result};
use crate::psf::Psf;
use crate::spectrum::Norms;
use ndarray::{s, Array2, ArrayView2};
use serde::{Deserialize, Serialize};

/// What lies past the image's edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// Zeros (the default): energy that leaves the image is lost, nothing comes in. Right for
    /// the paper's per-object layers, which are zero outside the object.
    #[default]
    Zero,
    /// The nearest edge pixel repeated.
    Clamp,
    /// Mirror about the edge, edge pixel repeated (`… b a | a b c … x y | y x …`, SciPy's
    /// `reflect`, half-sample symmetric).
    Reflect,
    /// Periodic.
    Wrap,
}

impl Boundary {
    /// Maps index `i` (any integer) into `0..n`, or `None` for zero padding.
    pub fn map(self, i: i64, n: usize) -> Option<usize> {
        let n = n as i64;
        if (0..n).contains(&i) {
            return Some(i as usize);
        }
        match self {
            Boundary::Zero => None,
            Boundary::Clamp => Some(i.clamp(0, n - 1) as usize),
            Boundary::Wrap => Some(i.rem_euclid(n) as usize),
            Boundary::Reflect => {
                let p = i.rem_euclid(2 * n);
                Some(if p < n { p } else { 2 * n - 1 - p } as usize)
            }
        }
    }
}

/// A rectangle of pixels `[x0, x0 + w) × [y0, y0 + h)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x0: usize,
    /// Top row.
    pub y0: usize,
    /// Width.
    pub w: usize,
    /// Height.
    pub h: usize,
}

/// A convolution kernel: dense f64 weights and the cell holding displacement zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    /// Weights `[row, column]`.
    pub weights: Array2<f64>,
    /// `(column, row)` of displacement zero.
    pub anchor: (usize, usize),
}

impl Kernel {
    /// The kernel of a PSF on the pixel grid (`pitch` 1).
    pub fn from_psf(psf: &Psf) -> Result<Kernel> {
        if psf.pitch() != 1.0 {
            return Err(Error::invalid(
                "psf.pitch",
                psf.pitch(),
                "a PSF rasterised on the pixel grid (supersample = 1)",
            ));
        }
        let o = psf.origin();
        Ok(Kernel {
            weights: psf.weights().clone(),
            anchor: (o[0].floor() as usize, o[1].floor() as usize),
        })
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.weights.ncols(), self.weights.nrows())
    }

    /// Non-zero weights.
    pub fn nonzeros(&self) -> usize {
        self.weights.iter().filter(|w| **w != 0.0).count()
    }

    /// `Σ |w|`.
    pub fn l1(&self) -> f64 {
        self.weights.iter().map(|w| w.abs()).sum()
    }
}

/// One convolution problem: bands, kernel, boundary, output window, and the padded source.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The kernel.
    pub kernel: Kernel,
    /// Output window in image coordinates.
    pub out: Rect,
    /// Image size `(width, height)`.
    pub image: (usize, usize),
    /// Per band, the source window `(out.h + kh − 1) × (out.w + kw − 1)`: the output window grown
    /// by the kernel, filled by the boundary rule and the region of interest.
    pub padded: Vec<Array2<f64>>,
    /// Largest `|value|` of the source (for error models).
    pub max_abs: f64,
    /// The padded source's norms (largest over the bands), for the FFT error bound.
    pub norms: Norms,
}

impl Problem {
    /// Sets up a problem. `roi`: only this part of the input is blurred (zero elsewhere); with
    /// zero boundaries the output window shrinks to the ROI grown by the kernel's support.
    pub fn new(bands: &[Array2<f64>], kernel: Kernel, boundary: Boundary, roi: Option<Rect>) -> Result<Problem> {
        let first = bands
            .first()
            .ok_or_else(|| Error::invalid("image", "no bands", "at least one band"))?;
        let (h, w) = first.dim();
        if h == 0 || w == 0 {
            return Err(Error::invalid("image", format!("{w}×{h}"), "a non-empty image"));
        }
        for (b, band) in bands.iter().enumerate() {
            if band.dim() != (h, w) {
                return Err(Error::invalid(
                    format!("band[{b}]"),
                    format!("{}×{}", band.ncols(), band.nrows()),
                    format!("the size of band 0, {w}×{h}"),
                ));
            }
            if let Some(v) = band.iter().find(|v| !v.is_finite()) {
                return Err(Error::invalid(format!("band[{b}]"), v, "finite pixel values"));
            }
        }
        let (kw, kh) = kernel.size();
        let (ax, ay) = (kernel.anchor.0 as i64, kernel.anchor.1 as i64);
        let roi = roi.unwrap_or(Rect { x0: 0, y0: 0, w, h });
        if roi.w == 0 || roi.h == 0 || roi.x0 + roi.w > w || roi.y0 + roi.h > h {
            return Err(Error::invalid(
                "roi",
                format!("{roi:?}"),
                format!("a non-empty rectangle inside the {w}×{h} image"),
            ));
        }
        let full = roi == Rect { x0: 0, y0: 0, w, h };
        let out = if boundary == Boundary::Zero {
            // Output can be non-zero only where the ROI's content lands: ROI + [−a, k−1−a].
            let x0 = (roi.x0 as i64 - ax).max(0) as usize;
            let y0 = (roi.y0 as i64 - ay).max(0) as usize;
            let x1 = ((roi.x0 + roi.w) as i64 + kw as i64 - 1 - ax).clamp(0, w as i64) as usize;
            let y1 = ((roi.y0 + roi.h) as i64 + kh as i64 - 1 - ay).clamp(0, h as i64) as usize;
            Rect {
                x0,
                y0,
                w: x1.saturating_sub(x0).max(1),
                h: y1.saturating_sub(y0).max(1),
            }
        } else {
            Rect { x0: 0, y0: 0, w, h }
        };
        let (pw, ph) = (out.w + kw - 1, out.h + kh - 1);
        // pad(py, px) = src(out.y0 + py − (kh − 1 − ay), out.x0 + px − (kw − 1 − ax)).
        let (oy, ox) = (
            out.y0 as i64 - (kh as i64 - 1 - ay),
            out.x0 as i64 - (kw as i64 - 1 - ax),
        );
        let xs: Vec<Option<usize>> = (0..pw).map(|px| boundary.map(ox + px as i64, w)).collect();
        let inside =
            |y: usize, x: usize| full || (x >= roi.x0 && x < roi.x0 + roi.w && y >= roi.y0 && y < roi.y0 + roi.h);
        let mut max_abs = 0.0f64;
        let padded = bands
            .iter()
            .map(|band| {
                let mut p = Array2::zeros((ph, pw));
                for py in 0..ph {
                    let Some(y) = boundary.map(oy + py as i64, h) else {
                        continue;
                    };
                    for (px, x) in xs.iter().enumerate() {
                        if let Some(x) = *x {
                            if inside(y, x) {
                                let v = band[[y, x]];
                                p[[py, px]] = v;
                                max_abs = max_abs.max(v.abs());
                            }
                        }
                    }
                }
                p
            })
            .collect();
        let norms = Norms::of(&padded);
        Ok(Problem {
            kernel,
            out,
            image: (w, h),
            padded,
            max_abs,
            norms,
        })
    }

    /// Output cells per band.
    pub fn output_cells(&self) -> usize {
        self.out.w * self.out.h
    }

    /// Places per-band window results into full-size images (zero outside the window).
    pub fn assemble(&self, windows: Vec<Array2<f64>>) -> Vec<Array2<f64>> {
        let (w, h) = self.image;
        windows
            .into_iter()
            .map(|win| {
                let mut full = Array2::zeros((h, w));
                full.slice_mut(s![
                    self.out.y0..self.out.y0 + self.out.h,
                    self.out.x0..self.out.x0 + self.out.w
                ])
                .assign(&win);
                full
            })
            .collect()
    }
}

/// A convolution engine: computes, for every band, the valid convolution of `padded` with the
/// kernel (an `out.h × out.w` window), and predicts its own time and error, so the planner needs
/// nothing engine-specific. Adding an engine is its file and one line in [`ENGINES`].
pub trait Engine: Send + Sync {
    /// Short name, as used on the command line.
    fn name(&self) -> &'static str;
    /// Predicted `(seconds, max error relative to the source's peak)` for `problem` under the
    /// time constants `costs`, before the base cost every engine pays; `None` if the engine
    /// cannot run this kernel.
    fn estimate(
        &self,
        problem: &planner::Shape,
        kernel: &planner::KernelFacts,
        costs: &planner::Costs,
    ) -> Option<(f64, f64)>;
    /// The window results, one per band.
    fn run(&self, problem: &Problem) -> Result<Vec<Array2<f64>>>;
    /// What the engine needs of a kernel, for `--explain` when it cannot run one.
    fn requirement(&self) -> &'static str {
        "any kernel"
    }
    /// Whether the engine can handle this kernel (e.g. rank-1 only for `separable`).
    fn supports(&self, kernel: &Kernel) -> bool {
        let shape = planner::Shape::unit();
        self.estimate(&shape, &planner::KernelFacts::of(kernel), &planner::Costs::default())
            .is_some()
    }
}

/// Every engine, in the order `--explain` lists them and ties are broken.
pub static ENGINES: &[&dyn Engine] = &[
    &Direct,
    &Sparse,
    &Separable,
    &Running,
    &Fft::F64,
    &Fft::F32,
    &OverlapAdd::AUTO,
];

/// A handle on one engine of [`ENGINES`] (compared by name).
#[derive(Clone, Copy)]
pub struct EngineKind(&'static dyn Engine);

impl PartialEq for EngineKind {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for EngineKind {}

impl std::hash::Hash for EngineKind {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.name().hash(state)
    }
}

impl std::fmt::Debug for EngineKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "EngineKind({})", self.name())
    }
}

impl EngineKind {
    /// Dense direct sum.
    pub const DIRECT: EngineKind = EngineKind(&Direct);
    /// Direct sum over the non-zero weights only.
    pub const SPARSE: EngineKind = EngineKind(&Sparse);
    /// Two 1D passes for rank-1 kernels.
    pub const SEPARABLE: EngineKind = EngineKind(&Separable);
    /// Running sums along rows (or columns) of constant weight.
    pub const RUNNING: EngineKind = EngineKind(&Running);
    /// FFT in f64.
    pub const FFT: EngineKind = EngineKind(&Fft::F64);
    /// FFT in f32.
    pub const FFT32: EngineKind = EngineKind(&Fft::F32);
    /// FFT overlap-add in blocks.
    pub const OVERLAP_ADD: EngineKind = EngineKind(&OverlapAdd::AUTO);

    /// Every engine, in [`ENGINES`] order.
    pub fn all() -> Vec<EngineKind> {
        ENGINES.iter().map(|e| EngineKind(*e)).collect()
    }

    /// The engine called `name` on the command line.
    pub fn from_name(name: &str) -> Option<EngineKind> {
        ENGINES.iter().find(|e| e.name() == name).map(|e| EngineKind(*e))
    }

    /// The engine object.
    pub fn engine(self) -> &'static dyn Engine {
        self.0
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        self.0.name()
    }
}

/// Convolves `bands` with `kernel` using `engine`; returns full-size bands.
pub fn convolve(
    bands: &[Array2<f64>],
    kernel: &Kernel,
    boundary: Boundary,
    roi: Option<Rect>,
    engine: EngineKind,
) -> Result<Vec<Array2<f64>>> {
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

/// Valid convolution of one padded band, accumulating `w · shifted row` per kernel cell: the
/// shared inner loop of `direct` and `sparse` (contiguous rows, so it vectorises). Output rows
/// are independent and computed in parallel; each row's sum order is fixed, so results are
/// bit-identical for any thread count.
pub(crate) fn accumulate(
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

/// The planner's predictions and choice for a prepared problem.
pub fn plan_for(problem: &Problem, tolerance: f64, costs: &planner::Costs) -> planner::Plan {
    let shape = planner::Shape {
        out: (problem.out.w, problem.out.h),
        bands: problem.padded.len(),
        source: problem.norms,
    };
    planner::plan(shape, &planner::KernelFacts::of(&problem.kernel), tolerance, costs)
}

/// Convolves with the engine the planner picks for `tolerance` (max error relative to the
/// source's peak); returns the bands and the plan.
pub fn convolve_auto(
    bands: &[Array2<f64>],
    kernel: &Kernel,
    boundary: Boundary,
    roi: Option<Rect>,
    tolerance: f64,
    costs: &planner::Costs,
) -> Result<(Vec<Array2<f64>>, planner::Plan)> {
    let tolerance = crate::error::positive("tolerance", tolerance)?;
    let problem = Problem::new(bands, kernel.clone(), boundary, roi)?;
    let plan = plan_for(&problem, tolerance, costs);
    let windows = plan.choice.engine().run(&problem)?;
    Ok((problem.assemble(windows), plan))
}
