//! What may bias a measured edge, in words: clipping at the code range's ends and a step barely
//! above the noise. The CLI prints these after the figures; the Python module returns them.

use super::{Roi, Sfr};
use ndarray::{s, Array2};

/// Share of a region's pixels at one end of the code range from which the edge is called clipped.
const CLIPPED_SHARE: f64 = 0.01;

/// Smallest step between the ESF's plateaus, in noise deviations, below which the contrast is
/// called low.
const LOW_CONTRAST: f64 = 20.0;

/// What may bias the SFR `sfr` measured in `roi` of `image`: pixels at the code range's ends
/// (`coded`: the picture came from integer codes, so 0 and 1 are the ends), and a step barely
/// above the noise.
pub fn warnings(image: &Array2<f64>, roi: Roi, sfr: &Sfr, coded: bool) -> Vec<String> {
    let region = image.slice(s![roi.y..roi.y + roi.h, roi.x..roi.x + roi.w]);
    let mut out = vec![];
    if coded {
        let n = region.len() as f64;
        let top = region.iter().filter(|&&v| v >= 1.0 - 1e-9).count() as f64 / n;
        let bottom = region.iter().filter(|&&v| v <= 1e-12).count() as f64 / n;
        for (share, end) in [(top, "top"), (bottom, "bottom")] {
            if share >= CLIPPED_SHARE {
                out.push(format!(
                    "clipped: {:.0} % of the region's pixels are at the {end} code, so the ESF's plateau there is cut and the SFR is biased (lower the exposure, or pick a region away from it)",
                    100.0 * share
                ));
            }
        }
    }
    // The step between the ESF's two ends against the noise per pixel.
    let esf = &sfr.esf;
    let ends = esf.len().min(16) / 2;
    if ends > 0 {
        let mean = |v: &[[f64; 2]]| v.iter().map(|p| p[1]).sum::<f64>() / v.len() as f64;
        let step = (mean(&esf[esf.len() - ends..]) - mean(&esf[..ends])).abs();
        if step < LOW_CONTRAST * sfr.noise {
            out.push(format!(
                "low contrast: the edge's step {step:.3e} is {:.1} times the noise σ {:.2e} a pixel; the SFR's noise interval is wide",
                step / sfr.noise,
                sfr.noise
            ));
        }
    }
    out
}
