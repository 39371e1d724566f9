//! How a rasterised PSF is described beside its `.npy` file: a JSON sidecar with the grid's
//! origin, pitch and size, its sum and centroid, its L1 error bound and the model it came from.

use super::raster::Psf;
use super::spec::Model;
use crate::error::{Error, Result};

/// The sidecar JSON of `psf`, rasterised from `model` given as `specs` on the command line.
pub fn sidecar_json(psf: &Psf, model: &Model, specs: &[String]) -> Result<String> {
    let sidecar = serde_json::json!({
        "origin": psf.origin(),
        "pitch": psf.pitch(),
        "size": [psf.size().0, psf.size().1],
        "sum": psf.sum(),
        "centroid_px": psf.centroid(),
        "error_bound_l1": psf.error_bound(),
        "layout": "float64, rows are y; cell (i, j) covers [i, i+1) x [j, j+1) grid units; origin is displacement zero",
        "model": model,
        "specs": specs,
    });
    serde_json::to_string_pretty(&sidecar).map_err(|e| Error::Unsupported(e.to_string()))
}
