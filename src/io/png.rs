//! PNG encoding with the colour-space chunks that say the samples are sRGB.

use crate::error::{Error, Result};

/// Encodes an RGB image as PNG bytes.
pub fn encode_png(img: &image::RgbImage) -> Result<Vec<u8>> {
    encode_srgb_png(&image::DynamicImage::ImageRgb8(img.clone()))
}

/// A PNG of `img` marked as sRGB: the `sRGB` chunk (perceptual intent) with the `gAMA` and
/// `cHRM` chunks the PNG specification gives for readers that do not know `sRGB`. Written with
/// the `png` crate directly because the `image` crate's encoder writes no colour-space chunk.
pub(crate) fn encode_srgb_png(img: &image::DynamicImage) -> Result<Vec<u8>> {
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
        png::BitDepth::Sixteen => {
            let mut data = img.as_bytes().to_vec();
            for b in data.chunks_exact_mut(2) {
                let v = u16::from_ne_bytes([b[0], b[1]]).to_be_bytes();
                b.copy_from_slice(&v);
            }
            data
        }
        _ => img.as_bytes().to_vec(),
    };
    let err = |e: png::EncodingError| Error::Unsupported(format!("png encoding: {e}"));
    let mut buf = vec![];
    {
        let mut enc = png::Encoder::new(&mut buf, img.width(), img.height());
        enc.set_color(color);
        enc.set_depth(depth);
        // fdeflate's fast mode: a 4096² 16-bit RGB picture encodes in 1.1 s instead of 5.0 s
        // (`Balanced`), for a file 11 % larger (93 against 83 MB).
        enc.set_compression(png::Compression::Fast);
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
