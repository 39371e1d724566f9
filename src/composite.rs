//! The time-and-depth buffer (NOTES §1, paper section 4): merges the stationary image with every
//! blurred moving layer, pixel by pixel.
//!
//! Per pixel, with the stationary surface at depth `z_s` and moving layer `i` covering the pixel
//! for the exposure fraction `α_i` at depth `z_i`:
//! 1. a moving layer behind the stationary surface (`z_i > z_s`) contributes nothing (`α_i = 0`);
//! 2. the layers in front reduce the stationary weight to `1 − Σ α_i`;
//! 3. if `Σ α_i > 1` (their times add up past the exposure) they are scaled down together by
//!    `1 / Σ α_i`, and the stationary surface is invisible there.
//!
//! Going past the paper, for reflections, refractions and shadows of moving objects on
//! stationary surfaces: every layer's `gain` (its light seen in still mirrors and glass) is added
//! and its `loss` (the stationary light its reflections hide and its shadows remove) subtracted,
//! with no depth test (the surface showing them is stationary). As with rule 3, losses that add
//! up past the stationary light left at the pixel (`(1 − Σ α_i)` of it) are scaled down together
//! — two shadows cannot remove the same light twice — so the result is never negative.
//!
//! A blurred layer's depth `z_i` is its coverage-weighted mean depth: the blurred product
//! `coverage · depth` divided by the blurred coverage — the mean depth of the object over the
//! times it covers the pixel (exact for an object at constant depth, an average when its depth
//! changes during the exposure, which is where the paper's method is known to fail: see the
//! `crossing` scene).

use ndarray::Array2;

/// One layer after blurring.
#[derive(Debug, Clone, PartialEq)]
pub struct Blurred {
    /// Premultiplied colour: the time integral of the layer's colour over the exposure, as a
    /// fraction of the exposure.
    pub rgb: [Array2<f64>; 3],
    /// Fraction of the exposure the layer covers each pixel (the paper's time band over `T`).
    pub time: Array2<f64>,
    /// Coverage-weighted mean depth (+∞ where the layer is empty).
    pub depth: Array2<f64>,
    /// Light added to stationary surfaces (see the module docs).
    pub gain: [Array2<f64>; 3],
    /// Stationary light removed (see the module docs).
    pub loss: [Array2<f64>; 3],
}

/// The merged image and its time band.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// Linear RGB.
    pub rgb: [Array2<f64>; 3],
    /// Total exposure fraction of the visible moving layers after the rules (0 … 1).
    pub time: Array2<f64>,
}

/// Merges `stationary` (its `time` is ignored: it is always there) with the `moving` layers.
/// FFT round-off can leave time bands a few ulp below 0: they are clamped at 0 first.
pub fn merge(stationary: &Blurred, moving: &[Blurred]) -> Merged {
    let (h, w) = stationary.depth.dim();
    let mut rgb = [0, 1, 2].map(|_| Array2::zeros((h, w)));
    let mut time = Array2::zeros((h, w));
    for y in 0..h {
        for x in 0..w {
            let zs = stationary.depth[[y, x]];
            let alphas: Vec<f64> = moving
                .iter()
                .map(|l| {
                    let a = l.time[[y, x]].max(0.0);
                    // Rule 1: behind the stationary surface, no contribution.
                    if a > 0.0 && l.depth[[y, x]] <= zs {
                        a
                    } else {
                        0.0
                    }
                })
                .collect();
            let total: f64 = alphas.iter().sum();
            // Rule 3: over-full pixels scale the moving layers down together.
            let scale = if total > 1.0 { 1.0 / total } else { 1.0 };
            // Rule 2: the stationary surface keeps the rest of the exposure.
            let keep = (1.0 - total).max(0.0);
            for (k, band) in rgb.iter_mut().enumerate() {
                let kept = keep * stationary.rgb[k][[y, x]];
                let loss: f64 = moving.iter().map(|l| l.loss[k][[y, x]].max(0.0)).sum();
                let mut v = kept - loss.min(kept.max(0.0));
                for (l, a) in moving.iter().zip(&alphas) {
                    if *a > 0.0 {
                        v += scale * l.rgb[k][[y, x]];
                    }
                    v += l.gain[k][[y, x]].max(0.0);
                }
                band[[y, x]] = v;
            }
            time[[y, x]] = (total * scale).min(1.0);
        }
    }
    Merged { rgb, time }
}
