//! One scene end to end: the instantaneous image (stage 1), the blurred image (stage 2, the
//! paper's method), optionally the distribution-ray-traced reference with an error map and
//! RMSE/PSNR against it; written as sRGB PNGs, one linear multi-layer OpenEXR file and a JSON
//! summary. Everything is computed before the first file is written, and every file is written
//! atomically, so a failure leaves no partial output.

use crate::blur::{hybrid, overscan, process, Hybrid, HybridOptions, LayerReport, Processed, Settings};
use crate::error::Result;
use crate::io;
use crate::metrics::{error_map, psnr, rmse};
use crate::render::Renderer;
use crate::scene::Scene;
use ndarray::Array2;
use std::path::Path;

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
    /// Largest accepted predicted error per pixel (RMS over R, G, B, linear light).
    pub tolerance: f64,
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
    fn of(h: &Hybrid, tolerance: f64, seconds_paper: f64) -> HybridSummary {
        HybridSummary {
            tolerance,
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
            engines: r.engines.clone(),
            travel: r.travel,
        }
    }
}

/// The images of one run.
#[derive(Debug, Clone)]
pub struct Images {
    /// Stage 1's image.
    pub instantaneous: Vec<Array2<f64>>,
    /// The paper's method.
    pub blurred: Vec<Array2<f64>>,
    /// Its time band (exposure fraction covered by moving layers).
    pub time: Array2<f64>,
    /// The stationary layer's depth.
    pub depth: Array2<f64>,
    /// The reference.
    pub reference: Option<Vec<Array2<f64>>>,
    /// The hybrid image and the predicted error map of the paper's method, when asked for.
    pub hybrid: Option<(Vec<Array2<f64>>, Array2<f64>)>,
}

/// The paper's method on a scene: the border stage 2 needs, stage 1's one pass (typed samples
/// and the instantaneous image they add up to), and stage 2.
pub fn stages(scene: &Scene, settings: &Settings) -> Result<Processed> {
    let margin = overscan(scene, settings)?;
    let first = Renderer::with_margin(scene, margin).first_pass()?;
    process(scene, &first, settings)
}

/// Runs the scene without writing anything.
pub fn compute(scene: &Scene, name: &str, opts: &Options) -> Result<(Images, Summary)> {
    if let Some(n) = opts.reference {
        Renderer::new(scene).check_reference(n)?;
    }
    let start = std::time::Instant::now();
    let p = stages(scene, &opts.settings)?;
    let seconds_paper = start.elapsed().as_secs_f64();
    let hybrid = opts.hybrid.map(|h| hybrid(scene, &p, &h)).transpose()?;
    let reference = match opts.reference {
        Some(n) => {
            let start = std::time::Instant::now();
            let r = Renderer::new(scene).render_reference(n, opts.seed)?;
            Some((r, start.elapsed().as_secs_f64()))
        }
        None => None,
    };
    let blurred: Vec<Array2<f64>> = p.merged.rgb.to_vec();
    let summary = Summary {
        scene: name.to_string(),
        width: scene.camera.width,
        height: scene.camera.height,
        threads: rayon::current_num_threads(),
        seconds_paper,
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
            ..HybridSummary::of(h, o.tolerance, seconds_paper)
        }),
    };
    Ok((
        Images {
            instantaneous: p.instantaneous,
            blurred,
            time: p.merged.time,
            depth: p.layers[0].depth.clone(),
            reference: reference.map(|r| r.0),
            hybrid: hybrid.map(|h| (h.rgb.to_vec(), h.prediction.error)),
        },
        summary,
    ))
}

fn png(bands: &[Array2<f64>], path: &Path) -> Result<Vec<u8>> {
    io::picture_bytes(
        &io::Picture {
            bands: bands.to_vec(),
            alpha: None,
            encoding: io::Encoding::Srgb8,
        },
        path,
    )
}

/// The largest error-map value shown as the brightest colour.
pub const ERROR_MAP_MAX: f64 = 0.25;

/// The error map as a figure: each pixel's RMS error over R, G, B (linear light), black 0 to pale
/// yellow [`ERROR_MAP_MAX`], with pixel axes and a colour bar. The exact values are the `error`
/// layer of `render.exr`.
fn error_png(error: &Array2<f64>, title: &str) -> Result<Vec<u8>> {
    use crate::plot::{Axis, ColourMap, MapScale, Ramp};
    let (h, w) = error.dim();
    ColourMap {
        values: error,
        zoom: 1,
        title: title.into(),
        x: Axis::pixels(w, "x (pixels)"),
        y: Axis::pixels(h, "y (pixels, down)"),
        scale: MapScale::Linear { max: ERROR_MAP_MAX },
        ramp: Ramp::Inferno,
        bar_label: "RMS error over R, G, B (linear light; brighter clips)".into(),
    }
    .png()
}

/// Writes a run's files into `dir`: `instantaneous.png`, `blurred.png`, and with a reference
/// `reference.png` and `error.png` (per-pixel RMS error of the blurred image as a figure with a
/// colour bar: black 0 → yellow [`ERROR_MAP_MAX`]); `render.exr` with layers `blurred` (R, G, B, `time`, `Z`; first, so a reader
/// of only the first part gets the main result), `instantaneous`, `reference`, `error` (unless `exr` is false: the demo keeps its folder small);
/// with a hybrid render `hybrid.png`, `predicted-error.png` (the same scale as `error.png`) and
/// their layers `hybrid` and `predicted-error`; `summary.json`. The files are written as a set (all or none), and any of [`RUN_FILES`] an
/// earlier run left that this one does not write is removed.
pub fn write(dir: &Path, images: &Images, summary: &Summary, exr: bool) -> Result<()> {
    let mut files: Vec<(String, Vec<u8>)> = vec![
        (
            "instantaneous.png".into(),
            png(&images.instantaneous, Path::new("i.png"))?,
        ),
        ("blurred.png".into(), png(&images.blurred, Path::new("b.png"))?),
    ];
    let err = images.reference.as_ref().map(|r| error_map(&images.blurred, r));
    // The main result first: tools that read one part of a multi-part file (OpenCV) see it.
    let mut layers: Vec<crate::io::NamedLayer> = vec![
        (
            "blurred".into(),
            vec![
                ("R", &images.blurred[0]),
                ("G", &images.blurred[1]),
                ("B", &images.blurred[2]),
                ("time", &images.time),
                ("Z", &images.depth),
            ],
        ),
        (
            "instantaneous".into(),
            vec![
                ("R", &images.instantaneous[0]),
                ("G", &images.instantaneous[1]),
                ("B", &images.instantaneous[2]),
            ],
        ),
    ];
    if let (Some(r), Some(e)) = (&images.reference, &err) {
        files.push(("reference.png".into(), png(r, Path::new("r.png"))?));
        files.push(("error.png".into(), error_png(e, "|blurred − reference| per pixel")?));
        layers.push(("reference".into(), vec![("R", &r[0]), ("G", &r[1]), ("B", &r[2])]));
        layers.push(("error".into(), vec![("Y", e)]));
    }
    if let Some((h, predicted)) = &images.hybrid {
        files.push(("hybrid.png".into(), png(h, Path::new("h.png"))?));
        files.push((
            "predicted-error.png".into(),
            error_png(predicted, "predicted |blurred − truth| per pixel (no reference)")?,
        ));
        layers.push(("hybrid".into(), vec![("R", &h[0]), ("G", &h[1]), ("B", &h[2])]));
        layers.push(("predicted-error".into(), vec![("Y", predicted)]));
    }
    if exr {
        files.push(("render.exr".into(), io::multilayer_exr(&layers)?));
    }
    let json = serde_json::to_string_pretty(summary).map_err(|e| crate::Error::Unsupported(e.to_string()))?;
    files.push(("summary.json".into(), json.into_bytes()));
    let set: Vec<(std::path::PathBuf, Vec<u8>)> = files.into_iter().map(|(n, b)| (dir.join(n), b)).collect();
    io::write_set(&set)?;
    // A folder reused from an earlier run keeps nothing this run did not write.
    for stale in RUN_FILES {
        let path = dir.join(stale);
        if !set.iter().any(|(p, _)| *p == path) && path.is_file() {
            std::fs::remove_file(&path).map_err(|e| crate::Error::Io {
                path: path.clone(),
                message: e.to_string(),
            })?;
        }
    }
    Ok(())
}

/// Every file [`write()`] may put in a run's folder.
pub const RUN_FILES: [&str; 8] = [
    "instantaneous.png",
    "blurred.png",
    "hybrid.png",
    "predicted-error.png",
    "reference.png",
    "error.png",
    "render.exr",
    "summary.json",
];
