//! The focal-plane shutter as the paper quotes Shack (THEORY §4.3, the paper's (3-16)): transfer function
//! `H(u) = max(0, 1 − |u|/d)` along the slit's travel (x), PSF `d · sinc²(d x)`.
//!
//! Units: `d` is the cutoff frequency in cycles per pixel (the paper's "slit width over aperture
//! radius" once expressed on the image grid). The PSF has infinite support with tails `∝ 1/x²`, so
//! it is truncated to `|x| ≤ half-width` and renormalised; the truncated mass `τ` is computed
//! exactly from the closed-form CDF and the L1 error bound `2τ` is attached to the PSF.

use super::raster::{Options, Psf};
use crate::error::{positive, Error, Result};
use crate::numeric::{sine_integral, sinpi};
use ndarray::Array2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Focal-plane shutter component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct FocalPlaneSpec {
    /// Cutoff frequency `d` in cycles per pixel, in `(0, 1]`.
    pub cutoff: f64,
    /// Truncation half-width in pixels (default 256).
    pub half_width: Option<f64>,
}

/// `∫₀ˣ d sinc²(d ξ) dξ = (Si(2πdx) − sin²(πdx)/(πdx)) / π`, odd in `x`, → ±1/2.
pub(crate) fn focal_plane_cdf(d: f64, x: f64) -> f64 {
    let w = PI * d * x;
    if w.abs() < 1e-8 {
        return d * x; // sinc² ≈ 1 near 0
    }
    let s = sinpi(d * x);
    (sine_integral(2.0 * w) - s * s / w) / PI
}

impl FocalPlaneSpec {
    /// Validated `(cutoff, half_width)`.
    pub fn checked(&self) -> Result<(f64, f64)> {
        let d = positive("focal-plane.cutoff", self.cutoff)?;
        if d > 1.0 {
            return Err(Error::invalid(
                "focal-plane.cutoff",
                d,
                "a cutoff in (0, 1] cycles per pixel",
            ));
        }
        let w = positive("focal-plane.half-width", self.half_width.unwrap_or(256.0))?;
        // The PSF d sinc²(d x) has its main lobe within |x| < 1/d: truncated inside it, it is
        // no longer the focal-plane shutter's (and its cell integrals underflow as d → 0).
        if d * w < 1.0 {
            return Err(Error::invalid(
                "focal-plane.half-width",
                w,
                format!("at least the main lobe's half-width 1/cutoff = {} px", 1.0 / d),
            ));
        }
        Ok((d, w))
    }

    /// Exact cell integrals of the truncated PSF, centred on displacement zero.
    pub fn rasterise(&self, opts: &Options) -> Result<Psf> {
        let (d, half) = self.checked()?;
        let (first, count) = opts.layout([-half, 0.0], [half, 0.0])?;
        let s = opts.scale();
        let origin = [s * opts.phase[0] - first[0] as f64, s * opts.phase[1] - first[1] as f64];
        let row = origin[1].floor() as usize;
        let mut w = Array2::zeros((count[1], count[0]));
        // Cell i covers displacements [(i − ox)/s, (i + 1 − ox)/s], clipped to [−half, half].
        let x_of = |i: f64| ((i - origin[0]) / s).clamp(-half, half);
        let mut prev = focal_plane_cdf(d, x_of(0.0));
        for i in 0..count[0] {
            let next = focal_plane_cdf(d, x_of(i as f64 + 1.0));
            w[[row, i]] = (next - prev).max(0.0);
            prev = next;
        }
        let kept = focal_plane_cdf(d, half) - focal_plane_cdf(d, -half);
        Ok(Psf::new(w, origin, 1.0 / s, 2.0 * (1.0 - kept).max(0.0)))
    }
}
