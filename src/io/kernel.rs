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

/// The kernel in `path` and how its numbers were stored; errors name `field`, the option that
/// named the file (`check`'s `psf`, `blur`'s `kernel`).
pub fn read_kernel(field: &str, path: &Path, layer: Option<&str>) -> Result<(ndarray::Array2<f64>, Storage)> {
    super::picture::named_layer(layer)?;
    let exr = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if let (Some(l), false) = (layer, exr) {
        return Err(Error::invalid(
            "layer",
            format!("{l:?}"),
            "no --layer: the kernel is not an OpenEXR file",
        ));
    }
    let (cells, storage) = read_cells(field, path, layer)?;
    // Finite weights whose sum is not (1e307 each) would normalise to zeros and NaN: refused
    // here, by the file's name, rather than reported later as a gap of NaN.
    let finite = cells.iter().all(|v| v.is_finite());
    let sum: f64 = cells.iter().map(|v| v.abs()).sum();
    if finite && !sum.is_finite() {
        return Err(Error::invalid(
            field,
            path.display(),
            "weights whose sum is a finite number (these add up past 1.8e308: scale them down)",
        ));
    }
    Ok((cells, storage))
}

/// [`read_kernel`]'s reading of the file's cells, by its extension.
fn read_cells(field: &str, path: &Path, layer: Option<&str>) -> Result<(ndarray::Array2<f64>, Storage)> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !["npy", "csv", "exr"].contains(&ext.as_str()) {
        return Err(Error::invalid(
            field,
            path.display(),
            "a file ending in .npy, .csv or .exr",
        ));
    }
    super::regular_file(field, path, "a readable kernel file")?;
    let open = || {
        std::fs::File::open(path).map_err(|e| Error::invalid(field, path.display(), format!("a readable file ({e})")))
    };
    match ext.as_str() {
        "npy" => {
            use ndarray_npy::ReadNpyExt;
            let (descr, shape) = npy_header(field, path)?;
            let what = |expected: String| Error::invalid(field, path.display(), expected);
            if shape.len() != 2 {
                let n = shape.len();
                let plural = if n == 1 { "" } else { "s" };
                return Err(what(format!(
                    "a 2-D array (rows are y): this one has {n} dimension{plural}, shape {shape:?}"
                )));
            }
            if !["f8", "f4"].contains(&descr.trim_start_matches(['<', '>', '|', '='])) {
                return Err(what(format!(
                    "float64 or float32 weights: this one's dtype is `{descr}`"
                )));
            }
            // The header's claim is checked before ndarray-npy allocates for it.
            let bytes = shape[0] as f64 * shape[1] as f64 * 8.0;
            crate::budget::check(field, format!("{}×{} cells", shape[1], shape[0]), 2.0 * bytes)?;
            if let Ok(a) = ndarray::Array2::<f64>::read_npy(open()?) {
                return Ok((a, Storage::F64));
            }
            ndarray::Array2::<f32>::read_npy(open()?)
                .map(|a| (a.mapv(f64::from), Storage::F32))
                .map_err(|e| Error::invalid(field, path.display(), format!("a 2-D float64 or float32 .npy ({e})")))
        }
        "csv" => read_csv(field, path),
        _ => {
            let (picture, _) = super::read_picture_layer(path, layer)?;
            Ok((picture.bands[0].clone(), Storage::F32))
        }
    }
}

/// The `descr` and `shape` an `.npy` header claims (NPY format 1.0–3.0), read before anything is
/// allocated for the array; an error naming the file where it is not an `.npy`.
fn npy_header(field: &str, path: &Path) -> Result<(String, Vec<usize>)> {
    use std::io::Read;
    let bad = |why: &str| Error::invalid(field, path.display(), format!("an .npy file ({why})"));
    let mut f = std::fs::File::open(path)
        .map_err(|e| Error::invalid(field, path.display(), format!("a readable file ({e})")))?;
    let mut head = [0u8; 12];
    f.read_exact(&mut head)
        .map_err(|_| bad("shorter than an .npy header"))?;
    if &head[..6] != b"\x93NUMPY" {
        return Err(bad("no NUMPY magic at its start"));
    }
    let (len, start) = match head[6] {
        1 => (u16::from_le_bytes([head[8], head[9]]) as usize, 10),
        2 | 3 => (u32::from_le_bytes([head[8], head[9], head[10], head[11]]) as usize, 12),
        v => return Err(bad(&format!("format version {v}, not 1, 2 or 3"))),
    };
    if len > 1 << 20 {
        return Err(bad(&format!("a header of {len} bytes")));
    }
    let mut text = head[start..].to_vec();
    text.resize(len, 0);
    f.read_exact(&mut text[12 - start..])
        .map_err(|_| bad("its header is cut short"))?;
    let text = String::from_utf8_lossy(&text);
    let field = |key: &str| -> Option<String> {
        let at = text.find(&format!("'{key}'"))? + key.len() + 2;
        let rest = text[at..].trim_start().strip_prefix(':')?.trim_start();
        Some(rest.to_string())
    };
    let descr = field("descr")
        .and_then(|r| {
            r.strip_prefix('\'')
                .and_then(|r| r.split('\'').next().map(str::to_string))
        })
        .ok_or_else(|| bad("no `descr` in its header"))?;
    let shape = field("shape")
        .and_then(|r| {
            r.strip_prefix('(')
                .and_then(|r| r.split(')').next().map(str::to_string))
        })
        .ok_or_else(|| bad("no `shape` in its header"))?;
    let dims = shape
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| d.parse::<usize>().map_err(|_| bad(&format!("a shape entry `{d}`"))))
        .collect::<Result<Vec<usize>>>()?;
    Ok((descr, dims))
}

/// Rows of comma-separated numbers (`#` lines skipped); the storage is float64 if every number
/// carries 15 or more significant digits or is the shortest that round-trips (as this tool
/// writes them), else decimal at the fewest digits any number has.
fn read_csv(field: &str, path: &Path) -> Result<(ndarray::Array2<f64>, Storage)> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::invalid(field, path.display(), format!("a readable text file ({e})")))?;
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
                .map_err(|_| Error::invalid(format!("{field} line {}", n + 1), cell, "a number"))?;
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
            // An integer written as one (a box of ones, binomial weights) is exact by
            // construction, not a rounded value.
            let integer = !cell.contains(['.', 'e', 'E']);
            if v != 0.0 && !(significant >= 15 || integer || exact && cell.contains(['e', 'E'])) {
                digits = digits.min(significant.max(1));
            }
            row.push(v);
        }
        rows.push(row);
    }
    let width = rows.first().map_or(0, Vec::len);
    if rows.is_empty() || rows.iter().any(|r| r.len() != width) {
        return Err(Error::invalid(field, path.display(), "rows of equal length"));
    }
    let a = ndarray::Array2::from_shape_fn((rows.len(), width), |(j, i)| rows[j][i]);
    let storage = if digits == u32::MAX {
        Storage::F64
    } else {
        Storage::Decimal { digits }
    };
    Ok((a, storage))
}

/// Where displacement zero lies in a kernel file this tool wrote, `[x, y]` in cells, as its own
/// record says: an `.npy`'s JSON sidecar (`origin`, `pitch`), or the `# origin …` comment of a
/// CSV. `None` for a file without one (another tool's kernel). A record on a grid finer than
/// the pixels (`pitch` ≠ 1) is refused: such a kernel does not blur pixels one cell each.
pub fn recorded_origin(field: &str, path: &Path) -> Result<Option<[f64; 2]>> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let (origin, pitch, record) = match ext.as_str() {
        "npy" => {
            let sidecar = path.with_extension("json");
            // A sidecar that is not a regular file is no record (and a FIFO would block).
            if !sidecar.is_file() {
                return Ok(None);
            }
            let Ok(text) = std::fs::read_to_string(&sidecar) else {
                return Ok(None);
            };
            let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) else {
                return Ok(None);
            };
            let number = |v: &serde_json::Value| v.as_f64();
            let origin = json["origin"]
                .as_array()
                .and_then(|o| Some([number(o.first()?)?, number(o.get(1)?)?]));
            let Some(origin) = origin else { return Ok(None) };
            (
                origin,
                json["pitch"].as_f64().unwrap_or(1.0),
                sidecar.display().to_string(),
            )
        }
        "csv" => {
            if !path.is_file() {
                return Ok(None);
            }
            let Ok(text) = std::fs::read_to_string(path) else {
                return Ok(None);
            };
            let Some(line) = text
                .lines()
                .take_while(|l| l.starts_with('#'))
                .find(|l| l.contains("origin (displacement zero)"))
            else {
                return Ok(None);
            };
            let after = |key: &str| -> Option<f64> {
                let rest = &line[line.find(key)? + key.len()..];
                rest.split([',', ' ', ';']).find(|t| !t.is_empty())?.parse().ok()
            };
            let (Some(x), Some(y)) = (after("x = "), after("y = ")) else {
                return Ok(None);
            };
            (
                [x, y],
                after("pitch ").unwrap_or(1.0),
                format!("{}'s header", path.display()),
            )
        }
        _ => return Ok(None),
    };
    if pitch != 1.0 || !origin.iter().all(|v| v.is_finite()) {
        return Err(Error::invalid(
            field,
            path.display(),
            format!(
                "a kernel on the pixel grid ({record} gives pitch {pitch} and origin {origin:?}: write it with `blurlab psf … --supersample 1`)"
            ),
        ));
    }
    Ok(Some(origin))
}
