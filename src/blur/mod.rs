//! Stage 2, the motion-blur processor (THEORY §6, the paper's figure 6): stage 1's layers,
//! each moving layer blurred with its own PSF, merged by the time-and-depth buffer ([`merge()`]).
//!
//! Per moving object the PSF is the motion PSF of its image path `r'(t)` (its reference point
//! projected through the moving camera at [`Settings::path_steps`] times, joined piecewise
//! linearly; the PSF engine integrates time into pixels exactly on that path) under the scene's
//! shutter, cascaded with the thin lens's defocus disc at the object's depth and the optional
//! focal-plane shutter. R, G, B, the time band, the depth band and the gain and loss bands are
//! convolved together through the planner on the layer's region of interest only. A moving
//! camera or a thin lens blurs the stationary layer too, by regions.
//!
//! Inside the folder (its files are private; what a user calls is re-exported here):
//! `overscan` (how much border stage 1 renders) → `regions` (which rectangles of a layer get
//! which path and circle of confusion) → `bands` (a travelling curtain's output bands) → `layer`
//! (kernels, the window, the convolutions) → `merge` (the time-and-depth buffer and the
//! depth-of-field slices). Stage 2 uses the camera ([`crate::render::Projector`]), never the
//! tracer. After it: `predict` and `aliasing` (where its result errs, predicted without a
//! reference) and `hybrid` (re-rendering only there); these drive the tracer.

mod aliasing;
mod bands;
mod hybrid;
mod layer;
mod merge;
mod overscan;
mod predict;
mod regions;
mod settings;

pub use bands::band_lines;
pub use hybrid::{hybrid, Hybrid, HybridOptions, SEED_SALT};
pub use layer::blur_layer;
pub use merge::{merge, Blurred, Merged};
pub use overscan::overscan;
pub use predict::{predict, Prediction, DEFAULT_PROBES, MAX_PROBES};
pub use settings::{LayerReport, Settings};

use crate::bands::Bands;
use crate::error::{positive, Result};
use crate::render::{layers, FirstPass, Layer, Projector};
use crate::scene::Scene;
use ndarray::Array2;

/// Everything stage 2 produced, cropped back to the frame.
#[derive(Debug, Clone)]
pub struct Processed {
    /// The instantaneous image (R, G, B), stage 1's, reused.
    pub instantaneous: Bands,
    /// The layers before blurring.
    pub layers: Vec<Layer>,
    /// The layers after blurring (stationary first).
    pub blurred: Vec<Blurred>,
    /// The merged, blurred image.
    pub merged: Merged,
    /// Per layer, how it was blurred.
    pub reports: Vec<LayerReport>,
    /// Pixels rendered around the frame (see [`overscan()`]).
    pub margin: usize,
}

/// Stage 2 on stage 1's output: `first` must come from a renderer of `scene` with the margin
/// [`overscan()`] asks for (`Renderer::with_margin(scene, overscan(scene, settings)?)`).
pub fn process(scene: &Scene, first: &FirstPass, settings: &Settings) -> Result<Processed> {
    positive("relative-error", settings.relative_error)?;
    positive("max-variance", settings.max_variance)?;
    let margin = first.margin;
    let camera = Projector::with_margin(scene, margin);
    let moving: Vec<bool> = scene.objects.iter().map(|o| o.moves()).collect();
    let (w, h) = camera.size();
    let layers = layers(&first.samples, &moving, w, h)?;
    // Every layer's eleven planes, and each blurred one as it is made, are held against the
    // budget, so the convolutions' own predictions count them: without, a 59 × 572 rolling-shutter
    // render of 414 bands peaked 0.6 % above its largest prediction (found by the fuzzer).
    let planes = |n: usize| (n * 11 * w * h) as f64 * 8.0;
    let mut held = vec![crate::budget::hold(planes(layers.len()))];
    let mut reports = vec![];
    let mut blurred = vec![];
    for l in &layers {
        let (b, report) = layer::blur_layer(&camera, scene, l, settings)?;
        held.push(crate::budget::hold(planes(1)));
        blurred.push(b);
        reports.push(report);
    }
    let merged = merge(&blurred[0], &blurred[1..]);
    // Back to the frame asked for. What this function owns is cut in place (the frame is a view
    // into the same buffer, strided by the margin's width): copying every layer's eleven planes
    // into fresh memory had been most of stage 2's time on a large frame (0.9 s of 1.7 s on
    // `heavy` at 640 × 480, nearly all page faults).
    let (fw, fh) = (scene.camera.width as usize, scene.camera.height as usize);
    let crop = |a: &Array2<f64>| {
        a.slice(ndarray::s![margin..margin + fh, margin..margin + fw])
            .to_owned()
    };
    let cut = |a: Array2<f64>| a.slice_move(ndarray::s![margin..margin + fh, margin..margin + fw]);
    let cut_bands = |b: Bands| Bands::of(b.into_planes().into_iter().map(cut).collect());
    Ok(Processed {
        instantaneous: first.instantaneous.map(crop),
        layers: layers
            .into_iter()
            .map(|l| Layer {
                object: l.object,
                mirror: l.mirror,
                rgb: cut_bands(l.rgb),
                coverage: cut(l.coverage),
                depth: cut(l.depth),
                gain: cut_bands(l.gain),
                loss: cut_bands(l.loss),
            })
            .collect(),
        blurred: blurred.iter().map(|b| b.crop(margin, margin, fw, fh)).collect(),
        merged: Merged {
            rgb: cut_bands(merged.rgb),
            time: cut(merged.time),
        },
        reports,
        margin,
    })
}
