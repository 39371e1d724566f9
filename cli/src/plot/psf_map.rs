//! The PSF heat map (`blurlab psf … --out FILE.png`).

use super::{Axis, ColourMap, MapScale, Ramp};
use blurlab::error::Result;
use blurlab::psf::Psf;

/// A PNG heat map of `psf`'s weights, each cell `zoom` screen pixels, with axes in pixels of
/// displacement (zero where the origin is) and a colour bar of the weight per cell.
pub fn heatmap_png(psf: &Psf, specs: &[String], zoom: u32) -> Result<Vec<u8>> {
    let (w, h) = psf.size();
    let [ox, oy] = psf.origin();
    let p = psf.pitch();
    let max = psf.weights().iter().cloned().fold(0.0, f64::max);
    ColourMap {
        values: psf.weights(),
        zoom,
        title: format!("PSF {}", specs.join(" ")),
        x: Axis {
            first: -ox * p,
            last: (w as f64 - ox) * p,
            label: "x displacement (pixels)".into(),
        },
        y: Axis {
            first: -oy * p,
            last: (h as f64 - oy) * p,
            label: "y displacement (pixels, down)".into(),
        },
        scale: MapScale::Linear { max },
        ramp: Ramp::Inferno,
        bar_label: "weight per cell (the weights sum to 1)".into(),
    }
    .png()
}
