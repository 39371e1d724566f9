//! Scenes: a built-in scene or a scene file rendered end to end (`blurlab render SCENE --out
//! folder`), its images returned as arrays instead of files.

use crate::arrays::planes_out;
use blurlab::blur::{HybridOptions, Settings};
use blurlab::error::positive;
use blurlab::pipeline::{self, Images};
use blurlab::scene::{Limits, Scene, BUILTIN};
use blurlab::Error;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The built-in scenes: `(name, what it shows)`.
#[pyfunction]
pub(crate) fn scenes() -> Vec<(&'static str, &'static str)> {
    BUILTIN.iter().map(|(name, about, _)| (*name, *about)).collect()
}

/// What `render` is asked for besides the scene, checked as `blurlab render` checks its flags.
struct Request {
    reference: Option<u32>,
    seed: u64,
    pixel_error: Option<f64>,
    probes: Option<usize>,
    max_variance: f64,
    band_displacement: f64,
    focal_plane: Option<f64>,
}

impl Request {
    /// The pipeline's options.
    fn options(&self) -> blurlab::Result<pipeline::Options> {
        if let Some(n) = self.reference {
            if !(1..=4096).contains(&n) {
                return Err(Error::invalid("reference", n, "1..=4096 time samples"));
            }
        }
        if let Some(d) = self.focal_plane {
            if !(d.is_finite() && d > 0.0 && d <= 1.0) {
                return Err(Error::invalid("focal_plane", d, "a cut-off in (0, 1] cycles per pixel"));
            }
        }
        let hybrid = self
            .pixel_error
            .map(|e| -> blurlab::Result<HybridOptions> {
                let mut h = HybridOptions::at(positive("pixel_error", e)?);
                h.probes = self.probes.unwrap_or(h.probes);
                h.seed = self.seed;
                Ok(h)
            })
            .transpose()?;
        if let (Some(k), None) = (self.probes, self.pixel_error) {
            return Err(Error::invalid(
                "probes",
                k,
                "no value without pixel_error (it sets the hybrid's probes)",
            ));
        }
        Ok(pipeline::Options {
            hybrid,
            reference: self.reference,
            seed: self.seed,
            settings: Settings {
                max_variance: positive("max_variance", self.max_variance)?,
                band_displacement: positive("band_displacement", self.band_displacement)?,
                focal_plane: self.focal_plane,
                costs: blurlab_cli::calibration::costs()?,
                ..Default::default()
            },
        })
    }
}

/// `blurlab render SCENE`: the scene (a built-in's name or a scene file's path) rendered by the
/// paper's method, with the distribution-ray-traced `reference` (time samples per sub-pixel
/// sample) and the hybrid (`pixel_error`) on request. Returns `{"instantaneous", "blurred",
/// "reference", "hybrid": [R, G, B planes] or None, "time", "depth", "hybrid_error": plane or
/// None, "summary": the JSON `summary.json` holds}`.
#[pyfunction]
#[pyo3(signature = (scene, reference=None, seed=1, pixel_error=None, probes=None, max_variance=0.5, band_displacement=0.1, focal_plane=None, max_resolution=blurlab::scene::MAX_RESOLUTION))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn render<'py>(
    py: Python<'py>,
    scene: PathBuf,
    reference: Option<u32>,
    seed: u64,
    pixel_error: Option<f64>,
    probes: Option<usize>,
    max_variance: f64,
    band_displacement: f64,
    focal_plane: Option<f64>,
    max_resolution: u32,
) -> PyResult<Bound<'py, PyDict>> {
    let request = Request {
        reference,
        seed,
        pixel_error,
        probes,
        max_variance,
        band_displacement,
        focal_plane,
    };
    let (images, summary) = crate::calls::run(py, || {
        let opts = request.options()?;
        if max_resolution == 0 {
            return Err(Error::invalid("max_resolution", 0, "a cap of at least 1 pixel a side"));
        }
        let s = Scene::load_or_builtin_with(&scene, &Limits { max_resolution })?;
        let name = scene
            .file_stem()
            .map_or("scene".into(), |n| n.to_string_lossy().to_string());
        let (images, summary) = pipeline::compute(&s, &name, &opts)?;
        let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::Unsupported(e.to_string()))?;
        Ok((images, json))
    })?;
    images_dict(py, images, summary)
}

/// A render's images for Python, each moved into numpy.
fn images_dict(py: Python<'_>, images: Images, summary: String) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("instantaneous", planes_out(py, images.instantaneous.into_planes()))?;
    d.set_item("blurred", planes_out(py, images.blurred.into_planes()))?;
    d.set_item("reference", images.reference.map(|r| planes_out(py, r.into_planes())))?;
    let (hybrid, error) = match images.hybrid {
        Some((h, e)) => (Some(planes_out(py, h.into_planes())), Some(e.into_pyarray(py))),
        None => (None, None),
    };
    d.set_item("hybrid", hybrid)?;
    d.set_item("hybrid_error", error)?;
    d.set_item("time", images.time.into_pyarray(py))?;
    d.set_item("depth", images.depth.into_pyarray(py))?;
    d.set_item("summary", summary)?;
    Ok(d)
}
