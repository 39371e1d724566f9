//! Measuring what a user brings: the slanted-edge SFR of a picture, and a kernel held against a
//! model (or identified when no model is given).

use crate::arrays::planes_in;
use blurlab::check::{fit, Gap, Storage};
use blurlab::psf::Model;
use blurlab::sfr::{measure, measurement_regions, warnings, FoundEdge, Roi, Sfr, SfrOptions};
use blurlab::Error;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The channel `sfr --channel` measures: `y` the Rec. 709 luminance of R, G, B; `r`, `g`, `b` a
/// colour plane; a grey picture's one plane for any of them.
fn channel(planes: Vec<ndarray::Array2<f64>>, name: &str) -> blurlab::Result<ndarray::Array2<f64>> {
    let picture = blurlab::io::Picture {
        bands: blurlab::bands::Bands::new(planes)?,
        alpha: None,
        encoding: blurlab::io::Encoding::LinearF32,
    };
    let b = &picture.bands;
    if b.len() < 3 {
        return Ok(b[0].clone());
    }
    Ok(match name {
        "r" => b[0].clone(),
        "g" => b[1].clone(),
        "b" => b[2].clone(),
        "y" => picture.luminance(),
        other => return Err(Error::invalid("channel", other, "one of y, r, g, b")),
    })
}

/// `blurlab sfr`: each edge's measurement as a dict (in the order `sfr` numbers them). Without
/// `roi` the picture's slanted edges are found as the command line finds them; `coded` says the
/// picture came from integer codes (so 0 and 1 are the code range's ends, for the clipping
/// warning).
#[pyfunction]
#[pyo3(signature = (planes, channel_name="y", roi=None, fit=1, coded=false))]
pub(crate) fn sfr<'py>(
    py: Python<'py>,
    planes: Vec<PyReadonlyArray2<'py, f64>>,
    channel_name: &str,
    roi: Option<(usize, usize, usize, usize)>,
    fit: usize,
    coded: bool,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let planes = planes_in("image", &planes).map_err(crate::calls::to_py)?;
    let edges = crate::calls::run(py, || {
        if !(1..=2).contains(&fit) {
            return Err(Error::invalid("fit", fit, "1 (a line) or 2 (a quadratic)"));
        }
        let image = channel(planes, channel_name)?;
        let regions: Vec<(Roi, Option<FoundEdge>)> = match roi {
            Some((x, y, w, h)) => vec![(Roi { x, y, w, h }, None)],
            None => {
                let found = measurement_regions(&image)?;
                if found.is_empty() {
                    return Err(Error::invalid(
                        "image",
                        format!("{}×{}", image.dim().1, image.dim().0),
                        format!(
                            "a picture holding a straight edge between two tones, {}°–{}° from an axis and at least {} px long (none was found; give roi=(x, y, w, h) for one)",
                            blurlab::sfr::SLANTS.0,
                            blurlab::sfr::SLANTS.1,
                            blurlab::sfr::MIN_RUN
                        ),
                    ));
                }
                found.into_iter().map(|(r, e)| (r, Some(e))).collect()
            }
        };
        regions
            .into_iter()
            .map(|(r, found)| {
                let s = measure(&image, r, SfrOptions { degree: fit })?;
                let w = warnings(&image, r, &s, coded);
                Ok((r, found, s, w))
            })
            .collect::<blurlab::Result<Vec<_>>>()
    })?;
    edges
        .into_iter()
        .map(|(r, found, s, w)| edge_dict(py, r, found, &s, w))
        .collect()
}

/// One measured edge for Python.
fn edge_dict<'py>(
    py: Python<'py>,
    r: Roi,
    found: Option<FoundEdge>,
    s: &Sfr,
    w: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let column =
        |f: &dyn Fn(&blurlab::sfr::SfrPoint) -> f64| s.points.iter().map(f).collect::<Vec<f64>>().into_pyarray(py);
    d.set_item("frequency", column(&|p| p.frequency))?;
    d.set_item("sfr", column(&|p| p.sfr))?;
    d.set_item("noise_sd", column(&|p| p.noise_sd))?;
    d.set_item("cut_shift", column(&|p| p.cut_shift))?;
    d.set_item("interval95", s.noise_interval(0.95).into_pyarray(py))?;
    d.set_item("mtf50", s.mtf50())?;
    d.set_item("mtf50p", s.mtf50p())?;
    d.set_item("mtf10", s.mtf10())?;
    d.set_item("nyquist", s.at(0.5))?;
    d.set_item("angle", s.angle_deg)?;
    d.set_item("horizontal", s.horizontal)?;
    d.set_item("rows", s.rows)?;
    d.set_item("noise", s.noise)?;
    d.set_item("window_bound", s.window_bound)?;
    d.set_item("max_gap", s.max_gap)?;
    let pairs = |v: &[[f64; 2]]| {
        let (a, b): (Vec<f64>, Vec<f64>) = v.iter().map(|p| (p[0], p[1])).unzip();
        (a.into_pyarray(py), b.into_pyarray(py))
    };
    d.set_item("esf", pairs(&s.esf))?;
    d.set_item("lsf", pairs(&s.lsf))?;
    d.set_item("roi", (r.x, r.y, r.w, r.h))?;
    if let Some(e) = found {
        let f = PyDict::new(py);
        f.set_item("centre", e.centre)?;
        f.set_item("direction", e.direction_deg)?;
        f.set_item("slant", e.slant_deg)?;
        f.set_item("length", e.length)?;
        d.set_item("found", f)?;
    } else {
        d.set_item("found", py.None())?;
    }
    d.set_item("warnings", w)?;
    Ok(d)
}

/// `blurlab check`: the kernel (rows are y, any sum; `float32` says it was stored in f32, whose
/// rounding enters the bound) against the model of `specs` with displacement zero at the
/// sub-pixel `origin`; without specs, against the best of the fitted families (all returned, best
/// first, each with its 95 % intervals).
#[pyfunction]
#[pyo3(signature = (kernel, specs=None, origin=(0.5, 0.5), float32=false))]
pub(crate) fn check<'py>(
    py: Python<'py>,
    kernel: PyReadonlyArray2<'py, f64>,
    specs: Option<Vec<String>>,
    origin: (f64, f64),
    float32: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let kernel = planes_in("kernel", &[kernel]).map_err(crate::calls::to_py)?.remove(0);
    let storage = if float32 { Storage::F32 } else { Storage::F64 };
    let (model, c, fits) = crate::calls::run(py, || {
        let phase = [origin.0, origin.1];
        blurlab::psf::Options {
            phase,
            ..Default::default()
        }
        .validate()?;
        let (model, phase, fits) = match &specs {
            Some(s) => (Model::from_specs(s)?, phase, None),
            None => {
                let fits = fit::fit(&kernel)?;
                (fits[0].model.clone(), fits[0].origin(), Some(fits))
            }
        };
        let c = blurlab::check::check(&kernel, storage, &model, phase)?;
        // With a model that fails, which family it is instead (as the command line diagnoses);
        // a kernel the fit cannot take leaves the list empty.
        let fits = match fits {
            Some(f) => f,
            None if !c.passed() => fit::fit(&kernel).unwrap_or_default(),
            None => vec![],
        };
        Ok((model, c, fits))
    })?;
    let d = PyDict::new(py);
    d.set_item("passed", c.passed())?;
    d.set_item("model", model.describe())?;
    let gap = |g: &Gap| -> PyResult<Bound<'py, PyDict>> {
        let x = PyDict::new(py);
        x.set_item("u", g.u)?;
        x.set_item("v", g.v)?;
        x.set_item("gap", g.gap)?;
        x.set_item("bound", g.bound)?;
        Ok(x)
    };
    d.set_item("worst", gap(&c.worst)?)?;
    d.set_item("largest", gap(&c.largest)?)?;
    d.set_item("sum", c.sum)?;
    d.set_item("negative", c.negative)?;
    d.set_item("fft", c.fft)?;
    d.set_item("method", &c.method)?;
    d.set_item("points", c.points)?;
    let fits = fits.iter().map(|f| fit_dict(py, f)).collect::<PyResult<Vec<_>>>()?;
    d.set_item("fits", fits)?;
    Ok(d)
}

/// One family's fit for Python: each estimate as `(value, half-width of its 95 % interval)`.
fn fit_dict<'py>(py: Python<'py>, f: &fit::Fit) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let e = |e: &fit::Estimate| (e.value, e.half_width);
    d.set_item("family", f.family.kind())?;
    d.set_item("model", f.model.describe())?;
    d.set_item("spec", f.describe())?;
    d.set_item("extent", e(&f.extent))?;
    d.set_item("angle", f.angle.as_ref().map(e))?;
    d.set_item("origin", (e(&f.phase[0]), e(&f.phase[1])))?;
    d.set_item("rms", f.rms)?;
    d.set_item("points", f.points)?;
    Ok(d)
}
