//! A whole [`Model`] rasterised: motion (or the between-the-lens moving disc) ⊛ disc ⊛ Gaussian ⊛
//! focal plane, each factor rasterised on its own and cascaded by discrete convolution (THEORY §3).

use super::cascade::cascade;
use super::disc;
use super::motion::rasterise_motion;
use super::path::Path;
use super::raster::{Options, Psf};
use super::spec::Model;
use crate::error::Result;

/// Rasterises a whole model: motion (or the between-the-lens moving disc) ⊛ disc ⊛ Gaussian ⊛
/// focal plane.
pub fn build(model: &Model, opts: &Options) -> Result<Psf> {
    opts.validate()?;
    let shutter = model.shutter.clone().unwrap_or_default().compile("shutter")?;
    let reference = match model.reference {
        None => shutter.window().0,
        Some(t) => crate::error::finite("reference", t)?,
    };
    let path = match &model.motion {
        Some(p) => p.compile("motion")?,
        None => Path::Polynomial {
            v0: [0.0; 2],
            a: [0.0; 2],
        },
    };
    // The first factor carries the requested sub-pixel phase; later factors are centred on a
    // cell so that the discrete cascade (origins add at cell centres) keeps that phase exactly.
    let centred = opts.centred();
    let mut parts = vec![];
    let next = |parts: &Vec<Psf>| if parts.is_empty() { *opts } else { centred };
    let blades = shutter.has_blades();
    if model.motion.is_some()
        || (model.disc.is_none() && model.gauss.is_none() && model.focal_plane.is_none())
        || (blades && model.disc.is_some())
    {
        let o = next(&parts);
        parts.push(match &model.disc {
            Some(d) if blades => disc::rasterise_moving_disc(d, &path, &shutter, reference, &o)?,
            _ => rasterise_motion(&path, &shutter, reference, &o)?,
        });
    }
    if let (Some(d), false) = (&model.disc, blades) {
        let o = next(&parts);
        parts.push(d.rasterise(&o)?);
    }
    if let Some(g) = &model.gauss {
        let o = next(&parts);
        parts.push(g.rasterise(&o)?);
    }
    if let Some(f) = &model.focal_plane {
        let o = next(&parts);
        parts.push(f.rasterise(&o)?);
    }
    let mut psf = parts.remove(0);
    for p in parts {
        psf = cascade(&psf, &p, opts)?;
    }
    Ok(psf)
}
