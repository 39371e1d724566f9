//! One scene end to end: the instantaneous image (stage 1), the blurred image (stage 2, the
//! paper's method), optionally the distribution-ray-traced reference with RMSE/PSNR against it
//! and the hybrid render, with a summary of what each stage did and how long it took. Nothing
//! is written here: [`compute`] returns the images and the [`Summary`], and the command line
//! writes them as one set of files.

use crate::bands::Bands;
use crate::blur::{hybrid, overscan, process, Hybrid, HybridOptions, LayerReport, Processed, Settings};
use crate::error::Result;
use crate::metrics::{psnr, rmse};
use crate::render::Renderer;
use crate::scene::Scene;
use ndarray::Array2;

/// What to compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Time samples per sub-pixel sample of the reference (none: no reference).
    pub reference: Option<u32>,
    /// Seed of the reference's jitter.
    pub seed: u64,
    /// The processor's settings.
    pub settings: Settings,
    /// Re-render where the paper's method's predicted error exceeds a tolerance (none: the
    /// paper's method alone).
    pub hybrid: Option<HybridOptions>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            reference: None,
            seed: 1,
            settings: Settings::default(),
            hybrid: None,
        }
    }
}

/// What a run produced, with its timings (seconds, wall clock, on all threads).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// Rayon threads.
    pub threads: usize,
    /// Stage 1 (instantaneous render and samples) plus stage 2 (blur and merge).
    pub seconds_paper: f64,
    /// Stage 1 alone (tracing and shading the typed samples).
    pub seconds_stage1: f64,
    /// Stage 2 alone (layers, PSFs, convolutions, merge).
    pub seconds_stage2: f64,
    /// The reference (if any).
    pub seconds_reference: Option<f64>,
    /// Reference time samples.
    pub reference_samples: Option<u32>,
    /// RMSE of the blurred image against the reference.
    pub rmse_blurred: Option<f64>,
    /// PSNR of the blurred image against the reference, dB; `None` (`null` in `summary.json`)
    /// also when the two are identical, where the PSNR is infinite and JSON has no ∞.
    pub psnr_blurred: Option<f64>,
    /// RMSE of the instantaneous image against the reference (what not blurring costs).
    pub rmse_instantaneous: Option<f64>,
    /// Per layer: how it was blurred.
    pub layers: Vec<LayerSummary>,
    /// The hybrid render, when asked for.
    pub hybrid: Option<HybridSummary>,
}

/// The hybrid render's line in the summary (THEORY §6.7).
#[derive(Debug, Clone, serde::Serialize)]
pub struct HybridSummary {
    /// Largest accepted predicted error per pixel (RMS over R, G, B, linear light); `tolerance`
    /// in `summary.json`, where it is the only one.
    #[serde(rename = "tolerance")]
    pub pixel_error: f64,
    /// Probes per probed pixel (four times as many where a shadow, a mirror image or a second
    /// object shows).
    pub probes: usize,
    /// Pixels probed (those something moving may touch).
    pub pixels_probed: usize,
    /// Pixels re-rendered.
    pub pixels_rerendered: usize,
    /// Their share of the frame.
    pub share_rerendered: f64,
    /// Mean time samples of a re-rendered pixel.
    pub mean_samples: f64,
    /// Most time samples any pixel got.
    pub max_samples: u32,
    /// Seconds predicting (probes and silhouette detail).
    pub seconds_predict: f64,
    /// Seconds re-rendering.
    pub seconds_rerender: f64,
    /// Seconds in all: the paper's method, the prediction and the re-render.
    pub seconds_total: f64,
    /// RMSE of the hybrid image against the reference.
    pub rmse: Option<f64>,
}

impl HybridSummary {
    fn of(h: &Hybrid, pixel_error: f64, seconds_paper: f64) -> HybridSummary {
        HybridSummary {
            pixel_error,
            probes: h.prediction.probes,
            pixels_probed: h.prediction.probed,
            pixels_rerendered: h.rerendered(),
            share_rerendered: h.share(),
            mean_samples: h.mean_samples(),
            max_samples: h.samples.iter().copied().max().unwrap_or(0),
            seconds_predict: h.seconds_predict,
            seconds_rerender: h.seconds_rerender,
            seconds_total: seconds_paper + h.seconds_predict + h.seconds_rerender,
            rmse: None,
        }
    }
}

/// A layer's line in the summary.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LayerSummary {
    /// Object name (or "stationary").
    pub name: String,
    /// Space-variance figure, pixels.
    pub variance: f64,
    /// Regions (1: one PSF; more: piecewise space-invariant).
    pub regions: usize,
    /// Largest PSF size.
    pub psf: (usize, usize),
    /// Engines used.
    pub engines: Vec<String>,
    /// Image-path length, pixels.
    pub travel: f64,
}

impl From<&LayerReport> for LayerSummary {
    fn from(r: &LayerReport) -> Self {
        LayerSummary {
            name: r.name.clone(),
            variance: r.variance,
            regions: r.regions,
            psf: r.psf_size,
            engines: r.engines.iter().map(|e| e.name().to_string()).collect(),
            travel: r.travel,
        }
    }
}

/// The images of one run.
#[derive(Debug, Clone)]
pub struct Images {
    /// Stage 1's image.
    pub instantaneous: Bands,
    /// The paper's method.
    pub blurred: Bands,
    /// Its time band (exposure fraction covered by moving layers).
    pub time: Array2<f64>,
    /// The stationary layer's depth.
    pub depth: Array2<f64>,
    /// The reference.
    pub reference: Option<Bands>,
    /// The hybrid image and the predicted error map of the paper's method, when asked for.
    pub hybrid: Option<(Bands, Array2<f64>)>,
}

/// The paper's method on a scene: the border stage 2 needs, stage 1's one pass (typed samples
/// and the instantaneous image they add up to), and stage 2.
pub fn stages(scene: &Scene, settings: &Settings) -> Result<Processed> {
    stages_timed(scene, settings).map(|(p, _)| p)
}

/// Wall-clock seconds of the paper's two stages, apart: what a scene's shading costs (stage 1)
/// against what its blur costs (stage 2), the split that decides whether the method pays.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StageSeconds {
    /// Stage 1: the border's size and the one pass of typed samples (tracing and shading).
    pub stage1: f64,
    /// Stage 2: layers, PSFs, convolutions and the merge.
    pub stage2: f64,
}

/// [`stages`] with each stage's wall-clock time.
pub fn stages_timed(scene: &Scene, settings: &Settings) -> Result<(Processed, StageSeconds)> {
    let start = std::time::Instant::now();
    let margin = overscan(scene, settings)?;
    let first = Renderer::with_margin(scene, margin).first_pass()?;
    let stage1 = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let p = process(scene, &first, settings)?;
    Ok((
        p,
        StageSeconds {
            stage1,
            stage2: start.elapsed().as_secs_f64(),
        },
    ))
}

/// Runs the scene without writing anything; progress lines, where the program turned them on,
/// name the scene (`fig7b: reference …`).
pub fn compute(scene: &Scene, name: &str, opts: &Options) -> Result<(Images, Summary)> {
    crate::progress::set_context(name);
    let result = compute_named(scene, name, opts);
    crate::progress::set_context("");
    result
}

/// [`compute`]'s work.
fn compute_named(scene: &Scene, name: &str, opts: &Options) -> Result<(Images, Summary)> {
    if let Some(n) = opts.reference {
        Renderer::new(scene).check_reference(n)?;
    }
    let start = std::time::Instant::now();
    let (p, split) = stages_timed(scene, &opts.settings)?;
    crate::progress::check_interrupt()?;
    let seconds_paper = start.elapsed().as_secs_f64();
    let hybrid = opts.hybrid.map(|h| hybrid(scene, &p, &h)).transpose()?;
    crate::progress::check_interrupt()?;
    let reference = match opts.reference {
        Some(n) => {
            let start = std::time::Instant::now();
            let r = Renderer::new(scene).render_reference(n, opts.seed)?;
            Some((r, start.elapsed().as_secs_f64()))
        }
        None => None,
    };
    let blurred = p.merged.rgb;
    let summary = Summary {
        scene: name.to_string(),
        width: scene.camera.width,
        height: scene.camera.height,
        threads: rayon::current_num_threads(),
        seconds_paper,
        seconds_stage1: split.stage1,
        seconds_stage2: split.stage2,
        seconds_reference: reference.as_ref().map(|r| r.1),
        reference_samples: opts.reference,
        rmse_blurred: reference.as_ref().map(|r| rmse(&blurred, &r.0)),
        psnr_blurred: reference
            .as_ref()
            .map(|r| psnr(rmse(&blurred, &r.0)))
            .filter(|p| p.is_finite()),
        rmse_instantaneous: reference.as_ref().map(|r| rmse(&p.instantaneous, &r.0)),
        layers: p.reports.iter().map(LayerSummary::from).collect(),
        hybrid: hybrid.as_ref().zip(opts.hybrid).map(|(h, o)| HybridSummary {
            rmse: reference.as_ref().map(|r| rmse(&h.rgb, &r.0)),
            ..HybridSummary::of(h, o.pixel_error, seconds_paper)
        }),
    };
    Ok((
        Images {
            instantaneous: p.instantaneous,
            blurred,
            time: p.merged.time,
            depth: p.layers[0].depth.clone(),
            reference: reference.map(|r| r.0),
            hybrid: hybrid.map(|h| (h.rgb, h.prediction.error)),
        },
        summary,
    ))
}
