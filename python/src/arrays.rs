//! Arrays across the boundary: float64 planes in (copied once into the library's owned arrays),
//! planes out (handed to numpy without a copy), integer code values decoded from sRGB exactly as
//! the command line decodes a PNG, and pictures read from files.

use blurlab::io;
use ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// One plane handed to Python.
pub(crate) type Plane<'py> = Bound<'py, PyArray2<f64>>;

/// The planes a Python call passed, as the library's arrays (`field` names them in errors): one
/// or more of one size, every value finite.
pub(crate) fn planes_in(field: &str, planes: &[PyReadonlyArray2<'_, f64>]) -> blurlab::Result<Vec<Array2<f64>>> {
    let Some(first) = planes.first() else {
        return Err(blurlab::Error::invalid(
            field,
            "no planes",
            "an image of at least one plane",
        ));
    };
    let dim = first.as_array().dim();
    if dim.0 == 0 || dim.1 == 0 {
        return Err(blurlab::Error::invalid(
            field,
            format!("{}×{}", dim.1, dim.0),
            "an image at least 1×1",
        ));
    }
    // The copy below, before it is made.
    blurlab::budget::check(
        field,
        format!("{}×{} × {} planes", dim.1, dim.0, planes.len()),
        (dim.0 * dim.1 * planes.len() * 8) as f64,
    )?;
    planes
        .iter()
        .map(|p| {
            let a = p.as_array();
            if let Some(v) = a.iter().find(|v| !v.is_finite()) {
                return Err(blurlab::Error::invalid(field, v, "finite values (no NaN or infinity)"));
            }
            Ok(a.to_owned())
        })
        .collect()
}

/// Planes for Python, each moved into a numpy array.
pub(crate) fn planes_out<'py>(py: Python<'py>, planes: Vec<Array2<f64>>) -> Vec<Plane<'py>> {
    planes.into_iter().map(|p| p.into_pyarray(py)).collect()
}

/// Integer code values `(rows, columns, channels)` of `bits` bits (8 or 16), 1–4 channels (grey,
/// grey and alpha, RGB, RGBA), decoded as the command line decodes a PNG of those codes: colour
/// from sRGB to linear light, alpha as it is, each code's value the `image` crate's own (so the
/// planes are bit for bit what `blurlab sfr` or `blur` would read from the file). Returns the
/// colour planes and the alpha plane, if any.
#[pyfunction]
pub(crate) fn decode_codes<'py>(
    py: Python<'py>,
    codes: PyReadonlyArray3<'py, u16>,
    bits: u32,
) -> PyResult<(Vec<Plane<'py>>, Option<Plane<'py>>)> {
    let a = codes.as_array();
    let (h, w, c) = a.dim();
    let raw: Vec<u16> = a.iter().copied().collect();
    let picture = decode(raw, (w, h, c), bits).map_err(crate::calls::to_py)?;
    let alpha = picture.alpha.map(|a| a.into_pyarray(py));
    Ok((planes_out(py, picture.bands.into_planes()), alpha))
}

/// [`decode_codes`]'s work.
fn decode(raw: Vec<u16>, (w, h, c): (usize, usize, usize), bits: u32) -> blurlab::Result<io::Picture> {
    use image::{DynamicImage as D, ImageBuffer as B};
    if w == 0 || h == 0 || w > io::MAX_IMAGE_SIDE as usize || h > io::MAX_IMAGE_SIDE as usize {
        return Err(blurlab::Error::invalid(
            "image",
            format!("{w}×{h}"),
            format!("an image from 1×1 to {0}×{0}", io::MAX_IMAGE_SIDE),
        ));
    }
    blurlab::budget::check("image", format!("{w}×{h}"), (w * h * (c + 1) * 8) as f64)?;
    let (w32, h32) = (w as u32, h as u32);
    let narrow = || raw.iter().map(|&v| v as u8).collect::<Vec<u8>>();
    let too_many = || {
        blurlab::Error::invalid(
            "image",
            format!("{c} channels"),
            "1 (grey), 2 (grey, alpha), 3 (RGB) or 4 (RGBA) channels",
        )
    };
    let img = match (bits, c) {
        (8, 1) => B::from_raw(w32, h32, narrow()).map(D::ImageLuma8),
        (8, 2) => B::from_raw(w32, h32, narrow()).map(D::ImageLumaA8),
        (8, 3) => B::from_raw(w32, h32, narrow()).map(D::ImageRgb8),
        (8, 4) => B::from_raw(w32, h32, narrow()).map(D::ImageRgba8),
        (16, 1) => B::from_raw(w32, h32, raw).map(D::ImageLuma16),
        (16, 2) => B::from_raw(w32, h32, raw).map(D::ImageLumaA16),
        (16, 3) => B::from_raw(w32, h32, raw).map(D::ImageRgb16),
        (16, 4) => B::from_raw(w32, h32, raw).map(D::ImageRgba16),
        (8 | 16, _) => return Err(too_many()),
        _ => return Err(blurlab::Error::invalid("bits", bits, "8 (uint8) or 16 (uint16)")),
    }
    .ok_or_else(|| blurlab::Error::invalid("image", format!("{w}×{h}×{c}"), "a whole image"))?;
    Ok(io::linear_picture(&img))
}

/// A picture file (PNG, JPEG, TIFF decoded from sRGB; OpenEXR as stored, `layer` naming one) in
/// linear light: `{"planes": [...], "alpha": plane or None, "encoding": "srgb8" | "srgb16" |
/// "linear-f32", "layer": name or None}`.
#[pyfunction]
#[pyo3(signature = (path, layer=None))]
pub(crate) fn read_picture<'py>(py: Python<'py>, path: PathBuf, layer: Option<String>) -> PyResult<Bound<'py, PyDict>> {
    let (picture, name) = crate::calls::run(py, || io::read_picture_layer(&path, layer.as_deref()))?;
    let d = PyDict::new(py);
    let encoding = match picture.encoding {
        io::Encoding::Srgb8 => "srgb8",
        io::Encoding::Srgb16 => "srgb16",
        io::Encoding::LinearF32 => "linear-f32",
    };
    d.set_item("alpha", picture.alpha.map(|a| a.into_pyarray(py)))?;
    d.set_item("planes", planes_out(py, picture.bands.into_planes()))?;
    d.set_item("encoding", encoding)?;
    d.set_item("layer", name)?;
    Ok(d)
}
