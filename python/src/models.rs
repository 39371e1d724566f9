//! Models: a PSF from specs, its transfer functions and MTF section, and a blur by a PSF or by a
//! kernel the user brings, with the planner's choice.

use crate::arrays::{planes_in, planes_out, Plane};
use blurlab::convolve::{blur_picture, Boundary, EngineKind, Kernel};
use blurlab::psf::{build, sidecar_json, Model, Options};
use blurlab::transfer::{grid::GridTransfer, Transfer};
use blurlab::Error;
use num_complex::Complex64;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One column of values handed to Python.
type Column<'py> = Bound<'py, numpy::PyArray1<f64>>;

/// The model of `specs`, displacement measured from `reference` if given.
fn model(specs: &[String], reference: Option<f64>) -> blurlab::Result<Model> {
    let mut m = Model::from_specs(specs)?;
    if let Some(t) = reference {
        m.reference = Some(blurlab::error::finite("reference", t)?);
    }
    Ok(m)
}

/// The rasterisation options, checked as `psf --origin --supersample --max-extent` are.
fn options(origin: (f64, f64), supersample: u32, max_extent: usize) -> blurlab::Result<Options> {
    let o = Options {
        phase: [origin.0, origin.1],
        supersample,
        max_extent,
    };
    o.validate()?;
    Ok(o)
}

/// `blurlab psf SPECS --out f.npy`: the weights (float64, rows are y) and the sidecar `f.json`
/// holds, as a JSON string (origin, pitch, sum, centroid, error bound, model).
#[pyfunction]
#[pyo3(signature = (specs, origin=(0.5, 0.5), supersample=1, max_extent=4096, reference=None))]
pub(crate) fn psf<'py>(
    py: Python<'py>,
    specs: Vec<String>,
    origin: (f64, f64),
    supersample: u32,
    max_extent: usize,
    reference: Option<f64>,
) -> PyResult<(Plane<'py>, String)> {
    let (weights, json) = crate::calls::run(py, || {
        let m = model(&specs, reference)?;
        let p = build(&m, &options(origin, supersample, max_extent)?)?;
        let json = sidecar_json(&p, &m, &specs)?;
        Ok((p.weights().clone(), json))
    })?;
    Ok((weights.into_pyarray(py), json))
}

/// The transfer function at frequencies `(u[k], v[k])` cycles per pixel: with `grid`, the
/// pixel-grid transfer function a rasterised PSF's DTFT equals, and the bound on what its
/// evaluation leaves out; without, the continuous `H`. Returns `(values, bounds or None)`.
#[pyfunction]
#[pyo3(signature = (specs, u, v, grid=false, origin=(0.5, 0.5), supersample=1, reference=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn transfer<'py>(
    py: Python<'py>,
    specs: Vec<String>,
    u: PyReadonlyArray1<'py, f64>,
    v: PyReadonlyArray1<'py, f64>,
    grid: bool,
    origin: (f64, f64),
    supersample: u32,
    reference: Option<f64>,
) -> PyResult<(Bound<'py, numpy::PyArray1<Complex64>>, Option<Column<'py>>)> {
    let (u, v) = (u.as_array().to_vec(), v.as_array().to_vec());
    let (values, bounds) = crate::calls::run(py, || {
        if u.len() != v.len() {
            return Err(Error::invalid(
                "v",
                format!("{} values", v.len()),
                format!("as many as u ({})", u.len()),
            ));
        }
        if let Some(f) = u.iter().chain(&v).find(|f| !f.is_finite()) {
            return Err(Error::invalid("f", f, "finite frequencies (cycles per pixel)"));
        }
        let m = model(&specs, reference)?;
        if grid {
            let g = GridTransfer::for_model(&m, &options(origin, supersample, 4096)?)?.ok_or_else(|| {
                Error::invalid(
                    "model",
                    m.describe(),
                    "a model with an analytic pixel-grid transfer function (see `blurlab validate`)",
                )
            })?;
            let (values, bounds): (Vec<Complex64>, Vec<f64>) = u.iter().zip(&v).map(|(&a, &b)| g.eval(a, b)).unzip();
            return Ok((values, Some(bounds)));
        }
        let h = Transfer::for_model(&m).ok_or_else(|| {
            Error::invalid(
                "model",
                m.describe(),
                "a model with a closed-form transfer function (see `blurlab validate`)",
            )
        })?;
        Ok((u.iter().zip(&v).map(|(&a, &b)| h.eval(a, b)).collect(), None))
    })?;
    Ok((values.into_pyarray(py), bounds.map(|b| b.into_pyarray(py))))
}

/// `blurlab mtf --csv`'s columns along `angle` degrees (default the motion's direction), `points` frequencies from 0 to the
/// baseband's edge: `{"u", "v", "f", "analytic", "grid", "numeric", "bound"}` (NaN where a model
/// has no closed form).
#[pyfunction]
#[pyo3(signature = (specs, angle=None, points=256, origin=(0.5, 0.5), supersample=1, reference=None))]
pub(crate) fn mtf_section<'py>(
    py: Python<'py>,
    specs: Vec<String>,
    angle: Option<f64>,
    points: usize,
    origin: (f64, f64),
    supersample: u32,
    reference: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let rows = crate::calls::run(py, || {
        if !(2..=100_000).contains(&points) {
            return Err(Error::invalid("points", points, "between 2 and 100000"));
        }
        let m = model(&specs, reference)?;
        let angle = blurlab::error::finite("angle", angle.unwrap_or_else(|| m.motion_direction()))?;
        Ok(blurlab::spectrum::mtf_section(&m, &options(origin, supersample, 4096)?, angle, points)?.1)
    })?;
    let column =
        |f: &dyn Fn(&blurlab::spectrum::MtfRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>().into_pyarray(py);
    let d = PyDict::new(py);
    d.set_item("u", column(&|r| r.u))?;
    d.set_item("v", column(&|r| r.v))?;
    d.set_item("f", column(&|r| r.u.hypot(r.v)))?;
    d.set_item("analytic", column(&|r| r.analytic.unwrap_or(f64::NAN)))?;
    d.set_item("grid", column(&|r| r.grid.unwrap_or(f64::NAN)))?;
    d.set_item("numeric", column(&|r| r.numeric))?;
    d.set_item("bound", column(&|r| r.bound.unwrap_or(f64::NAN)))?;
    Ok(d)
}

/// What to blur by: a model's PSF, or the user's kernel with displacement zero at a cell.
enum By {
    Specs(Vec<String>),
    Kernel(ndarray::Array2<f64>, (usize, usize)),
}

/// `blurlab blur`: the planes (linear light; `alpha`, if given, premultiplied and unpremultiplied
/// as the command line does) blurred by the PSF of `specs` or by `kernel` (rows are y,
/// displacement zero at `kernel_origin` = (column, row), default the centre cell), with `engine`
/// or the planner's choice for `tolerance` (the largest error relative to the peak). Returns the
/// planes, the alpha plane, and the plan as `{"engine", "reason", "estimates": [{"engine",
/// "supported", "seconds", "error"}], "explain"}`.
#[pyfunction]
#[pyo3(signature = (planes, specs=None, kernel=None, kernel_origin=None, alpha=None, boundary="reflect", tolerance=None, engine=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn blur<'py>(
    py: Python<'py>,
    planes: Vec<PyReadonlyArray2<'py, f64>>,
    specs: Option<Vec<String>>,
    kernel: Option<PyReadonlyArray2<'py, f64>>,
    kernel_origin: Option<(usize, usize)>,
    alpha: Option<PyReadonlyArray2<'py, f64>>,
    boundary: &str,
    tolerance: Option<f64>,
    engine: Option<String>,
) -> PyResult<(Vec<Plane<'py>>, Option<Plane<'py>>, Bound<'py, PyDict>)> {
    let by = match (specs, kernel) {
        (Some(s), None) => By::Specs(s),
        (None, Some(k)) => {
            let w = planes_in("kernel", &[k]).map_err(crate::calls::to_py)?.remove(0);
            let (h, wd) = w.dim();
            By::Kernel(w, kernel_origin.unwrap_or((wd / 2, h / 2)))
        }
        _ => {
            return Err(crate::calls::to_py(Error::invalid(
                "kernel",
                "both or neither",
                "PSF specs or a kernel array, one of them",
            )))
        }
    };
    let bands = planes_in("image", &planes).map_err(crate::calls::to_py)?;
    let alpha = alpha
        .map(|a| planes_in("alpha", &[a]).map(|mut v| v.remove(0)))
        .transpose()
        .map_err(crate::calls::to_py)?;
    let (out, plan, forced) = crate::calls::run(py, || {
        let boundary: Boundary = boundary.parse().map_err(|_| {
            let names: Vec<&str> = Boundary::ALL.iter().map(|b| b.name()).collect();
            Error::invalid("boundary", boundary, format!("one of {}", names.join(", ")))
        })?;
        let engine = engine
            .as_deref()
            .filter(|e| *e != "auto")
            .map(|e| {
                EngineKind::from_name(e).ok_or_else(|| {
                    let names: Vec<&str> = EngineKind::all().iter().map(|e| e.name()).collect();
                    Error::invalid("engine", e, format!("`auto` or one of {}", names.join(", ")))
                })
            })
            .transpose()?;
        let tolerance = tolerance.unwrap_or(blurlab::convolve::planner::DEFAULT_RELATIVE_ERROR);
        let kernel = match by {
            By::Specs(s) => Kernel::from_psf(&build(&Model::from_specs(&s)?, &Options::default())?)?,
            By::Kernel(w, anchor) => Kernel::new("kernel", w, anchor)?,
        };
        let picture = blurlab::io::Picture {
            bands: blurlab::bands::Bands::new(bands)?,
            alpha,
            encoding: blurlab::io::Encoding::LinearF32,
        };
        // The padded bands, the output and a transform's buffers, as `blur` checks them.
        let ((h, w), (kw, kh)) = (picture.bands.dim(), kernel.size());
        let padded = ((w + kw) * (h + kh) * picture.bands.len()) as f64;
        blurlab::budget::check("image", format!("{w}×{h}"), padded * 8.0 * 4.0)?;
        let costs = blurlab_cli::calibration::costs()?;
        let (out, plan) = blur_picture(
            &picture,
            &kernel,
            boundary,
            engine,
            tolerance,
            &costs,
            &mut blurlab::progress::Stages::new(),
        )?;
        Ok((out, plan, engine))
    })?;
    let used = forced.unwrap_or(plan.choice);
    let d = PyDict::new(py);
    d.set_item("engine", used.name())?;
    d.set_item("planned", plan.choice.name())?;
    let predicted = plan.estimates.iter().find(|e| e.engine == used).map(|e| e.error);
    d.set_item("predicted_error", predicted)?;
    d.set_item("explain", plan.explain())?;
    let estimates = plan
        .estimates
        .iter()
        .map(|e| {
            let row = PyDict::new(py);
            row.set_item("engine", e.engine.name())?;
            row.set_item("supported", e.supported)?;
            row.set_item("seconds", e.time)?;
            row.set_item("error", e.error)?;
            Ok(row)
        })
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("estimates", estimates)?;
    let alpha = out.alpha.map(|a| a.into_pyarray(py));
    Ok((planes_out(py, out.bands.into_planes()), alpha, d))
}
