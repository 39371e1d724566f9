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
        "size": { "width": psf.size().0, "height": psf.size().1 },
        "shape": [psf.size().1, psf.size().0],
        "sum": psf.sum(),
        "centroid_px": psf.centroid(),
        "error_bound_l1": psf.error_bound(),
        "layout": "float64, shape [rows, columns] = [height, width], rows are y (down), columns x (right); cell (i, j) covers [i, i+1) x [j, j+1) grid units; origin [x, y] is displacement zero in grid units; pitch is pixels per grid unit",
        "model": model,
        "specs": specs,
    });
    serde_json::to_string_pretty(&sidecar).map_err(|e| Error::Unsupported(e.to_string()))
}

/// The comment lines a PSF's CSV starts with: what the numbers are and where displacement zero
/// is, so the file stands on its own.
pub fn csv_header(psf: &Psf, specs: &[String]) -> Vec<String> {
    let (w, h) = psf.size();
    vec![
        format!("blurlab PSF {}", specs.join(" ")),
        format!("{h} rows (y, down) x {w} columns (x, right); cell (i, j) covers [i, i+1) x [j, j+1) grid units"),
        format!(
            "origin (displacement zero) x = {}, y = {} grid units; pitch {} px per grid unit; weights sum to {:.15}",
            psf.origin()[0],
            psf.origin()[1],
            psf.pitch(),
            psf.sum()
        ),
    ]
}
