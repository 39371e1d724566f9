//! A PSF from anywhere (another tool's kernel, a measured star, a file this one wrote) held
//! against a model's analytic pixel-grid transfer function: the gap between the magnitudes at
//! every frequency of a zero-padded FFT, and the bound a kernel that *is* the model, stored as
//! given, must meet there (THEORY §3.2 and §7.1, plus the storage's rounding).

mod family;
pub mod fit;
mod minimise;

pub use crate::io::Storage;

use crate::error::{Error, Result};
use crate::psf::{Model, Options};
use crate::spectrum::{fast_size, Spectrum};
use crate::transfer::grid::GridTransfer;
use ndarray::Array2;

/// The worst frequency of a check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// Frequency, cycles per pixel.
    pub u: f64,
    /// Frequency, cycles per pixel.
    pub v: f64,
    /// `| |FFT| − |P| |` there.
    pub gap: f64,
    /// The bound there.
    pub bound: f64,
}

/// The outcome of [`check`].
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// The kernel's sum before it was normalised.
    pub sum: f64,
    /// Its most negative weight relative to the sum (0 when none is negative).
    pub negative: f64,
    /// The FFT's size.
    pub fft: (usize, usize),
    /// How the model's grid transfer was evaluated.
    pub method: String,
    /// Frequencies compared.
    pub points: usize,
    /// Where the gap is largest relative to its bound.
    pub worst: Gap,
    /// The largest gap anywhere.
    pub largest: Gap,
    /// `| |FFT| − |P| |` on the compared subgrid, frequencies increasing along rows (v) and
    /// columns (u) from −½ to ½ cycles per pixel.
    pub map: Array2<f64>,
}

impl Check {
    /// Whether the kernel is the model's within the bound at every frequency compared.
    pub fn passed(&self) -> bool {
        self.worst.gap <= self.worst.bound
    }
}

/// Holds `kernel` (rows are y, any size, any sum) against `model` with displacement zero at the
/// sub-pixel `phase`, comparing `|FFT|` of the normalised kernel with `|P|` of the model at up to
/// 16 384 frequencies of a transform padded to twice the kernel.
pub fn check(kernel: &Array2<f64>, storage: Storage, model: &Model, phase: [f64; 2]) -> Result<Check> {
    let opts = Options {
        phase,
        ..Options::default()
    };
    let grid = GridTransfer::for_model(model, &opts)?.ok_or_else(|| {
        Error::invalid(
            "model",
            model.describe(),
            "a model with an analytic pixel-grid transfer function (see `blurlab validate`)",
        )
    })?;
    if let Some(v) = kernel.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid("psf", v, "finite weights"));
    }
    let sum: f64 = kernel.iter().sum();
    let l1: f64 = kernel.iter().map(|v| v.abs()).sum();
    if sum.is_nan() || sum <= 0.0 {
        return Err(Error::invalid(
            "psf",
            format!("sum {sum:e}"),
            "weights with a positive sum",
        ));
    }
    let (h, w) = kernel.dim();
    let (nx, ny) = (fast_size((2 * w).max(16)), fast_size((2 * h).max(16)));
    crate::budget::check("psf", format!("{w}×{h} cells"), (nx * ny) as f64 * 16.0 * 2.0)?;
    let normalised = kernel.mapv(|v| v / sum);
    let spec = Spectrum::of_array(normalised.view(), nx, ny, 1.0);
    // What storage alone may have moved: each weight by `unit` relatively, so the spectrum by
    // at most unit·Σ|w| everywhere (and the normalisation by as much again).
    let stored = 2.0 * storage.unit() * l1 / sum;
    let stride = (((nx * ny) as f64 / 16384.0).sqrt().ceil() as usize).max(1);
    // The subgrid's indices in order of increasing frequency.
    let ordered = |n: usize| {
        let mut k: Vec<usize> = (0..n).step_by(stride).collect();
        k.sort_by(|a, b| spec_frequency(*a, n).total_cmp(&spec_frequency(*b, n)));
        k
    };
    let (columns, rows) = (ordered(nx), ordered(ny));
    let mut map = Array2::zeros((rows.len(), columns.len()));
    let mut worst: Option<Gap> = None;
    let mut largest: Option<Gap> = None;
    let mut points = 0;
    for (r, &ky) in rows.iter().enumerate() {
        for (c, &kx) in columns.iter().enumerate() {
            let (p, b) = grid.eval_on_grid(kx, nx, ky, ny, 1.0);
            let (u, v) = spec.frequency(kx, ky);
            let gap = Gap {
                u,
                v,
                gap: (spec.at(kx, ky).norm() - p.norm()).abs(),
                bound: b + spec.rounding_bound() + stored,
            };
            if worst.is_none_or(|g| gap.gap / gap.bound > g.gap / g.bound) {
                worst = Some(gap);
            }
            if largest.is_none_or(|g| gap.gap > g.gap) {
                largest = Some(gap);
            }
            map[[r, c]] = gap.gap;
            points += 1;
        }
    }
    let first = Gap {
        u: 0.0,
        v: 0.0,
        gap: 0.0,
        bound: 0.0,
    };
    Ok(Check {
        sum,
        negative: kernel.iter().cloned().fold(0.0, f64::min).min(0.0) / sum,
        fft: (nx, ny),
        method: grid.method(),
        points,
        worst: worst.unwrap_or(first),
        largest: largest.unwrap_or(first),
        map,
    })
}

/// Frequency in cycles per cell of FFT index `k` of `n`, in `[−½, ½)`.
fn spec_frequency(k: usize, n: usize) -> f64 {
    let k = if k < n.div_ceil(2) {
        k as f64
    } else {
        k as f64 - n as f64
    };
    k / n as f64
}
