//! Pictures in linear light: reading PNG (decoded from sRGB) and OpenEXR, writing them back at
//! the precision they came in, and the built-in test chart.

use super::png::encode_srgb_png;
use super::MAX_IMAGE_SIDE;
use crate::bands::Bands;
use crate::error::{Error, Result};
use std::path::Path;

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
    pub bands: Bands,
    /// Alpha (coverage), if the file had it.
    pub alpha: Option<ndarray::Array2<f64>>,
    /// Storage the image came from.
    pub encoding: Encoding,
}

impl Picture {
    /// Luminance in linear light (Rec. 709 weights of R, G, B); the one band of a grey picture.
    pub fn luminance(&self) -> ndarray::Array2<f64> {
        match &self.bands[..] {
            [r, g, b, ..] => r * 0.2126 + g * 0.7152 + b * 0.0722,
            [grey, ..] => grey.clone(),
            [] => ndarray::Array2::zeros((0, 0)),
        }
    }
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

/// Reads a PNG, JPEG or TIFF (8 or 16 bit, grey or RGB, with or without alpha; decoded as sRGB)
/// or an OpenEXR file (its first layer that holds a picture) into linear light.
pub fn read_picture(path: &Path) -> Result<Picture> {
    Ok(read_picture_layer(path, None)?.0)
}

/// Reads a picture as [`read_picture`] does; from an OpenEXR file, the layer named `layer` (a
/// part's name, or `part.prefix` for channels named `prefix.R` …), or without one the first layer
/// that holds a picture. Returns the name of the layer read (`None` for a PNG). Naming a layer
/// of a PNG, or one the file lacks, is an error that lists the file's layers.
pub fn read_picture_layer(path: &Path, layer: Option<&str>) -> Result<(Picture, Option<String>)> {
    read_picture_layer_staged(path, layer, &mut crate::progress::Stages::new())
}

/// Refuses an empty layer name: an OpenEXR layer without a name is the file's only or first
/// one, which leaving `--layer` out already reads, and an empty argument is far more often a
/// shell variable that was not set.
pub(crate) fn named_layer(layer: Option<&str>) -> Result<()> {
    match layer {
        Some("") => Err(Error::invalid(
            "layer",
            "\"\"",
            "a layer's name (leave --layer out to read the file's first layer with R, G, B or Y)",
        )),
        _ => Ok(()),
    }
}

/// [`read_picture_layer`], timing its stages into `stages`: `decode` (the file to samples) and
/// `convert` (samples to linear f64 bands).
pub fn read_picture_layer_staged(
    path: &Path,
    layer: Option<&str>,
    stages: &mut crate::progress::Stages,
) -> Result<(Picture, Option<String>)> {
    named_layer(layer)?;
    super::regular_file("input", path, "a readable image file")?;
    let mut magic = [0u8; 4];
    let is_exr = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok()
        && magic == super::exr::MAGIC;
    match (is_exr, layer) {
        (true, _) => {
            let read = read_exr_layer(path, layer).map(|(p, n)| (p, Some(n)));
            stages.lap("decode and convert (EXR)");
            read
        }
        (false, Some(l)) => Err(Error::invalid(
            "layer",
            format!("{l:?}"),
            "no --layer: the input is not an OpenEXR file",
        )),
        (false, None) => read_png(path, stages).map(|p| (p, None)),
    }
}

/// The named (or first) picture layer of an OpenEXR file.
fn read_exr_layer(path: &Path, layer: Option<&str>) -> Result<(Picture, String)> {
    let layers = super::exr::read_layers(path)?;
    let names: Vec<&str> = layers
        .iter()
        .filter(|l| l.picture_channels().is_some())
        .map(|l| l.name.as_str())
        .collect();
    let listed = || {
        names
            .iter()
            .map(|n| {
                if n.is_empty() {
                    "\"\" (unnamed)".to_string()
                } else {
                    format!("`{n}`")
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let found = match layer {
        Some(want) => layers.iter().find(|l| l.name == want && l.picture_channels().is_some()),
        None => layers.iter().find(|l| l.picture_channels().is_some()),
    };
    let Some(found) = found else {
        return Err(match layer {
            Some(want) => Error::invalid(
                "layer",
                format!("{want:?}"),
                format!("a layer of {} with R, G, B or Y: {}", path.display(), listed()),
            ),
            None => Error::invalid(
                "input",
                path.display(),
                "an OpenEXR file with a layer of R, G, B or Y channels",
            ),
        });
    };
    let super::exr::PictureChannels { colour, alpha } =
        found.picture_channels().expect("found among the layers that have them");
    let (w, h) = found.size;
    let band = |v: &[f64]| ndarray::Array2::from_shape_vec((h, w), v.to_vec());
    let shape = |_| Error::invalid("input", path.display(), "channels of the layer's size");
    let bands = colour
        .into_iter()
        .map(|c| band(c).map_err(shape))
        .collect::<Result<Vec<_>>>()?;
    let bands = Bands::new(bands)?;
    let alpha = alpha.map(|a| band(a).map_err(shape)).transpose()?;
    let picture = Picture {
        bands,
        alpha,
        encoding: Encoding::LinearF32,
    };
    Ok((picture, found.name.clone()))
}

/// A PNG (or any format the `image` crate decodes) in linear light.
fn read_png(path: &Path, stages: &mut crate::progress::Stages) -> Result<Picture> {
    let open = || {
        image::ImageReader::open(path)
            .map_err(|e| Error::invalid("input", path.display(), format!("a readable image file ({e})")))?
            .with_guessed_format()
            .map_err(|e| Error::invalid("input", path.display(), format!("a readable image file ({e})")))
    };
    // The header's size first, checked against the memory budget: decoding takes up to 8
    // bytes a pixel, the f32 RGBA copy 16, and the f64 bands and alpha 32.
    let (w, h) = open()?.into_dimensions().map_err(|e| {
        Error::invalid(
            "input",
            path.display(),
            format!("a PNG, JPEG, TIFF or OpenEXR image ({e})"),
        )
    })?;
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(Error::invalid(
            "input",
            format!("{} ({w}×{h})", path.display()),
            format!("an image with sides in 1..={MAX_IMAGE_SIDE}"),
        ));
    }
    crate::budget::check(
        "input",
        format!("{} ({w}×{h})", path.display()),
        w as f64 * h as f64 * 56.0,
    )?;
    let img = open()?.decode().map_err(|e| {
        Error::invalid(
            "input",
            path.display(),
            format!("a PNG, JPEG, TIFF or OpenEXR image ({e})"),
        )
    })?;
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(Error::invalid(
            "input",
            format!("{w}×{h}"),
            format!("an image with sides in 1..={MAX_IMAGE_SIDE}"),
        ));
    }
    stages.lap("decode");
    let picture = linear_picture(&img);
    stages.lap("convert");
    Ok(picture)
}

/// A picture of `img`'s kind (8 or 16 bits, its channels) whose pixel `k` holds code `k` in
/// every channel, one pixel per code.
fn every_code(img: &image::DynamicImage) -> image::DynamicImage {
    use image::{DynamicImage as D, ImageBuffer as B};
    let (w8, w16) = (
        |x: u32, y: u32| (y * 16 + x) as u8,
        |x: u32, y: u32| (y * 256 + x) as u16,
    );
    match img {
        D::ImageLuma8(_) => D::ImageLuma8(B::from_fn(16, 16, |x, y| image::Luma([w8(x, y)]))),
        D::ImageLumaA8(_) => D::ImageLumaA8(B::from_fn(16, 16, |x, y| image::LumaA([w8(x, y); 2]))),
        D::ImageRgb8(_) => D::ImageRgb8(B::from_fn(16, 16, |x, y| image::Rgb([w8(x, y); 3]))),
        D::ImageRgba8(_) => D::ImageRgba8(B::from_fn(16, 16, |x, y| image::Rgba([w8(x, y); 4]))),
        D::ImageLuma16(_) => D::ImageLuma16(B::from_fn(256, 256, |x, y| image::Luma([w16(x, y)]))),
        D::ImageLumaA16(_) => D::ImageLumaA16(B::from_fn(256, 256, |x, y| image::LumaA([w16(x, y); 2]))),
        D::ImageRgb16(_) => D::ImageRgb16(B::from_fn(256, 256, |x, y| image::Rgb([w16(x, y); 3]))),
        _ => D::ImageRgba16(B::from_fn(256, 256, |x, y| image::Rgba([w16(x, y); 4]))),
    }
}

/// Interleaved 8- or 16-bit samples and their channel count.
fn integer_samples(img: &image::DynamicImage) -> Option<(Vec<u16>, usize)> {
    use image::DynamicImage as D;
    let widen = |v: &[u8]| v.iter().map(|&b| b as u16).collect::<Vec<u16>>();
    Some(match img {
        D::ImageLuma8(b) => (widen(b.as_raw()), 1),
        D::ImageLumaA8(b) => (widen(b.as_raw()), 2),
        D::ImageRgb8(b) => (widen(b.as_raw()), 3),
        D::ImageRgba8(b) => (widen(b.as_raw()), 4),
        D::ImageLuma16(b) => (b.as_raw().clone(), 1),
        D::ImageLumaA16(b) => (b.as_raw().clone(), 2),
        D::ImageRgb16(b) => (b.as_raw().clone(), 3),
        D::ImageRgba16(b) => (b.as_raw().clone(), 4),
        _ => return None,
    })
}

/// A decoded image in linear light: sRGB-decoded colour bands (one for grey) and a linear
/// alpha. 8- and 16-bit samples go through a table of every code value (`srgb_to_linear` of
/// the `image` crate's own f32 value of each code, so the values are bit for bit those of the
/// per-sample path, which float images still take),
/// rows in parallel: the per-sample `powf` and the RGBA f32 copy had taken 1.7 s of a 4096²
/// 16-bit picture.
pub fn linear_picture(img: &image::DynamicImage) -> Picture {
    use image::DynamicImage as D;
    use rayon::prelude::*;
    let encoding = match img {
        D::ImageRgb32F(_) | D::ImageRgba32F(_) => Encoding::LinearF32,
        D::ImageLuma16(_) | D::ImageLumaA16(_) | D::ImageRgb16(_) | D::ImageRgba16(_) => Encoding::Srgb16,
        _ => Encoding::Srgb8,
    };
    let colour = img.color();
    let (grey, has_alpha) = (colour.channel_count() <= 2, colour.has_alpha());
    let (w, h) = (img.width() as usize, img.height() as usize);
    let n = if grey { 1 } else { 3 };
    if let Some((raw, channels)) = integer_samples(img) {
        // The `image` crate's own f32 value of every code, from a picture of the input's own
        // kind holding each code once in every channel.
        let normalised: Vec<f64> = every_code(img).to_rgba32f().pixels().map(|p| p[0] as f64).collect();
        let colour_lut: Vec<f64> = normalised.iter().map(|&v| srgb_to_linear(v)).collect();
        let alpha_lut = normalised;
        let plane = |c: usize, lut: &[f64]| {
            let mut band = ndarray::Array2::<f64>::zeros((h, w));
            band.axis_iter_mut(ndarray::Axis(0))
                .into_par_iter()
                .enumerate()
                .for_each(|(y, mut row)| {
                    let src = &raw[y * w * channels..(y + 1) * w * channels];
                    for (o, px) in row.iter_mut().zip(src.chunks_exact(channels)) {
                        *o = lut[px[c] as usize];
                    }
                });
            band
        };
        let bands = Bands::of((0..n).map(|c| plane(c, &colour_lut)).collect());
        let alpha = has_alpha.then(|| plane(channels - 1, &alpha_lut));
        return Picture { bands, alpha, encoding };
    }
    let rgba = img.to_rgba32f();
    let decode = |v: f32| {
        if encoding == Encoding::LinearF32 {
            v as f64
        } else {
            srgb_to_linear(v as f64)
        }
    };
    let bands = Bands::of(
        (0..n)
            .map(|c| ndarray::Array2::from_shape_fn((h, w), |(y, x)| decode(rgba.get_pixel(x as u32, y as u32)[c])))
            .collect(),
    );
    let alpha = has_alpha
        .then(|| ndarray::Array2::from_shape_fn((h, w), |(y, x)| rgba.get_pixel(x as u32, y as u32)[3] as f64));
    Picture { bands, alpha, encoding }
}

/// A picture's code values at `bits` per sample, `channels` interleaved (1: grey; 3: RGB; 4:
/// RGBA, grey repeated), rows in parallel: colour sRGB-encoded, alpha linear, both rounded.
fn quantise(p: &Picture, bits: u32, channels: usize) -> Vec<u16> {
    use rayon::prelude::*;
    let (h, w) = p.bands.dim();
    let top = ((1u32 << bits) - 1) as f64;
    let grey = p.bands.len() == 1;
    let mut codes = vec![0u16; w * h * channels];
    codes.par_chunks_mut(w * channels).enumerate().for_each(|(y, row)| {
        for (x, px) in row.chunks_exact_mut(channels).enumerate() {
            for (c, v) in px.iter_mut().enumerate() {
                *v = if c == 3 {
                    let a = p.alpha.as_ref().map_or(1.0, |a| a[[y, x]].clamp(0.0, 1.0));
                    (a * top).round() as u16
                } else {
                    let band = &p.bands[if grey { 0 } else { c }];
                    (linear_to_srgb(band[[y, x]]) * top).round() as u16
                };
            }
        }
    });
    codes
}

/// Encodes a picture in the format of `path`'s extension (`png` at the picture's bit depth, or
/// `exr` as linear f32).
pub fn picture_bytes(p: &Picture, path: &Path) -> Result<Vec<u8>> {
    let (h, w) = p.bands.dim();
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
            let bits = if p.encoding == Encoding::Srgb8 { 8 } else { 16 };
            // Grey without alpha stays grey; with alpha every picture is RGBA (grey repeated).
            let channels = match (grey, p.alpha.is_some()) {
                (true, false) => 1,
                (_, true) => 4,
                (false, false) => 3,
            };
            let codes = quantise(p, bits, channels);
            let size = (w as u32, h as u32);
            let bad = || Error::Unsupported("png encoding: buffer size".into());
            use image::{DynamicImage as D, ImageBuffer as B};
            let dynimg = if bits == 8 {
                let v: Vec<u8> = codes.into_iter().map(|c| c as u8).collect();
                match channels {
                    1 => D::ImageLuma8(B::from_raw(size.0, size.1, v).ok_or_else(bad)?),
                    3 => D::ImageRgb8(B::from_raw(size.0, size.1, v).ok_or_else(bad)?),
                    _ => D::ImageRgba8(B::from_raw(size.0, size.1, v).ok_or_else(bad)?),
                }
            } else {
                match channels {
                    1 => D::ImageLuma16(B::from_raw(size.0, size.1, codes).ok_or_else(bad)?),
                    3 => D::ImageRgb16(B::from_raw(size.0, size.1, codes).ok_or_else(bad)?),
                    _ => D::ImageRgba16(B::from_raw(size.0, size.1, codes).ok_or_else(bad)?),
                }
            };
            buf.get_mut().extend(encode_srgb_png(&dynimg)?);
        }
        _ => return Err(Error::invalid("out", path.display(), "a file ending in .png or .exr")),
    }
    Ok(buf.into_inner())
}
