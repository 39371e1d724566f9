//! Files: atomic writes (temp file in the same folder, then rename, so a failure never leaves a
//! partial output), `.npy` (float64, C order, rows are y), CSV, PNG heat maps and JSON sidecars.

use crate::error::{Error, Result};
use crate::psf::Psf;
use std::io::Write;
use std::path::{Path, PathBuf};

fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `bytes` to `path` atomically, creating the parent folder if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
    let name = path
        .file_name()
        .ok_or_else(|| io_err(path, "not a file name"))?
        .to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(path, e));
    }
    Ok(())
}

/// The PSF's weights as `.npy` bytes (float64, shape `(rows, cols)`).
pub fn npy_bytes(psf: &Psf) -> Result<Vec<u8>> {
    use ndarray_npy::WriteNpyExt;
    let mut buf = vec![];
    psf.weights()
        .write_npy(&mut buf)
        .map_err(|e| Error::Unsupported(format!("npy encoding: {e}")))?;
    Ok(buf)
}

/// The PSF's weights as CSV (one row of the grid per line, full precision).
pub fn csv_bytes(psf: &Psf) -> Vec<u8> {
    let mut s = String::new();
    for row in psf.weights().outer_iter() {
        let line: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s.into_bytes()
}

/// A PNG heat map of the weights (each cell `scale` screen pixels, colour by `w / max`, inferno-like).
pub fn heatmap_png(psf: &Psf, scale: u32) -> Result<Vec<u8>> {
    let (w, h) = psf.size();
    let max = psf.weights().iter().cloned().fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let scale = scale.max(1);
    let (iw, ih) = (w as u32 * scale, h as u32 * scale);
    let img = image::RgbImage::from_fn(iw, ih, |x, y| {
        let v = psf.weights()[[(y / scale) as usize, (x / scale) as usize]] / max;
        image::Rgb(colour(v))
    });
    encode_png(&img)
}

/// Encodes an RGB image as PNG bytes.
pub fn encode_png(img: &image::RgbImage) -> Result<Vec<u8>> {
    let mut buf = std::io::Cursor::new(vec![]);
    img.write_to(&mut buf, image::ImageFormat::Png)
        .map_err(|e| Error::Unsupported(format!("png encoding: {e}")))?;
    Ok(buf.into_inner())
}

/// A perceptually ordered black → purple → orange → yellow ramp for `v ∈ [0, 1]`.
fn colour(v: f64) -> [u8; 3] {
    let stops = [
        (0.0, [0.0, 0.0, 4.0]),
        (0.25, [87.0, 16.0, 110.0]),
        (0.5, [188.0, 55.0, 84.0]),
        (0.75, [249.0, 142.0, 9.0]),
        (1.0, [252.0, 255.0, 164.0]),
    ];
    let v = v.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if v <= b {
            let t = (v - a) / (b - a);
            return [0, 1, 2].map(|k| (ca[k] + t * (cb[k] - ca[k])).round() as u8);
        }
    }
    [252, 255, 164]
}
