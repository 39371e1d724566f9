//! The MTF chart: the curves over a linear panel, their error and its bound over a log panel
//! that spans the errors' own decades.

use super::axes::Ticks;
use super::legend::{dense, draw_legend};
use super::{render_png, Series};
use blurlab::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

/// An MTF chart: the upper panel shows the curves on a linear scale, the lower panel the
/// log-scale `errors` (e.g. |numeric − grid| and its bound).
#[derive(Debug, Clone)]
pub struct MtfChart {
    /// Title naming the case.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Upper-panel curves.
    pub curves: Vec<Series>,
    /// Lower-panel curves (log scale; values ≤ 0 are drawn at the floor).
    pub errors: Vec<Series>,
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &MtfChart) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let (_, h) = root.dim_in_pixel();
    // The error panel only where there are errors to draw (a model with no closed form has
    // none: its panel had been an empty frame with an empty legend).
    let errors: Vec<&Series> = chart.errors.iter().collect();
    let (upper, lower) = if !errors.iter().any(|s| s.points.iter().any(|p| p.1 > 0.0)) {
        (root.clone(), None)
    } else {
        let (u, l) = root.split_vertically(h * 62 / 100);
        (u, Some(l))
    };
    let (xmax, ymax) = upper_axes(chart);
    let mut c = ChartBuilder::on(&upper)
        .caption(&chart.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..xmax, 0f64..ymax)
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc("MTF |H|")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    for s in &chart.curves {
        let col = RGBColor(s.colour.0, s.colour.1, s.colour.2);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: false,
            stroke_width: if s.dashed { 1 } else { 2 },
        };
        if s.dashed {
            c.draw_series(s.points.iter().map(|&(x, y)| Circle::new((x, y), 2, style)))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, style));
        } else {
            c.draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
    }
    let all: Vec<(f64, f64)> = chart.curves.iter().flat_map(|s| dense(&s.points)).collect();
    let labels: Vec<&str> = chart.curves.iter().map(|s| s.label.as_str()).collect();
    draw_legend(&mut c, &all, &labels)?;
    if let Some(lower) = lower {
        draw_errors(&lower, &errors, xmax, &chart.x_label)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// The error panel: `log₁₀` of each value on a linear axis spanning the data's decades, with a
/// tick every decade (see `axes`); an exact zero has no logarithm and is left out (the curve
/// breaks there), as the axis title says.
fn draw_errors<DB: DrawingBackend>(
    lower: &DrawingArea<DB, Shift>,
    errors: &[&Series],
    xmax: f64,
    x_label: &str,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    let zeros = errors.iter().any(|s| s.points.iter().any(|p| p.1 == 0.0));
    let y = error_axis(errors);
    let hi = y.range.end;
    let mut c = ChartBuilder::on(lower)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..xmax, y.clone())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(x_label)
        .y_desc(if zeros {
            "error (exact zeros not drawn)"
        } else {
            "error"
        })
        .y_label_formatter(&|v| y.label(*v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let mut drawn = vec![];
    for s in errors {
        let col = RGBColor(s.colour.0, s.colour.1, s.colour.2);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        // Runs of positive values, each its own line; non-finite values sit at the top.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![vec![]];
        for &(x, v) in &s.points {
            match log_or(v, hi) {
                Some(ly) => runs.last_mut().expect("one run").push((x, ly)),
                None => runs.push(vec![]),
            }
        }
        if runs.iter().all(|r| r.is_empty()) {
            // Nothing to draw on a log axis: said in the legend, not left out silently.
            c.draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), style))
                .map_err(e)?
                .label(format!("{}: exactly 0 everywhere", s.label))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            continue;
        }
        let mut first = true;
        for run in runs.into_iter().filter(|r| !r.is_empty()) {
            drawn.extend(dense(&run));
            let series = c.draw_series(LineSeries::new(run, style)).map_err(e)?;
            if std::mem::take(&mut first) {
                series
                    .label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
    }
    // The longest entry: an all-zero series' label gains ": exactly 0 everywhere".
    let labels: Vec<String> = errors
        .iter()
        .map(|s| format!("{}: exactly 0 everywhere", s.label))
        .collect();
    let labels: Vec<&str> = labels.iter().map(String::as_str).collect();
    draw_legend(&mut c, &drawn, &labels)
}

/// The upper panel's axes, `0..xmax` and `0..ymax`: the largest frequency of any series, and 5 %
/// above the larger of 1 (an MTF's value at zero) and the largest value.
fn upper_axes(chart: &MtfChart) -> (f64, f64) {
    let xmax = chart
        .curves
        .iter()
        .chain(&chart.errors)
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(0.0f64, f64::max)
        .max(1e-9);
    let ymax = chart
        .curves
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(1.0f64, f64::max)
        * 1.05;
    (xmax, ymax)
}

/// The error panel's axis: whole decades from the one below the smallest positive value to the
/// one above the largest (at least one decade), in `log₁₀` units.
fn error_axis(errors: &[&Series]) -> Ticks {
    let positive = || {
        errors
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let lo = positive().fold(f64::INFINITY, f64::min).log10().floor();
    let hi = positive().fold(0.0f64, f64::max).log10().ceil().max(lo + 1.0);
    Ticks::log(10f64.powf(lo), 10f64.powf(hi))
}

/// `log₁₀ y` for a positive value, `top` for a non-finite one, `None` for zero or below.
fn log_or(y: f64, top: f64) -> Option<f64> {
    if !y.is_finite() {
        Some(top)
    } else if y > 0.0 {
        Some(y.log10())
    } else {
        None
    }
}

impl MtfChart {
    /// Renders to PNG bytes (`width × height` pixels).
    pub fn png(&self, width: u32, height: u32) -> Result<Vec<u8>> {
        render_png(width, height, |root| draw(root, self))
    }

    /// Renders to an SVG document.
    pub fn svg(&self, width: u32, height: u32) -> Result<String> {
        super::svg_text::svg_document((width, height), |root| draw(root, self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The error panel spans its data's decades, exact zeros left out (an error axis had run
    /// from 1e-18 to 1 around data between 1e-6 and 1e-1).
    #[test]
    fn the_error_axis_spans_the_errors_decades() {
        let errors = Series {
            label: "e".into(),
            points: vec![(0.0, 0.0), (0.1, 3e-6), (0.2, 0.04), (0.3, 0.0)],
            colour: (0, 0, 0),
            dashed: false,
        };
        let axis = error_axis(&[&errors]);
        assert_eq!((axis.range.start, axis.range.end), (-6.0, -1.0));
    }

    /// The upper panel runs from zero to the last frequency and to 5 % above the curves (an
    /// SFR above 1 included).
    #[test]
    fn the_upper_panel_spans_its_curves() {
        let curve = |points: Vec<(f64, f64)>| Series {
            label: "c".into(),
            points,
            colour: (0, 0, 0),
            dashed: false,
        };
        let chart = MtfChart {
            title: "t".into(),
            x_label: "u".into(),
            curves: vec![curve(vec![(0.0, 1.0), (0.3, 0.2), (0.7, 0.0)]), curve(vec![(0.1, 1.2)])],
            errors: vec![],
        };
        assert_eq!(upper_axes(&chart), (0.7, 1.2 * 1.05));
    }

    /// The error panel draws its curves inside the panel: a constant error of 1e-15 in pure red
    /// must colour pixels of the lower panel's plotting area, not its top edge only.
    #[test]
    fn error_curves_land_inside_the_lower_panel() {
        let flat = |v: f64| (0..50).map(|i| (i as f64 / 100.0, v)).collect::<Vec<_>>();
        let chart = MtfChart {
            title: "t".into(),
            x_label: "u".into(),
            curves: vec![Series {
                label: "c".into(),
                points: flat(0.5),
                colour: (0, 0, 255),
                dashed: false,
            }],
            errors: vec![Series {
                label: "e".into(),
                points: flat(1e-15),
                colour: (255, 0, 0),
                dashed: false,
            }],
        };
        let (w, h) = (400u32, 400u32);
        let img = image::load_from_memory(&chart.png(w, h).unwrap()).unwrap().to_rgb8();
        // The lower panel spans rows 62 %…100 %; its axis runs 1e-18…1e-14, so 1e-15 sits about
        // three quarters of the way up, well inside.
        let red_rows: Vec<u32> = (h * 62 / 100..h)
            // The left 40 %: the legend, with its own red sample line, sits at the right.
            .filter(|&y| (0..w * 2 / 5).any(|x| img.get_pixel(x, y).0 == [255, 0, 0]))
            .collect();
        let (top, bottom) = (h * 62 / 100 + 20, h - 40);
        assert!(red_rows.iter().any(|&y| y > top && y < bottom), "red rows {red_rows:?}");
    }
}
