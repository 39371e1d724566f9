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
        // Regions and labels over the picture; each label outside its region, away from its
        // neighbours (a square's other edges), so it covers neither the edge nor another label.
        let at = |x: usize, y: usize| ((x as f64 / scale) as i32, (y as f64 / scale) as i32 + TITLE as i32);
        let boxes: Vec<Box2> = self
            .marks
            .iter()
            .map(|(roi, _)| (at(roi.x, roi.y), at(roi.x + roi.w, roi.y + roi.h)))
            .collect();
        let corners = label_corners(&boxes, (width as i32, height as i32));
        let mut buf = overlay(buf, width, height, |root| {
            let e = |x: DrawingAreaErrorKind<_>| format!("{x:?}");
            for (k, (_, label)) in self.marks.iter().enumerate() {
                let (a, b) = boxes[k];
                root.draw(&Rectangle::new([a, b], ShapeStyle::from(&RED).stroke_width(2)))
                    .map_err(e)?;
                let (tx, ty) = corners[k];
                let text = ("sans-serif", 14).into_font().color(&WHITE);
                root.draw(&Rectangle::new(
                    [(tx - 3, ty - 2), (tx + LABEL.0 - 3, ty + LABEL.1 - 2)],
                    RED.filled(),
                ))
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

/// A region on the map: top-left and bottom-right corners, screen pixels.
type Box2 = ((i32, i32), (i32, i32));

/// A label's size on the map, screen pixels (its red backing).
const LABEL: (i32, i32) = (45, 18);

/// Where each box's label goes (its text's top-left corner): just outside the box, first on the
/// side facing away from the mean centre of the boxes near it (a square's other edges, within
/// twice its size; above it when none is near), then beside that side's corners, then above or
/// below, the first place that overlaps no label placed before; kept inside the map's `size`.
fn label_corners(boxes: &[Box2], size: (i32, i32)) -> Vec<(i32, i32)> {
    let centre = |(a, b): Box2| (f64::from(a.0 + b.0) / 2.0, f64::from(a.1 + b.1) / 2.0);
    let clamp = |(x, y): (i32, i32)| {
        (
            x.clamp(3, size.0 - LABEL.0 - 1),
            y.clamp(TITLE as i32 + 2, size.1 - LABEL.1),
        )
    };
    let overlaps = |p: (i32, i32), q: (i32, i32)| (p.0 - q.0).abs() < LABEL.0 + 4 && (p.1 - q.1).abs() < LABEL.1 + 2;
    let mut placed: Vec<(i32, i32)> = vec![];
    for (k, &(a, b)) in boxes.iter().enumerate() {
        let (cx, cy) = centre((a, b));
        let reach = 2.0 * f64::from((b.0 - a.0).max(b.1 - a.1));
        let near: Vec<(f64, f64)> = boxes
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != k)
            .map(|(_, &bx)| centre(bx))
            .filter(|&(x, y)| (x - cx).hypot(y - cy) < reach)
            .collect();
        let away = if near.is_empty() {
            (0.0, -1.0)
        } else {
            let n = near.len() as f64;
            (
                cx - near.iter().map(|p| p.0).sum::<f64>() / n,
                cy - near.iter().map(|p| p.1).sum::<f64>() / n,
            )
        };
        let (mx, my) = (cx as i32 - LABEL.0 / 2, cy as i32 - LABEL.1 / 2);
        let (above, below) = (a.1 - LABEL.1 - 3, b.1 + 4);
        let candidates = if away.0.abs() > away.1.abs() {
            let x = if away.0 > 0.0 { b.0 + 6 } else { a.0 - LABEL.0 - 3 };
            [(x, my), (x, a.1), (x, b.1 - LABEL.1), (mx, above), (mx, below)]
        } else {
            let y = if away.1 > 0.0 { below } else { above };
            [
                (mx, y),
                (a.0, y),
                (b.0 - LABEL.0, y),
                (a.0 - LABEL.0 - 3, my),
                (b.0 + 6, my),
            ]
        };
        let spots = candidates.map(clamp);
        let spot = spots
            .iter()
            .copied()
            .find(|&c| placed.iter().all(|&p| !overlaps(c, p)))
            .unwrap_or(spots[0]);
        placed.push(spot);
    }
    placed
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
