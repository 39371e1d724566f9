//! Kernels from anywhere (another tool's PSF, a measured star, a file this one wrote): `.npy`
//! float64 or float32, CSV rows with `#` comments, or an OpenEXR layer, each with how its numbers
//! were stored, which bounds what storage alone changed in them.

use crate::error::{Error, Result};
use std::path::Path;

/// How the kernel's numbers were stored, for the bound on what storage alone changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// float64: each weight within 2⁻⁵³ of itself, relatively.
    F64,
    /// float32 (an `.npy` of float32, or an OpenEXR file): within 2⁻²⁴.
    F32,
    /// Decimal text with `digits` significant digits: within half a unit of the last digit.
    Decimal {
        /// Significant digits of the shortest number in the file.
        digits: u32,
    },
}

impl Storage {
    /// Relative rounding of one stored weight.
    pub fn unit(&self) -> f64 {
        match self {
            Storage::F64 => f64::EPSILON / 2.0,
            Storage::F32 => f32::EPSILON as f64 / 2.0,
            Storage::Decimal { digits } => 0.5 * 10f64.powi(1 - *digits as i32),
        }
    }
}

/// The kernel in `path` and how its numbers were stored.
pub fn read_kernel(path: &Path, layer: Option<&str>) -> Result<(ndarray::Array2<f64>, Storage)> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !["npy", "csv", "exr"].contains(&ext.as_str()) {
        return Err(Error::invalid(
            "psf",
            path.display(),
            "a file ending in .npy, .csv or .exr",
        ));
    }
    let open = || {
        std::fs::File::open(path).map_err(|e| Error::invalid("psf", path.display(), format!("a readable file ({e})")))
    };
    match ext.as_str() {
        "npy" => {
            use ndarray_npy::ReadNpyExt;
            if let Ok(a) = ndarray::Array2::<f64>::read_npy(open()?) {
                return Ok((a, Storage::F64));
            }
            ndarray::Array2::<f32>::read_npy(open()?)
                .map(|a| (a.mapv(f64::from), Storage::F32))
                .map_err(|e| Error::invalid("psf", path.display(), format!("a 2-D float64 or float32 .npy ({e})")))
        }
        "csv" => read_csv(path),
        _ => {
            let (picture, _) = super::read_picture_layer(path, layer)?;
            Ok((picture.bands[0].clone(), Storage::F32))
        }
    }
}

/// Rows of comma-separated numbers (`#` lines skipped); the storage is float64 if every number
/// carries 15 or more significant digits or is the shortest that round-trips (as this tool
/// writes them), else decimal at the fewest digits any number has.
fn read_csv(path: &Path) -> Result<(ndarray::Array2<f64>, Storage)> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::invalid("psf", path.display(), format!("a readable text file ({e})")))?;
    let mut rows: Vec<Vec<f64>> = vec![];
    let mut digits = u32::MAX;
    for (n, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'))
    {
        let mut row = vec![];
        for cell in line.split(',') {
            let cell = cell.trim();
            let v: f64 = cell
                .parse()
                .map_err(|_| Error::invalid(format!("psf line {}", n + 1), cell, "a number"))?;
            let mantissa = cell.split(['e', 'E']).next().unwrap_or("");
            let significant = mantissa
                .trim_start_matches(['-', '+', '0', '.'])
                .chars()
                .filter(char::is_ascii_digit)
                .count() as u32;
            let exact = format!("{v:e}")
                .split('e')
                .next()
                .is_some_and(|m| m.chars().filter(char::is_ascii_digit).count() as u32 >= significant);
            if v != 0.0 && !(significant >= 15 || exact && cell.contains('e')) {
                digits = digits.min(significant.max(1));
            }
            row.push(v);
        }
        rows.push(row);
    }
    let width = rows.first().map_or(0, Vec::len);
    if rows.is_empty() || rows.iter().any(|r| r.len() != width) {
        return Err(Error::invalid("psf", path.display(), "rows of equal length"));
    }
    let a = ndarray::Array2::from_shape_fn((rows.len(), width), |(j, i)| rows[j][i]);
    let storage = if digits == u32::MAX {
        Storage::F64
    } else {
        Storage::Decimal { digits }
    };
    Ok((a, storage))
}
