//! Files: atomic writes (temp file in the same folder, then rename, so a failure never leaves a
//! partial output), `.npy` (float64, C order, rows are y), CSV, PNG heat maps and JSON sidecars.

use crate::error::{Error, Result};
use ndarray::Array2;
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

/// An array as `.npy` bytes (float64, shape `(rows, cols)`).
pub fn npy_bytes(values: &Array2<f64>) -> Result<Vec<u8>> {
    use ndarray_npy::WriteNpyExt;
    let mut buf = vec![];
    values
        .write_npy(&mut buf)
        .map_err(|e| Error::Unsupported(format!("npy encoding: {e}")))?;
    Ok(buf)
}

/// An array as CSV: `comments` first, each as a `# ` line (numpy's `loadtxt` skips them;
/// pandas with `comment="#"`), then one row per line at full precision.
pub fn csv_bytes(values: &Array2<f64>, comments: &[String]) -> Vec<u8> {
    let mut s = String::new();
    for c in comments {
        s.push_str("# ");
        s.push_str(c);
        s.push('\n');
    }
    for row in values.outer_iter() {
        let line: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s.into_bytes()
}

/// A PNG heat map of non-negative values (each cell `scale` screen pixels, colour by
/// `v / max`, inferno-like).
pub fn heatmap_png(values: &Array2<f64>, scale: u32) -> Result<Vec<u8>> {
    let (h, w) = values.dim();
    let max = values.iter().cloned().fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let scale = scale.max(1);
    let (iw, ih) = (w as u32 * scale, h as u32 * scale);
    let img = image::RgbImage::from_fn(iw, ih, |x, y| {
        let v = values[[(y / scale) as usize, (x / scale) as usize]] / max;
        image::Rgb(colour(v))
    });
    encode_png(&img)
}

/// A PNG heat map of `values / max` (inferno-like ramp; `max` maps to the brightest colour).
pub fn error_png(values: &ndarray::Array2<f64>, max: f64) -> Result<Vec<u8>> {
    let (h, w) = values.dim();
    let max = max.max(f64::MIN_POSITIVE);
    let img = image::RgbImage::from_fn(w as u32, h as u32, |x, y| {
        image::Rgb(colour(values[[y as usize, x as usize]] / max))
    });
    encode_png(&img)
}

/// A named EXR layer: its name and its `(channel name, band)` pairs.
pub type NamedLayer<'a> = (String, Vec<(&'a str, &'a ndarray::Array2<f64>)>);

/// One multi-layer OpenEXR file (f32): each `(layer name, [(channel name, band)])`, readable by
/// any OpenEXR tool. All bands must have one size.
pub fn multilayer_exr(layers: &[NamedLayer]) -> crate::Result<Vec<u8>> {
    use exr::prelude::*;
    let (h, w) = layers
        .first()
        .and_then(|l| l.1.first())
        .map(|c| c.1.dim())
        .ok_or_else(|| crate::Error::invalid("layers", "[]", "at least one layer with a channel"))?;
    let flat = |a: &ndarray::Array2<f64>| FlatSamples::F32(a.iter().map(|v| *v as f32).collect());
    let exr_layers: Vec<exr::image::Layer<AnyChannels<FlatSamples>>> = layers
        .iter()
        .map(|(name, channels)| {
            let mut list = SmallVec::new();
            for (label, data) in channels {
                list.push(AnyChannel::new(*label, flat(data)));
            }
            exr::image::Layer::new(
                (w, h),
                LayerAttributes::named(name.as_str()),
                Encoding::FAST_LOSSLESS,
                AnyChannels::sort(list),
            )
        })
        .collect();
    let image = Image::from_layers(ImageAttributes::new(IntegerBounds::from_dimensions((w, h))), exr_layers);
    let mut buf = std::io::Cursor::new(vec![]);
    image
        .write()
        .to_buffered(&mut buf)
        .map_err(|e| crate::Error::Unsupported(format!("EXR encoding: {e}")))?;
    Ok(buf.into_inner())
}

/// Encodes an RGB image as PNG bytes.
pub fn encode_png(img: &image::RgbImage) -> Result<Vec<u8>> {
    encode_srgb_png(&image::DynamicImage::ImageRgb8(img.clone()))
}

/// A PNG of `img` marked as sRGB: the `sRGB` chunk (perceptual intent) with the `gAMA` and
/// `cHRM` chunks the PNG specification gives for readers that do not know `sRGB`. Written with
/// the `png` crate directly because the `image` crate's encoder writes no colour-space chunk.
pub fn encode_srgb_png(img: &image::DynamicImage) -> Result<Vec<u8>> {
    use image::DynamicImage as D;
    let (color, depth) = match img {
        D::ImageLuma8(_) => (png::ColorType::Grayscale, png::BitDepth::Eight),
        D::ImageLumaA8(_) => (png::ColorType::GrayscaleAlpha, png::BitDepth::Eight),
        D::ImageRgb8(_) => (png::ColorType::Rgb, png::BitDepth::Eight),
        D::ImageRgba8(_) => (png::ColorType::Rgba, png::BitDepth::Eight),
        D::ImageLuma16(_) => (png::ColorType::Grayscale, png::BitDepth::Sixteen),
        D::ImageLumaA16(_) => (png::ColorType::GrayscaleAlpha, png::BitDepth::Sixteen),
        D::ImageRgb16(_) => (png::ColorType::Rgb, png::BitDepth::Sixteen),
        D::ImageRgba16(_) => (png::ColorType::Rgba, png::BitDepth::Sixteen),
        _ => return Err(Error::Unsupported("png encoding: a float image".into())),
    };
    // PNG stores 16-bit samples big-endian.
    let data: Vec<u8> = match depth {
        png::BitDepth::Sixteen => img
            .as_bytes()
            .chunks_exact(2)
            .flat_map(|b| u16::from_ne_bytes([b[0], b[1]]).to_be_bytes())
            .collect(),
        _ => img.as_bytes().to_vec(),
    };
    let err = |e: png::EncodingError| Error::Unsupported(format!("png encoding: {e}"));
    let mut buf = vec![];
    {
        let mut enc = png::Encoder::new(&mut buf, img.width(), img.height());
        enc.set_color(color);
        enc.set_depth(depth);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        // The fallback values the specification gives for sRGB (its section 11.3.2.5): the
        // encoder writes gAMA and cHRM only when they are exactly these.
        enc.set_source_gamma(png::ScaledFloat::from_scaled(45455));
        enc.set_source_chromaticities(png::SourceChromaticities {
            white: (
                png::ScaledFloat::from_scaled(31270),
                png::ScaledFloat::from_scaled(32900),
            ),
            red: (
                png::ScaledFloat::from_scaled(64000),
                png::ScaledFloat::from_scaled(33000),
            ),
            green: (
                png::ScaledFloat::from_scaled(30000),
                png::ScaledFloat::from_scaled(60000),
            ),
            blue: (
                png::ScaledFloat::from_scaled(15000),
                png::ScaledFloat::from_scaled(6000),
            ),
        });
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(&data).map_err(err)?;
        writer.finish().map_err(err)?;
    }
    Ok(buf)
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

/// How an image's samples were stored, so it is written back at the same precision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// 8-bit sRGB (PNG).
    Srgb8,
    /// 16-bit sRGB (PNG).
    Srgb16,
    /// 32-bit float, linear (OpenEXR).
    LinearF32,
}

/// An image in linear light: one band per colour channel (1 or 3), plus alpha if present.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Colour bands, linear light, `[row, column]`.
    pub bands: Vec<ndarray::Array2<f64>>,
    /// Alpha (coverage), if the file had it.
    pub alpha: Option<ndarray::Array2<f64>>,
    /// Storage the image came from.
    pub encoding: Encoding,
}

/// sRGB transfer function, decode (IEC 61966-2-1).
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB transfer function, encode.
pub fn linear_to_srgb(l: f64) -> f64 {
    let l = l.clamp(0.0, 1.0);
    if l <= 0.0031308 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// Largest accepted image side.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Reads a PNG (8 or 16 bit, grey or RGB, with or without alpha) or an OpenEXR file into linear
/// light.
pub fn read_picture(path: &Path) -> Result<Picture> {
    let img = image::ImageReader::open(path)
        .map_err(|e| Error::invalid("input", path.display(), format!("a readable image file ({e})")))?
        .with_guessed_format()
        .map_err(|e| Error::invalid("input", path.display(), format!("a readable image file ({e})")))?
        .decode()
        .map_err(|e| Error::invalid("input", path.display(), format!("a PNG or OpenEXR image ({e})")))?;
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(Error::invalid(
            "input",
            format!("{w}×{h}"),
            format!("an image with sides in 1..={MAX_IMAGE_SIDE}"),
        ));
    }
    use image::DynamicImage as D;
    let encoding = match &img {
        D::ImageRgb32F(_) | D::ImageRgba32F(_) => Encoding::LinearF32,
        D::ImageLuma16(_) | D::ImageLumaA16(_) | D::ImageRgb16(_) | D::ImageRgba16(_) => Encoding::Srgb16,
        _ => Encoding::Srgb8,
    };
    let colour = img.color();
    let (grey, has_alpha) = (colour.channel_count() <= 2, colour.has_alpha());
    let rgba = img.to_rgba32f();
    let decode = |v: f32| {
        if encoding == Encoding::LinearF32 {
            v as f64
        } else {
            srgb_to_linear(v as f64)
        }
    };
    let n = if grey { 1 } else { 3 };
    let bands = (0..n)
        .map(|c| {
            ndarray::Array2::from_shape_fn((h as usize, w as usize), |(y, x)| {
                decode(rgba.get_pixel(x as u32, y as u32)[c])
            })
        })
        .collect();
    let alpha = has_alpha.then(|| {
        ndarray::Array2::from_shape_fn((h as usize, w as usize), |(y, x)| {
            rgba.get_pixel(x as u32, y as u32)[3] as f64
        })
    });
    Ok(Picture { bands, alpha, encoding })
}

/// Encodes a picture in the format of `path`'s extension (`png` at the picture's bit depth, or
/// `exr` as linear f32).
pub fn picture_bytes(p: &Picture, path: &Path) -> Result<Vec<u8>> {
    let (h, w) = p.bands[0].dim();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let grey = p.bands.len() == 1;
    let sample = |c: usize, y: usize, x: usize| p.bands[if grey { 0 } else { c }][[y, x]];
    let alpha = |y: usize, x: usize| p.alpha.as_ref().map_or(1.0, |a| a[[y, x]].clamp(0.0, 1.0));
    let mut buf = std::io::Cursor::new(vec![]);
    let err = |e: image::ImageError| Error::Unsupported(format!("image encoding: {e}"));
    match ext.as_str() {
        "exr" => {
            // Linear f32 R, G, B, and an A channel only when the picture has one.
            let rgb = |x: u32, y: u32| {
                let (x, y) = (x as usize, y as usize);
                [sample(0, y, x) as f32, sample(1, y, x) as f32, sample(2, y, x) as f32]
            };
            let img = match &p.alpha {
                Some(_) => {
                    image::DynamicImage::ImageRgba32F(image::Rgba32FImage::from_fn(w as u32, h as u32, |x, y| {
                        let [r, g, b] = rgb(x, y);
                        image::Rgba([r, g, b, alpha(y as usize, x as usize) as f32])
                    }))
                }
                None => image::DynamicImage::ImageRgb32F(image::Rgb32FImage::from_fn(w as u32, h as u32, |x, y| {
                    image::Rgb(rgb(x, y))
                })),
            };
            img.write_to(&mut buf, image::ImageFormat::OpenExr).map_err(err)?;
        }
        "png" => {
            let enc = |v: f64, bits: u32| (linear_to_srgb(v) * ((1u32 << bits) - 1) as f64).round();
            let alpha_q = |v: f64, bits: u32| (v * ((1u32 << bits) - 1) as f64).round();
            let dynimg = match (p.encoding == Encoding::Srgb8, grey, p.alpha.is_some()) {
                (true, true, false) => {
                    image::DynamicImage::ImageLuma8(image::GrayImage::from_fn(w as u32, h as u32, |x, y| {
                        image::Luma([enc(sample(0, y as usize, x as usize), 8) as u8])
                    }))
                }
                (true, _, _) => {
                    image::DynamicImage::ImageRgba8(image::RgbaImage::from_fn(w as u32, h as u32, |x, y| {
                        let (x, y) = (x as usize, y as usize);
                        image::Rgba([
                            enc(sample(0, y, x), 8) as u8,
                            enc(sample(1, y, x), 8) as u8,
                            enc(sample(2, y, x), 8) as u8,
                            alpha_q(alpha(y, x), 8) as u8,
                        ])
                    }))
                }
                (false, true, false) => {
                    image::DynamicImage::ImageLuma16(image::ImageBuffer::from_fn(w as u32, h as u32, |x, y| {
                        image::Luma([enc(sample(0, y as usize, x as usize), 16) as u16])
                    }))
                }
                (false, _, _) => {
                    image::DynamicImage::ImageRgba16(image::ImageBuffer::from_fn(w as u32, h as u32, |x, y| {
                        let (x, y) = (x as usize, y as usize);
                        image::Rgba([
                            enc(sample(0, y, x), 16) as u16,
                            enc(sample(1, y, x), 16) as u16,
                            enc(sample(2, y, x), 16) as u16,
                            alpha_q(alpha(y, x), 16) as u16,
                        ])
                    }))
                }
            };
            // Drop an alpha channel the input did not have.
            let dynimg = if p.alpha.is_none() && !grey {
                match dynimg {
                    image::DynamicImage::ImageRgba8(_) => image::DynamicImage::ImageRgb8(dynimg.to_rgb8()),
                    image::DynamicImage::ImageRgba16(_) => image::DynamicImage::ImageRgb16(dynimg.to_rgb16()),
                    other => other,
                }
            } else {
                dynimg
            };
            buf.get_mut().extend(encode_srgb_png(&dynimg)?);
        }
        _ => return Err(Error::invalid("out", path.display(), "a file ending in .png or .exr")),
    }
    Ok(buf.into_inner())
}

/// A log-magnitude spectrum panel (figure 4): `log₁₀(|X| + floor)` mapped to grey, DC in the
/// centre.
pub fn spectrum_png(magnitude: &ndarray::Array2<f64>) -> Result<Vec<u8>> {
    let (h, w) = magnitude.dim();
    let max = magnitude.iter().cloned().fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let floor = max * 1e-6;
    let lo = floor.log10();
    let hi = (max + floor).log10();
    let img = image::RgbImage::from_fn(w as u32, h as u32, |x, y| {
        let (sx, sy) = ((x as usize + w / 2) % w, (y as usize + h / 2) % h);
        let v = ((magnitude[[sy, sx]] + floor).log10() - lo) / (hi - lo);
        let g = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        image::Rgb([g, g, g])
    });
    encode_png(&img)
}

/// A built-in test chart in linear light: a 36-spoke Siemens star (all orientations and
/// frequencies), a slanted edge and a coloured checkerboard quadrant, so that any blur shows.
pub fn test_chart(size: usize, encoding: Encoding) -> Picture {
    let s = size.max(16) as f64;
    let mk = |c: usize| {
        ndarray::Array2::from_shape_fn((size.max(16), size.max(16)), |(y, x)| {
            let (fx, fy) = ((x as f64 + 0.5) / s, (y as f64 + 0.5) / s);
            if fx < 0.5 && fy < 0.5 {
                // Siemens star centred in the top-left quadrant.
                let (dx, dy) = (fx - 0.25, fy - 0.25);
                let r = dx.hypot(dy);
                if r > 0.23 {
                    0.18
                } else if (dy.atan2(dx) * 18.0 / std::f64::consts::PI).rem_euclid(2.0) < 1.0 {
                    0.9
                } else {
                    0.02
                }
            } else if fx >= 0.5 && fy < 0.5 {
                // Slanted edge (5° off vertical).
                if (fx - 0.75) * 5f64.to_radians().cos() + (fy - 0.25) * 5f64.to_radians().sin() < 0.0 {
                    0.8
                } else {
                    0.05
                }
            } else {
                // Coloured checkerboard, 16 squares across the bottom half.
                let (i, j) = ((fx * 16.0) as usize, (fy * 16.0) as usize);
                let on = (i + j) % 2 == 0;
                let colours = [[0.7, 0.1, 0.05], [0.05, 0.5, 0.1], [0.1, 0.15, 0.7]];
                if on {
                    colours[(i / 2 + j / 2) % 3][c]
                } else {
                    0.03
                }
            }
        })
    };
    Picture {
        bands: (0..3).map(mk).collect(),
        alpha: None,
        encoding,
    }
}
