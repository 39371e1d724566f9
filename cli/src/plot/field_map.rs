//! A chart's field map: the picture, each measured edge's region outlined, and its figure (an
//! MTF50) beside it, so a user sees at a glance where the edges were found and how sharp each is.

use super::{plot_err, render_rgb};
use blurlab::error::{Error, Result};
use blurlab::sfr::Roi;
use ndarray::Array2;
use plotters::prelude::*;

/// Widest field map drawn, screen pixels (a larger picture is shown reduced).
const WIDTH: u32 = 960;

/// Room for the title above the picture, screen pixels.
const TITLE: u32 = 34;

/// A picture with marked regions.
pub struct FieldMap<'a> {
    /// The picture, linear light.
    pub image: &'a Array2<f64>,
    /// Each region and its label.
    pub marks: &'a [(Roi, String)],
    /// Title.
    pub title: String,
}

impl FieldMap<'_> {
    /// Renders to PNG bytes: the picture in grey (sRGB of its linear values over their largest),
    /// reduced by a whole factor to at most `WIDTH` pixels wide, regions in red, labels in white
    /// on red.
    pub fn png(&self) -> Result<Vec<u8>> {
        let (h, w) = self.image.dim();
        let step = w.div_ceil(WIDTH as usize).max(1);
        let (pw, ph) = ((w / step).max(1) as u32, (h / step).max(1) as u32);
        let (width, height) = (pw.max(320), ph + TITLE);
        blurlab::budget::check(
            "out",
            format!("{width}×{height}"),
            width as f64 * height as f64 * 3.0 * 2.0,
        )?;
        let top = self.image.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(*v));
        let grey = |x: u32, y: u32| {
            let (i, j) = ((x as usize * step).min(w - 1), (y as usize * step).min(h - 1));
            let v = blurlab::io::linear_to_srgb((self.image[[j, i]] / top).clamp(0.0, 1.0));
            (v * 255.0).round() as u8
        };
        let scale = step as f64;
        let mut buf = render_rgb(width, height, |root| {
            let e = |x: DrawingAreaErrorKind<_>| format!("{x:?}");
            root.fill(&WHITE).map_err(e)?;
            root.draw(&Text::new(self.title.as_str(), (8, 8), ("sans-serif", 17)))
                .map_err(e)?;
            Ok(())
        })
        .map_err(|x| Error::Unsupported(format!("field map: {x}")))?;
        for y in 0..ph {
            for x in 0..pw {
                let g = grey(x, y);
                let i = 3 * ((y + TITLE) as usize * width as usize + x as usize);
                buf[i..i + 3].copy_from_slice(&[g, g, g]);
            }
        }
        // Regions and labels over the picture.
        let mut buf = overlay(buf, width, height, |root| {
            let e = |x: DrawingAreaErrorKind<_>| format!("{x:?}");
            for (roi, label) in self.marks {
                let at = |x: usize, y: usize| ((x as f64 / scale) as i32, (y as f64 / scale) as i32 + TITLE as i32);
                let (a, b) = (at(roi.x, roi.y), at(roi.x + roi.w, roi.y + roi.h));
                root.draw(&Rectangle::new([a, b], ShapeStyle::from(&RED).stroke_width(2)))
                    .map_err(e)?;
                let text = ("sans-serif", 14).into_font().color(&WHITE);
                let (tx, ty) = ((a.0 + b.0) / 2 - 18, (a.1 + b.1) / 2 - 9);
                root.draw(&Rectangle::new([(tx - 3, ty - 2), (tx + 42, ty + 16)], RED.filled()))
                    .map_err(e)?;
                root.draw(&Text::new(label.as_str(), (tx, ty), text)).map_err(e)?;
            }
            Ok(())
        })?;
        let img = image::RgbImage::from_raw(width, height, std::mem::take(&mut buf))
            .ok_or_else(|| Error::Unsupported("image buffer size".into()))?;
        blurlab::io::encode_png(&img)
    }
}

/// Draws over an existing RGB buffer.
fn overlay(
    mut buf: Vec<u8>,
    width: u32,
    height: u32,
    draw: impl FnOnce(
        DrawingArea<super::text::Glyphs<BitMapBackend<'_>>, plotters::coord::Shift>,
    ) -> std::result::Result<(), String>,
) -> Result<Vec<u8>> {
    {
        let backend = super::text::Glyphs::new(BitMapBackend::with_buffer(&mut buf, (width, height)))
            .ok_or_else(|| Error::Unsupported("the embedded font does not parse".into()))?;
        draw(backend.into_drawing_area()).map_err(plot_err)?;
    }
    Ok(buf)
}
