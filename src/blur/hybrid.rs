//! The hybrid renderer (THEORY §6.7): the paper's result where its predicted error is within the
//! tolerance, and distribution ray tracing with stratified time samples only at the pixels where
//! it is not, each with as many samples as its own variation asks for.
//!
//! A pixel's stratified estimate with `N` samples (one per equal share of the shutter's weight)
//! is within `V/N` of its exposure integral whatever the jitter (`V` the total variation of its
//! radiance over the exposure), and its RMS error over the jitter is at most
//! `√(Σ_k osc_k²) / 2N` (the strata's oscillations; each stratum's sample has variance at most
//! `osc²/4` and the strata are independent). With the radiance's change concentrated in jumps
//! the probes resolve, `Σ osc² ≤ Σ jumps²`, so `N = ⌈√(Σ jumps²) / 2E⌉` meets a tolerance `E`
//! in RMS, with the jumps measured by the probes (an under-estimate where a feature is shorter
//! than the probes' spacing, which is why `N` has a floor). Replaced pixels take the re-rendered value as it is: both sides of a boundary
//! are within the tolerance of the truth, so no seam is larger than twice the tolerance and
//! nothing needs blending.

use super::predict::{predict, Prediction};
use super::Processed;
use crate::bands::Bands;
use crate::error::{positive, Error, Result};
use crate::render::Renderer;
use crate::scene::Scene;
use ndarray::Array2;
use std::time::Instant;

/// Mixed into the hybrid's seed so its re-render is independent of a reference of the same seed.
pub const SEED_SALT: u64 = 0x6A09_E667_F3BC_C909;

/// How the hybrid renderer chooses and re-renders pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridOptions {
    /// Largest acceptable predicted error per pixel (RMS over R, G, B, linear light).
    pub pixel_error: f64,
    /// Probes per pixel for the prediction.
    pub probes: usize,
    /// Fewest time samples a re-rendered pixel gets.
    pub min_samples: u32,
    /// Most time samples a re-rendered pixel gets.
    pub max_samples: u32,
    /// Seed of the re-render's jitter (salted with [`SEED_SALT`] before use).
    pub seed: u64,
}

impl HybridOptions {
    /// The defaults at `pixel_error`: [`super::predict::DEFAULT_PROBES`] probes, 16 … 256
    /// samples.
    pub fn at(pixel_error: f64) -> HybridOptions {
        HybridOptions {
            pixel_error,
            probes: super::predict::DEFAULT_PROBES,
            min_samples: 16,
            max_samples: 256,
            seed: 1,
        }
    }

    /// Time samples for a pixel whose probes' jumps have root-sum-square `jumps`: the fewest
    /// whose stratified RMS error bound `jumps / 2N` is within the pixel error allowed (see the module docs),
    /// kept within the floor and the cap.
    pub(crate) fn samples_for(&self, jumps: f64) -> u32 {
        let n = (jumps / (2.0 * self.pixel_error)).ceil();
        (n.max(self.min_samples as f64).min(self.max_samples as f64)) as u32
    }
}

/// A hybrid render and its accounting.
#[derive(Debug, Clone)]
pub struct Hybrid {
    /// The merged image: the paper's result, re-rendered pixels replaced.
    pub rgb: Bands,
    /// Time samples per pixel (0: the paper's value kept).
    pub samples: Array2<u32>,
    /// The prediction the choice was made from.
    pub prediction: Prediction,
    /// Seconds spent predicting (the probes).
    pub seconds_predict: f64,
    /// Seconds spent re-rendering.
    pub seconds_rerender: f64,
}

impl Hybrid {
    /// Pixels re-rendered.
    pub fn rerendered(&self) -> usize {
        self.samples.iter().filter(|&&n| n > 0).count()
    }

    /// Share of the frame's pixels re-rendered.
    pub fn share(&self) -> f64 {
        self.rerendered() as f64 / self.samples.len().max(1) as f64
    }

    /// Mean time samples of the re-rendered pixels (0 when none is).
    pub fn mean_samples(&self) -> f64 {
        let n = self.rerendered();
        if n == 0 {
            return 0.0;
        }
        self.samples.iter().map(|&s| s as f64).sum::<f64>() / n as f64
    }
}

/// The hybrid render of `scene` from the paper's result `processed` under `opts`.
pub fn hybrid(scene: &Scene, processed: &Processed, opts: &HybridOptions) -> Result<Hybrid> {
    positive("pixel-error", opts.pixel_error)?;
    if opts.min_samples == 0 || opts.min_samples > opts.max_samples {
        return Err(Error::invalid(
            "min-samples",
            opts.min_samples,
            format!("1 … max-samples ({})", opts.max_samples),
        ));
    }
    let start = Instant::now();
    let prediction = predict(scene, processed, opts.probes, Some(opts.pixel_error))?;
    let seconds_predict = start.elapsed().as_secs_f64();
    let chosen: Vec<(usize, usize, u32)> = prediction
        .above(opts.pixel_error)
        .into_iter()
        .map(|(x, y)| (x, y, opts.samples_for(prediction.jumps[[y, x]])))
        .collect();
    let start = Instant::now();
    // Salted, so a reference rendered with the same seed (`render --seed S --reference N
    // --tolerance E`) draws independent times: a re-rendered pixel with N samples would otherwise
    // equal the reference's value bit for bit, and the hybrid's RMSE against it would read low.
    let values = Renderer::new(scene).render_reference_pixels(&chosen, opts.seed ^ SEED_SALT)?;
    let seconds_rerender = start.elapsed().as_secs_f64();
    let mut rgb = processed.merged.rgb.clone();
    let mut samples = Array2::<u32>::zeros(prediction.error.dim());
    let mut bands: Vec<_> = rgb.bands_mut().collect();
    for (&(x, y, n), v) in chosen.iter().zip(&values) {
        for (k, band) in bands.iter_mut().enumerate() {
            band[[y, x]] = v[k];
        }
        samples[[y, x]] = n;
    }
    Ok(Hybrid {
        rgb,
        samples,
        prediction,
        seconds_predict,
        seconds_rerender,
    })
}
