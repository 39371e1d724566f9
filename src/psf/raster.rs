//! The grid a PSF lives on and the PSF itself: rasterisation options (sub-pixel phase,
//! supersampling, the extent budget checked before any allocation) and [`Psf`], non-negative
//! weights that are exact cell integrals of the continuous PSF and sum to 1.

use crate::error::{Error, Result};
use crate::numeric::compensated_sum;
use ndarray::Array2;

/// Rasterisation options shared by every component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Position of displacement zero inside its pixel, `[0, 1)²` (default the pixel centre).
    pub phase: [f64; 2],
    /// Grid cells per pixel along each axis (1: the pixel grid itself).
    pub supersample: u32,
    /// Largest allowed extent along either axis, in pixels.
    pub max_extent: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            phase: [0.5, 0.5],
            supersample: 1,
            max_extent: 4096,
        }
    }
}

impl Options {
    /// Checks the options' domains.
    pub fn validate(&self) -> Result<()> {
        for (k, p) in self.phase.iter().enumerate() {
            if !(p.is_finite() && (0.0..1.0).contains(p)) {
                return Err(Error::invalid(
                    format!("origin[{k}]"),
                    p,
                    "a sub-pixel position in [0, 1)",
                ));
            }
        }
        if self.supersample == 0 || self.supersample > 64 {
            return Err(Error::invalid("supersample", self.supersample, "an integer in 1..=64"));
        }
        if self.max_extent == 0 {
            return Err(Error::invalid("max-extent", 0, "at least 1 pixel"));
        }
        Ok(())
    }

    /// The same options with displacement zero at the centre of a grid cell.
    pub fn centred(&self) -> Options {
        let c = 0.5 / self.scale();
        Options { phase: [c, c], ..*self }
    }

    /// Grid cells per pixel as f64.
    pub fn scale(&self) -> f64 {
        self.supersample as f64
    }

    /// Lays out a grid covering displacements `[lo, hi]` (pixels, per axis), with cell edges on
    /// pixel edges. Returns `(first cell index in absolute grid units, cell count)` per axis.
    pub(crate) fn layout(&self, lo: [f64; 2], hi: [f64; 2]) -> Result<([i64; 2], [usize; 2])> {
        let s = self.scale();
        let mut first = [0i64; 2];
        let mut count = [0usize; 2];
        for k in 0..2 {
            let a = (s * (self.phase[k] + lo[k])).floor();
            let b = (s * (self.phase[k] + hi[k])).floor();
            let extent_px = ((b - a) / s).ceil() + 1.0;
            if !(extent_px.is_finite()) || extent_px > self.max_extent as f64 {
                return Err(Error::TooLarge {
                    extent: extent_px,
                    axis: if k == 0 { "x" } else { "y" },
                    cap: self.max_extent,
                });
            }
            // Align the first cell to a pixel edge so that s×s blocks are whole pixels.
            let a = (a / s).floor() * s;
            let b = ((b + 1.0) / s).ceil() * s - 1.0;
            first[k] = a as i64;
            count[k] = (b - a) as usize + 1;
        }
        let cells = count[0] as f64 * count[1] as f64;
        if cells > MAX_CELLS as f64 {
            return Err(Error::invalid(
                "supersample",
                self.supersample,
                format!(
                    "a PSF grid of at most {MAX_CELLS} cells ({} MiB): {}×{} cells would take {:.0} MiB",
                    (MAX_CELLS * 8) >> 20,
                    count[0],
                    count[1],
                    cells * 8.0 / f64::from(1 << 20)
                ),
            ));
        }
        // The weights and one working copy (normalising, cascading), 8 bytes a cell each.
        crate::budget::check(
            "supersample",
            format!("{} ({}×{} PSF cells)", self.supersample, count[0], count[1]),
            cells * BYTES_PER_CELL,
        )?;
        Ok((first, count))
    }
}

/// Most cells a PSF grid may have (1 GiB of f64 weights), checked before it is allocated.
pub const MAX_CELLS: usize = 1 << 27;

/// Bytes a PSF's construction holds per cell at its peak: the f64 weights and one working copy.
/// Measured: a 6399×4203-cell cascade (`uniform:length=3000,angle=30 disc:radius=300
/// --supersample 2`) peaked at 7.9 bytes a cell above what its `.npy` encoding added.
pub(crate) const BYTES_PER_CELL: f64 = 16.0;

/// A rasterised PSF: non-negative f64 weights summing to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Psf {
    weights: Array2<f64>,
    origin: [f64; 2],
    pitch: f64,
    error_bound: f64,
}

impl Psf {
    /// Wraps weights (rows are `y`), normalising them to sum 1 with a compensated sum.
    /// `error_bound` is an L1 bound on the weights' deviation from the exact cell integrals due to
    /// approximations (truncation, unresolved time); rounding is not included.
    pub fn new(mut weights: Array2<f64>, origin: [f64; 2], pitch: f64, error_bound: f64) -> Psf {
        let total = compensated_sum(weights.iter().copied());
        if total > 0.0 {
            weights.mapv_inplace(|w| w / total);
        }
        Psf {
            weights,
            origin,
            pitch,
            error_bound,
        }
    }

    /// A unit impulse at displacement zero.
    pub fn delta(opts: &Options) -> Result<Psf> {
        let (first, count) = opts.layout([0.0; 2], [0.0; 2])?;
        let s = opts.scale();
        let origin = [s * opts.phase[0] - first[0] as f64, s * opts.phase[1] - first[1] as f64];
        let mut w = Array2::zeros((count[1], count[0]));
        w[[origin[1].floor() as usize, origin[0].floor() as usize]] = 1.0;
        Ok(Psf::new(w, origin, 1.0 / s, 0.0))
    }

    /// The weights, indexed `[row (y), column (x)]`.
    pub fn weights(&self) -> &Array2<f64> {
        &self.weights
    }

    /// Grid position `(x, y)` of displacement zero, in grid units from the first cell's corner.
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// Pixels per grid unit (`1 / supersample`).
    pub fn pitch(&self) -> f64 {
        self.pitch
    }

    /// L1 bound on the deviation from the exact cell integrals from approximations.
    pub fn error_bound(&self) -> f64 {
        self.error_bound
    }

    /// `(width, height)` in cells.
    pub fn size(&self) -> (usize, usize) {
        (self.weights.ncols(), self.weights.nrows())
    }

    /// Compensated sum of the weights (1 within rounding).
    pub fn sum(&self) -> f64 {
        compensated_sum(self.weights.iter().copied())
    }

    /// Mean displacement `(x, y)` in pixels: the PSF's centroid relative to displacement zero.
    pub fn centroid(&self) -> [f64; 2] {
        let mut c = [0.0; 2];
        for ((j, i), &w) in self.weights.indexed_iter() {
            c[0] += w * (i as f64 + 0.5 - self.origin[0]);
            c[1] += w * (j as f64 + 0.5 - self.origin[1]);
        }
        [c[0] * self.pitch, c[1] * self.pitch]
    }
}
