//! The PSF heat map (`blurlab psf … --out FILE.png`).

use super::{Axis, ColourMap, MapScale, Ramp};
use blurlab::error::Result;
use blurlab::psf::Psf;

/// The heat map's axes: the PSF's cells edge to edge, in pixels of displacement from its origin.
fn axes(psf: &Psf) -> (Axis, Axis) {
    let (w, h) = psf.size();
    let [ox, oy] = psf.origin();
    let p = psf.pitch();
    (
        Axis {
            first: -ox * p,
            last: (w as f64 - ox) * p,
            label: "x displacement (pixels)".into(),
        },
        Axis {
            first: -oy * p,
            last: (h as f64 - oy) * p,
            label: "y displacement (pixels, down)".into(),
        },
    )
}

/// A PNG heat map of `psf`'s weights, each cell `zoom` screen pixels, with axes in pixels of
/// displacement (zero where the origin is) and a colour bar of the weight per cell.
pub fn heatmap_png(psf: &Psf, specs: &[String], zoom: u32) -> Result<Vec<u8>> {
    let max = psf.weights().iter().cloned().fold(0.0, f64::max);
    let (x, y) = axes(psf);
    ColourMap {
        values: psf.weights(),
        zoom,
        title: format!("PSF {}", specs.join(" ")),
        x,
        y,
        scale: MapScale::Linear { max },
        ramp: Ramp::Inferno,
        bar_label: "weight per cell (the weights sum to 1)".into(),
    }
    .png()
}

#[cfg(test)]
mod tests {
    /// The heat map's axes run over the PSF's cells in pixels of displacement: a 4×1 box with
    /// its origin at (0.5, 0.5) spans x −0.5 … 3.5 and y −0.5 … 0.5, its cells exactly.
    #[test]
    fn the_heat_map_s_axes_are_the_psf_s_cells() {
        let psf = blurlab::psf::build(
            &blurlab::psf::Model::from_specs(&["uniform:length=3"]).unwrap(),
            &blurlab::psf::Options::default(),
        )
        .unwrap();
        let (x, y) = super::axes(&psf);
        assert_eq!((x.first, x.last, y.first, y.last), (-0.5, 3.5, -0.5, 0.5));
    }
}
