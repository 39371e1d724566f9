//! The line chart: several series over linear or log axes that span the data, with vertical
//! marks (Nyquist, MTF50) and a legend placed where it hides the fewest points.

use super::axes::Ticks;
use super::legend::{dense, draw_legend};
use super::{render_png, Series};
use blurlab::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A general chart of several series, optionally on log axes, drawn as lines or points.
#[derive(Debug, Clone)]
pub struct LineChart {
    /// Title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Series (`dashed` ones are drawn as points only).
    pub series: Vec<Series>,
    /// Log-scale x.
    pub log_x: bool,
    /// Log-scale y.
    pub log_y: bool,
    /// Vertical marks across the plot (Nyquist, MTF50), each labelled at its top.
    pub marks: Vec<Mark>,
}

/// A vertical line across a chart at `x`, labelled.
#[derive(Debug, Clone)]
pub struct Mark {
    /// Where, in data units.
    pub x: f64,
    /// What it marks.
    pub label: String,
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (if log { 1e-3 } else { 0.0 }, 1.0);
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = (hi - lo).abs().max(1e-12) * 0.05;
        (lo - pad, hi + pad)
    }
}

/// A line chart's two axes: each spans its data with a margin (5 % of the span on a linear
/// axis, a factor 1.5 on a log one).
fn line_axes(chart: &LineChart) -> (Ticks, Ticks) {
    let axis = |values: Vec<f64>, log: bool| {
        let (lo, hi) = range(values.into_iter(), log);
        if log {
            Ticks::log(lo, hi)
        } else {
            Ticks::linear(lo, hi, 8)
        }
    };
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    (
        axis(points().map(|p| p.0).collect(), chart.log_x),
        axis(points().map(|p| p.1).collect(), chart.log_y),
    )
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &LineChart) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let (x, y) = line_axes(chart);
    let mut c = ChartBuilder::on(&root)
        .caption(&chart.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .x_label_formatter(&|v| x.label(*v))
        .y_label_formatter(&|v| y.label(*v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let grey = ShapeStyle {
        color: RGBColor(120, 120, 120).to_rgba(),
        filled: false,
        stroke_width: 1,
    };
    for m in &chart.marks {
        let Some(mx) = x.place(m.x).filter(|v| x.range.contains(v)) else {
            continue;
        };
        c.draw_series(DashedLineSeries::new(
            [(mx, y.range.start), (mx, y.range.end)],
            6,
            4,
            grey,
        ))
        .map_err(e)?;
        let (px, py) = c.backend_coord(&(mx, y.range.end));
        root.draw(&Text::new(m.label.as_str(), (px + 4, py + 4), ("sans-serif", 12)))
            .map_err(e)?;
    }
    // Drawn last to first, so that the first series (the measured one) lies on top; a line of
    // many points has no markers, which would hide the curves beneath it.
    let mut drawn = vec![];
    let style_of = |s: &Series| ShapeStyle {
        color: RGBColor(s.colour.0, s.colour.1, s.colour.2).to_rgba(),
        filled: s.dashed,
        stroke_width: 2,
    };
    for s in chart.series.iter().rev() {
        let style = style_of(s);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter_map(|p| Some((x.place(p.0)?, y.place(p.1)?)))
            .collect();
        drawn.extend(dense(&pts));
        let many = pts.len() > 40;
        if s.dashed {
            let radius = if many { 2 } else { 4 };
            c.draw_series(pts.iter().map(|&p| Circle::new(p, radius, style)))
                .map_err(e)?;
        } else {
            c.draw_series(LineSeries::new(pts.clone(), style)).map_err(e)?;
            if !many {
                c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, style)))
                    .map_err(e)?;
            }
        }
    }
    // The legend lists the series in their own order (plotters lists them in drawing order,
    // which is reversed above): an empty series each, carrying its label and swatch.
    for s in chart.series.iter().filter(|s| !s.label.is_empty()) {
        let style = style_of(s);
        let entry = c
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label(s.label.as_str());
        if s.dashed {
            entry.legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
        } else {
            entry.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
    }
    let labels: Vec<&str> = chart
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    draw_legend(&mut c, &drawn, &labels)?;
    root.present().map_err(e)?;
    Ok(())
}

impl LineChart {
    /// Renders to PNG bytes.
    pub fn png(&self, width: u32, height: u32) -> Result<Vec<u8>> {
        render_png(width, height, |root| draw_lines(root, self))
    }

    /// Renders to an SVG document.
    pub fn svg(&self, width: u32, height: u32) -> Result<String> {
        super::svg_text::svg_document((width, height), |root| draw_lines(root, self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(points: Vec<(f64, f64)>) -> Series {
        Series {
            label: "s".into(),
            points,
            colour: (0, 0, 0),
            dashed: false,
        }
    }

    /// A line chart's axes span its data: every point inside, and no more than the stated
    /// margin beyond the data on either side.
    #[test]
    fn a_line_chart_s_axes_span_its_data() {
        // Line charts, linear and log: inside, and within the margin.
        for (log, points) in [
            (false, vec![(0.0, -0.2), (1.0, 1.3), (0.4, 0.5)]),
            (true, vec![(1e-3, 2e-9), (10.0, 4e-2), (0.5, 1e-5)]),
        ] {
            let chart = LineChart {
                title: "t".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: vec![series(points.clone())],
                log_x: log,
                log_y: log,
                marks: vec![],
            };
            let (x, y) = line_axes(&chart);
            let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
            let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
            for (axis, values) in [(&x, xs), (&y, ys)] {
                let placed: Vec<f64> = values.iter().filter_map(|v| axis.place(*v)).collect();
                let (lo, hi) = placed
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(*v), a.1.max(*v)));
                let margin = if log {
                    1.5f64.log10() + 1e-9
                } else {
                    0.05 * (hi - lo) + 1e-9
                };
                assert!(
                    axis.range.start <= lo && axis.range.end >= hi,
                    "{axis:?} against {lo}…{hi}"
                );
                assert!(
                    lo - axis.range.start <= margin && axis.range.end - hi <= margin,
                    "{axis:?} against {lo}…{hi}"
                );
            }
        }
    }

    /// An SVG chart carries its text as the embedded font's glyphs: no `<text>` for a viewer to
    /// set in another font, every `<use>` naming a glyph defined in the document, and the
    /// centred title's glyphs centred on the figure.
    #[test]
    fn svg_text_is_the_embedded_font_s_glyphs() {
        let chart = LineChart {
            title: "WWWW".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "s".into(),
                points: vec![(0.0, 0.0), (1.0, 1.0)],
                colour: (0, 0, 0),
                dashed: false,
            }],
            log_x: false,
            log_y: false,
            marks: vec![],
        };
        let svg = chart.svg(600, 400).unwrap();
        assert!(!svg.contains("<text"), "{svg}");
        let defined: Vec<&str> = svg
            .split("<path id=\"")
            .skip(1)
            .map(|s| s.split('"').next().unwrap())
            .collect();
        let uses: Vec<&str> = svg
            .split("href=\"#")
            .skip(1)
            .map(|s| s.split('"').next().unwrap())
            .collect();
        assert!(
            !uses.is_empty() && uses.iter().all(|u| defined.contains(u)),
            "{defined:?} {uses:?}"
        );
        // The title is the only text with four `W`s: their pen positions straddle the centre.
        let w = ab_glyph::FontRef::try_from_slice(notosans::REGULAR_TTF).unwrap();
        let id = format!("g{}", ab_glyph::Font::glyph_id(&w, 'W').0);
        let xs: Vec<f32> = svg
            .lines()
            .filter(|l| l.contains(&format!("#{id}\"")))
            .map(|l| {
                l.split("translate(")
                    .nth(1)
                    .unwrap()
                    .split(' ')
                    .next()
                    .unwrap()
                    .parse()
                    .unwrap()
            })
            .collect();
        assert_eq!(xs.len(), 4, "{xs:?}");
        let advance = xs[1] - xs[0];
        let middle = (xs[0] + xs[3] + advance) / 2.0;
        assert!((middle - 300.0).abs() < 6.0, "title centred at {middle}, pen at {xs:?}");
    }
}
