//! A render's folder (`blurlab render SCENE --out DIR`, the demo's figures): the images as sRGB
//! PNGs, the error maps as figures, every layer in one linear multi-layer OpenEXR file and the
//! summary as JSON, written as one set.

use blurlab::bands::Bands;
use blurlab::error::Result;
use blurlab::io;
use blurlab::metrics::error_map;
use blurlab::pipeline::{Images, Summary};
use ndarray::Array2;
use std::path::Path;

fn png(bands: &Bands, path: &Path) -> Result<Vec<u8>> {
    io::picture_bytes(
        &io::Picture {
            bands: bands.clone(),
            alpha: None,
            encoding: io::Encoding::Srgb8,
        },
        path,
    )
}

/// The brightest colour of the error maps: the 99th percentile of the non-zero errors of the
/// maps drawn together (the measured and the predicted one share a scale, so they compare by
/// eye), rounded up to 1, 2 or 5 × 10ᵏ; the few brighter pixels clip, as the colour bar says.
/// A fixed 0.25 had left maps of errors near 0.01 black, and the largest error alone (one noisy
/// reference pixel) did too.
pub fn error_map_max<'a>(maps: impl IntoIterator<Item = &'a Array2<f64>>) -> f64 {
    let mut errors: Vec<f64> = maps
        .into_iter()
        .flat_map(|m| m.iter().copied())
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    if errors.is_empty() {
        return 1.0;
    }
    errors.sort_by(f64::total_cmp);
    let top = errors[(errors.len() - 1) * 99 / 100];
    let decade = 10f64.powf(top.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|v| *v >= top)
        .unwrap_or(10.0 * decade)
}

/// The error map as a figure: each pixel's RMS error over R, G, B (linear light), black 0 to pale
/// yellow `max`, with pixel axes and a colour bar. The exact values are the `error` layer of
/// `render.exr`.
fn error_png(error: &Array2<f64>, title: &str, max: f64) -> Result<Vec<u8>> {
    use crate::plot::{Axis, ColourMap, MapScale, Ramp};
    let (h, w) = error.dim();
    let clips = error.iter().any(|v| *v > max);
    ColourMap {
        values: error,
        zoom: 1,
        title: title.into(),
        x: Axis::pixels(w, "x (pixels)"),
        y: Axis::pixels(h, "y (pixels, down)"),
        scale: MapScale::Linear { max },
        ramp: Ramp::Inferno,
        bar_label: format!(
            "RMS error over R, G, B (linear light{})",
            if clips { "; brighter clips" } else { "" }
        ),
    }
    .png()
}

/// Writes a run's files into `dir`: `instantaneous.png`, `blurred.png`, and with a reference
/// `reference.png` and `error.png` (per-pixel RMS error of the blurred image as a figure with a
/// colour bar: black 0 → yellow at [`error_map_max`]); `render.exr` with layers `blurred` (R, G, B, `time`, `Z`; first, so a reader
/// of only the first part gets the main result), `instantaneous`, `reference`, `error` (unless `exr` is false: the demo keeps its folder small);
/// with a hybrid render `hybrid.png`, `predicted-error.png` (the same scale as `error.png`) and
/// their layers `hybrid` and `predicted-error`; `summary.json`. The folder is replaced as a
/// whole ([`io::replace_folder`]): any of [`RUN_FILES`] an earlier run left that this one does
/// not write is gone, other files and subfolders there are kept.
pub fn write(dir: &Path, images: &Images, summary: &Summary, exr: bool) -> Result<()> {
    let mut files: Vec<(String, Vec<u8>)> = vec![
        (
            "instantaneous.png".into(),
            png(&images.instantaneous, Path::new("i.png"))?,
        ),
        ("blurred.png".into(), png(&images.blurred, Path::new("b.png"))?),
    ];
    let err = images.reference.as_ref().map(|r| error_map(&images.blurred, r));
    let max = error_map_max(err.iter().chain(images.hybrid.iter().map(|(_, p)| p)));
    // The main result first: tools that read one part of a multi-part file (OpenCV) see it.
    let mut layers: Vec<io::NamedLayer> = vec![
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
        files.push((
            "error.png".into(),
            error_png(e, "|blurred − reference| per pixel", max)?,
        ));
        layers.push(("reference".into(), vec![("R", &r[0]), ("G", &r[1]), ("B", &r[2])]));
        layers.push(("error".into(), vec![("Y", e)]));
    }
    if let Some((h, predicted)) = &images.hybrid {
        files.push(("hybrid.png".into(), png(h, Path::new("h.png"))?));
        files.push((
            "predicted-error.png".into(),
            error_png(predicted, "predicted |blurred − truth| per pixel (no reference)", max)?,
        ));
        layers.push(("hybrid".into(), vec![("R", &h[0]), ("G", &h[1]), ("B", &h[2])]));
        layers.push(("predicted-error".into(), vec![("Y", predicted)]));
    }
    if exr {
        files.push(("render.exr".into(), io::multilayer_exr(&layers)?));
    }
    let json = serde_json::to_string_pretty(summary).map_err(|e| blurlab::Error::Unsupported(e.to_string()))?;
    files.push(("summary.json".into(), json.into_bytes()));
    // The folder is replaced as a whole: a reader or a `kill -9` finds the old set or this one.
    io::replace_folder(dir, &files, &RUN_FILES)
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
