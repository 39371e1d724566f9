//! An isotropic Gaussian blur (THEORY §4.4): the commonest model of a lens's residual blur and of
//! a sensor's diffusion, and the kernel other tools write (`fspecial('gaussian')`, OpenCV's
//! `getGaussianKernel`, SciPy's `gaussian_filter`). The weights are exact cell integrals: per axis
//! `½ [erf(x₁/σ√2) − erf(x₀/σ√2)]` (complementary error functions in the tails, where the
//! difference of two `erf`s near 1 would cancel), their product over the two axes.

use super::raster::{Options, Psf};
use crate::error::{non_negative, Result};
use libm::erfc;
use ndarray::Array2;
use serde::{Deserialize, Serialize};

/// An isotropic Gaussian of standard deviation `sigma` pixels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussSpec {
    /// Standard deviation in pixels (0: no blur).
    pub sigma: f64,
}

/// Half-widths the raster keeps, in standard deviations: the mass beyond `±TRUNCATION σ` on one
/// axis is `erfc(TRUNCATION/√2) ≈ 1.2·10⁻¹⁷`, below a weight's rounding.
pub(crate) const TRUNCATION: f64 = 8.5;

/// `P(x₀ ≤ X ≤ x₁)` for `X ~ N(0, σ²)`, from the tail nearer each end so neither end cancels.
pub(crate) fn gauss_interval(x0: f64, x1: f64, sigma: f64) -> f64 {
    let s = sigma * std::f64::consts::SQRT_2;
    let upper = |x: f64| 0.5 * erfc(x / s); // P(X ≥ x)
    if x0 >= 0.0 {
        upper(x0) - upper(x1)
    } else if x1 <= 0.0 {
        upper(-x1) - upper(-x0)
    } else {
        1.0 - upper(-x0) - upper(x1)
    }
}

impl GaussSpec {
    /// The spec's σ, checked.
    pub(crate) fn checked_sigma(&self) -> Result<f64> {
        non_negative("gauss.sigma", self.sigma)
    }

    /// The mass the raster leaves out beyond `±TRUNCATION σ` (both axes): its error bound in L1.
    pub(crate) fn truncated_mass(&self) -> f64 {
        2.0 * erfc(TRUNCATION / std::f64::consts::SQRT_2)
    }

    /// Rasterises the Gaussian centred on displacement zero: exact cell integrals within
    /// `±TRUNCATION σ`, the mass beyond left out (and reported as the error bound).
    pub fn rasterise(&self, opts: &Options) -> Result<Psf> {
        let sigma = self.checked_sigma()?;
        let reach = TRUNCATION * sigma;
        let (first, count) = opts.layout([-reach, -reach], [reach, reach])?;
        let s = opts.scale();
        let origin = [s * opts.phase[0] - first[0] as f64, s * opts.phase[1] - first[1] as f64];
        if sigma == 0.0 {
            let mut w = Array2::zeros((count[1], count[0]));
            w[[origin[1].floor() as usize, origin[0].floor() as usize]] = 1.0;
            return Ok(Psf::new(w, origin, 1.0 / s, 0.0));
        }
        let axis = |n: usize, o: f64| -> Vec<f64> {
            (0..n)
                .map(|i| gauss_interval(i as f64 - o, i as f64 + 1.0 - o, s * sigma))
                .collect()
        };
        let (wx, wy) = (axis(count[0], origin[0]), axis(count[1], origin[1]));
        let w = Array2::from_shape_fn((count[1], count[0]), |(j, i)| wy[j] * wx[i]);
        Ok(Psf::new(w, origin, 1.0 / s, self.truncated_mass()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cell integrals' variance along an axis is σ² + 1/12 (the pixel's own box, Sheppard's
    /// correction) up to Poisson-sum terms of order e^{−2π²σ²}: below 3·10⁻⁷ for σ ≥ 1 (a
    /// narrower Gaussian's cells depend on where the origin sits in its cell).
    #[test]
    fn cells_hold_the_gaussians_variance() {
        for (sigma, tol) in [(1.0, 3e-7), (2.7, 1e-12)] {
            let psf = GaussSpec { sigma }.rasterise(&Options::default()).unwrap();
            let w = psf.weights();
            let o = psf.origin();
            let var: f64 = w
                .indexed_iter()
                .map(|((_, i), v)| v * (i as f64 + 0.5 - o[0]).powi(2))
                .sum();
            assert!((var - (sigma * sigma + 1.0 / 12.0)).abs() < tol, "σ {sigma}: {var}");
        }
    }

    /// Far in a tail the complementary form keeps its relative accuracy: the cell [9σ, 10σ]
    /// holds Φ(−9) − Φ(−10) ≈ 1.1285·10⁻¹⁹, which `½(erf b − erf a)` would round to 0.
    #[test]
    fn tails_do_not_cancel() {
        let p = gauss_interval(9.0, 10.0, 1.0);
        assert!((p / 1.128_512e-19 - 1.0).abs() < 1e-5, "{p:e}");
        assert_eq!(gauss_interval(-10.0, -9.0, 1.0), p);
    }
}
