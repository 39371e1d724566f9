//! Colour maps a reader can read without the text: the values drawn cell for cell, with axes in
//! the map's own units and a labelled colour bar that says what each colour means.

use super::axes::{Format, Ticks};
use super::{render_rgb, text::Glyphs};
use blurlab::error::{Error, Result};
use ndarray::Array2;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;

/// How values map onto the ramp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MapScale {
    /// `0 → ` the ramp's start, `max →` its end; larger values clip.
    Linear {
        /// The value at the ramp's end.
        max: f64,
    },
    /// `log₁₀(v / max)` over `decades` decades below `max`; smaller values clip.
    Log {
        /// The value at the ramp's end.
        max: f64,
        /// Decades the ramp spans.
        decades: f64,
    },
}

impl MapScale {
    /// Position of `v` on the ramp, in `[0, 1]`.
    pub fn position(&self, v: f64) -> f64 {
        let t = match *self {
            MapScale::Linear { max } => v / max.max(f64::MIN_POSITIVE),
            MapScale::Log { max, decades } => {
                let max = max.max(f64::MIN_POSITIVE);
                ((v.max(0.0) / max).max(f64::MIN_POSITIVE).log10() + decades) / decades
            }
        };
        if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, 1.0)
        }
    }
}

/// A colour ramp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ramp {
    /// Black → purple → orange → pale yellow, perceptually ordered (inferno-like).
    Inferno,
    /// Black → white.
    Grey,
}

impl Ramp {
    /// The colour at `t ∈ [0, 1]`.
    pub fn colour(self, t: f64) -> [u8; 3] {
        let t = t.clamp(0.0, 1.0);
        match self {
            Ramp::Grey => [(t * 255.0).round() as u8; 3],
            Ramp::Inferno => {
                const STOPS: [(f64, [f64; 3]); 5] = [
                    (0.0, [0.0, 0.0, 4.0]),
                    (0.25, [87.0, 16.0, 110.0]),
                    (0.5, [188.0, 55.0, 84.0]),
                    (0.75, [249.0, 142.0, 9.0]),
                    (1.0, [252.0, 255.0, 164.0]),
                ];
                let i = STOPS.iter().position(|s| t <= s.0).unwrap_or(4).max(1);
                let ((a, ca), (b, cb)) = (STOPS[i - 1], STOPS[i]);
                let u = (t - a) / (b - a);
                [0, 1, 2].map(|k| (ca[k] + u * (cb[k] - ca[k])).round() as u8)
            }
        }
    }
}

/// One axis of a map: the values at the map's two outer edges (left then right, or top then
/// bottom) and what they measure.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Value at the first edge (left or top).
    pub first: f64,
    /// Value at the second edge (right or bottom).
    pub last: f64,
    /// What the axis measures, with its unit.
    pub label: String,
}

impl Axis {
    /// Pixel columns or rows `0 … n` (cell edges), labelled `label`.
    pub fn pixels(n: usize, label: &str) -> Axis {
        Axis {
            first: 0.0,
            last: n as f64,
            label: label.into(),
        }
    }

    /// Frequencies of an `n`-point DFT laid out with DC at index `⌊n/2⌋` (as
    /// [`ColourMap::centred`] lays it out), in cycles per pixel, edge to edge.
    pub fn frequencies(n: usize, label: &str) -> Axis {
        let first = (-((n / 2) as f64) - 0.5) / n as f64;
        Axis {
            first,
            last: first + 1.0,
            label: label.into(),
        }
    }
}

/// A map of `values` (`[row, column]`, row 0 at the top), each cell `zoom × zoom` screen
/// pixels, with axes and a colour bar.
#[derive(Debug, Clone)]
pub struct ColourMap<'a> {
    /// The values.
    pub values: &'a Array2<f64>,
    /// Screen pixels per cell side (≥ 1).
    pub zoom: u32,
    /// Title above the map.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// How values map onto the ramp.
    pub scale: MapScale,
    /// The ramp.
    pub ramp: Ramp,
    /// What the colour bar measures, with its unit.
    pub bar_label: String,
}

/// Largest map side drawn, in screen pixels (a figure, not a data file).
pub const MAX_MAP_SIDE: u32 = 8192;

/// Bytes a colour map holds per screen pixel while it is drawn and encoded: the RGB buffer (3)
/// and the PNG encoder's filtered rows and output. Measured: a 3204×3204 map peaked at about
/// 10 bytes a pixel above its weights.
const BYTES_PER_SCREEN_PIXEL: f64 = 12.0;

const LEFT: u32 = 64;
const TITLE: u32 = 30;
const X_AXIS: u32 = 44;
const BAR: u32 = 14;
const BAR_AXIS: u32 = 44;
const RIGHT: u32 = 24;
const MIN_BAR_WIDTH: u32 = 260;
/// A map shorter than this names its vertical axis under the horizontal one's title.
const SHORT_MAP: u32 = 120;

/// The height under the map for its tick labels and axis titles.
fn x_axis(mh: u32) -> u32 {
    if mh < SHORT_MAP {
        X_AXIS + 16
    } else {
        X_AXIS
    }
}

impl ColourMap<'_> {
    /// `values` rearranged so that DC (index 0) sits at `⌊n/2⌋` on both axes, like numpy's
    /// `fftshift`, for drawing a DFT with [`Axis::frequencies`].
    pub fn centred(values: &Array2<f64>) -> Array2<f64> {
        let (h, w) = values.dim();
        Array2::from_shape_fn((h, w), |(y, x)| values[[(y + h - h / 2) % h, (x + w - w / 2) % w]])
    }

    /// Renders to PNG bytes: the map cell for cell, its axes, and the colour bar below.
    pub fn png(&self) -> Result<Vec<u8>> {
        let (rows, cols) = self.values.dim();
        let zoom = self.zoom.max(1);
        let (mw, mh) = (cols as u64 * zoom as u64, rows as u64 * zoom as u64);
        if rows == 0 || cols == 0 || mw > MAX_MAP_SIDE as u64 || mh > MAX_MAP_SIDE as u64 {
            return Err(Error::invalid(
                "map",
                format!("{cols}×{rows} cells at zoom {zoom}"),
                format!("1 to {MAX_MAP_SIDE} screen pixels a side"),
            ));
        }
        let (mw, mh) = (mw as u32, mh as u32);
        // Wide enough for the title (17 px type, about 9 px a character): a small render's
        // map had cut its title short.
        let title_width = self.title.chars().count() as u32 * 9;
        let width = LEFT + mw.max(MIN_BAR_WIDTH).max(title_width) + RIGHT;
        let height = TITLE + mh + x_axis(mh) + BAR + BAR_AXIS;
        blurlab::budget::check(
            "zoom",
            format!("{zoom} ({width}×{height} screen pixels)"),
            width as f64 * height as f64 * BYTES_PER_SCREEN_PIXEL,
        )?;
        let mut areas = Areas::default();
        let mut buf = render_rgb(width, height, |root| {
            areas = self.frame(root, mw, mh)?;
            Ok(())
        })?;
        let Areas {
            map: (map_x, map_y),
            bar: (bar_x, bar_y),
        } = areas;
        let ramp = |t: f64| self.ramp.colour(t);
        let z = zoom as i32;
        blit(&mut buf, width, (map_x, map_y), |dx, dy| {
            let (r, c) = (((dy / z) as usize).min(rows - 1), ((dx / z) as usize).min(cols - 1));
            ramp(self.scale.position(self.values[[r, c]]))
        });
        let bar_w = (bar_x.end - bar_x.start).max(1) as f64;
        blit(&mut buf, width, (bar_x, bar_y), |dx, _| ramp((dx as f64 + 0.5) / bar_w));
        let img = image::RgbImage::from_raw(width, height, buf)
            .ok_or_else(|| Error::Unsupported("image buffer size".into()))?;
        blurlab::io::encode_png(&img)
    }

    /// Draws the title, the map's axes and the bar's axis; returns the pixel ranges the map and
    /// the bar fill.
    fn frame(
        &self,
        root: DrawingArea<Glyphs<BitMapBackend<'_>>, Shift>,
        mw: u32,
        mh: u32,
    ) -> std::result::Result<Areas, String> {
        let e = |x: DrawingAreaErrorKind<_>| format!("{x:?}");
        root.fill(&WHITE).map_err(e)?;
        root.draw(&Text::new(self.title.as_str(), (LEFT as i32, 6), ("sans-serif", 17)))
            .map_err(e)?;
        let label = ("sans-serif", 13);
        let x_area = x_axis(mh);
        let map_area = root.clone().shrink((0, TITLE), (LEFT + mw, mh + x_area));
        let mut map = ChartBuilder::on(&map_area)
            .x_label_area_size(x_area)
            .y_label_area_size(LEFT)
            .build_cartesian_2d(self.x.first..self.x.last, self.y.last..self.y.first)
            .map_err(e)?;
        // A map too short for a rotated axis title names its vertical axis on a second line
        // under the horizontal one's.
        let short_map = mh < SHORT_MAP;
        let x_format = Format::for_range(self.x.first, self.x.last);
        let y_format = Format::for_range(self.y.first, self.y.last);
        map.configure_mesh()
            .disable_mesh()
            .y_desc(if short_map { "" } else { self.y.label.as_str() })
            .x_labels(((mw / 60) as usize).max(1))
            .y_labels(((mh / 40) as usize).max(1))
            .x_label_formatter(&|v| x_format.label(*v))
            .y_label_formatter(&|v| y_format.label(*v))
            .label_style(label)
            .draw()
            .map_err(e)?;
        // The axis titles are drawn here rather than by plotters, which centres them on the map
        // and clips them at its edges: under a map narrower than its title, they are centred on
        // the figure's column (the colour bar's) instead.
        let mut lines = vec![self.x.label.clone()];
        if short_map {
            lines.push(format!("vertical: {}", self.y.label));
        }
        let widest = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u32 * 7;
        let centre = if widest + 8 > mw {
            LEFT + mw.max(MIN_BAR_WIDTH) / 2
        } else {
            LEFT + mw / 2
        };
        let centred = TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        for (i, line) in lines.iter().enumerate() {
            let y = (TITLE + mh + 22 + 16 * i as u32) as i32;
            root.draw(&Text::new(line.as_str(), (centre as i32, y), centred.clone()))
                .map_err(e)?;
        }
        let bar_width = mw.max(MIN_BAR_WIDTH);
        let bar_area = root
            .clone()
            .shrink((0, TITLE + mh + x_area), (LEFT + bar_width, BAR + BAR_AXIS));
        let mut bar = ChartBuilder::on(&bar_area);
        bar.x_label_area_size(BAR_AXIS).y_label_area_size(LEFT);
        let (map_x, map_y) = map.plotting_area().get_pixel_range();
        let (bar_x, bar_y) = match self.scale {
            MapScale::Linear { max } => {
                let bar_format = Format::for_range(0.0, max);
                let mut c = bar.build_cartesian_2d(0.0..max, 0.0..1.0).map_err(e)?;
                c.configure_mesh()
                    .disable_mesh()
                    .disable_y_axis()
                    .x_desc(self.bar_label.as_str())
                    .x_labels(((bar_width / 50) as usize).max(3))
                    .x_label_formatter(&|v| bar_format.label(*v))
                    .label_style(label)
                    .draw()
                    .map_err(e)?;
                c.plotting_area().get_pixel_range()
            }
            MapScale::Log { decades, .. } => {
                let ticks = Ticks::log(10f64.powf(-decades), 1.0);
                let mut c = bar.build_cartesian_2d(ticks.clone(), 0.0..1.0).map_err(e)?;
                c.configure_mesh()
                    .disable_mesh()
                    .disable_y_axis()
                    .x_desc(self.bar_label.as_str())
                    .x_label_formatter(&|v| ticks.label(*v))
                    .label_style(label)
                    .draw()
                    .map_err(e)?;
                c.plotting_area().get_pixel_range()
            }
        };
        Ok(Areas {
            map: (map_x, map_y),
            bar: (bar_x, bar_y),
        })
    }
}

/// Where the map and the colour bar sit in the figure: `(x range, y range)` in pixels.
#[derive(Default)]
struct Areas {
    map: (Range<i32>, Range<i32>),
    bar: (Range<i32>, Range<i32>),
}

/// Writes `colour(dx, dy)` into the RGB buffer over the pixel ranges `(xs, ys)`.
fn blit(buf: &mut [u8], width: u32, (xs, ys): (Range<i32>, Range<i32>), colour: impl Fn(i32, i32) -> [u8; 3]) {
    for y in ys.clone() {
        for x in xs.clone() {
            let i = 3 * (y as usize * width as usize + x as usize);
            buf[i..i + 3].copy_from_slice(&colour(x - xs.start, y - ys.start));
        }
    }
}
