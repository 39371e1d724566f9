//! Cascade of PSFs (THEORY §1, the paper's figure 5): discrete convolution, so the pixel-grid transfer
//! functions multiply exactly. Each factor carries its own pixel aperture; rasterise with
//! `supersample > 1` to approach the continuous cascade (the extra apertures tend to 1 as
//! `sinc(u/s)`).

use super::raster::{Options, Psf};
use crate::error::{Error, Result};
use ndarray::Array2;

/// `a ⊛ b` on their common grid. Zero weights of `a` are skipped, so a thin motion PSF costs its
/// path length times `b`'s size. Origins add (cell centres: `o = oa + ob − ½`); error bounds add
/// (both factors have unit L1 norm).
pub fn cascade(a: &Psf, b: &Psf, opts: &Options) -> Result<Psf> {
    if a.pitch() != b.pitch() {
        return Err(Error::Unsupported(format!(
            "cascade of PSFs with pitches {} and {}",
            a.pitch(),
            b.pitch()
        )));
    }
    let (aw, ah) = a.size();
    let (bw, bh) = b.size();
    let (w, h) = (aw + bw - 1, ah + bh - 1);
    for (extent, axis) in [(w, "x"), (h, "y")] {
        let px = (extent as f64 * a.pitch()).ceil() as usize;
        if px > opts.max_extent {
            return Err(Error::TooLarge {
                extent: px as f64,
                axis,
                cap: opts.max_extent,
            });
        }
    }
    let mut out = Array2::<f64>::zeros((h, w));
    let bwts = b.weights();
    for ((j, i), &wa) in a.weights().indexed_iter() {
        if wa == 0.0 {
            continue;
        }
        let mut view = out.slice_mut(ndarray::s![j..j + bh, i..i + bw]);
        view.scaled_add(wa, bwts);
    }
    let origin = [a.origin()[0] + b.origin()[0] - 0.5, a.origin()[1] + b.origin()[1] - 0.5];
    Ok(Psf::new(out, origin, a.pitch(), a.error_bound() + b.error_bound()))
}
