//! The edges one `blurlab sfr` run measured (each in each channel asked for) and how they are
//! shown: the table or one edge's summary, the warnings, the CSV files, the curve's chart and a
//! chart's field map.

use blurlab::error::{Error, Result};
use blurlab::io;
use blurlab::sfr::{measure, FoundEdge, Roi, Sfr, SfrOptions};
use blurlab::transfer::Transfer;
use blurlab_cli::plot::{palette, FieldMap, LineChart, Mark, Series};
use clap::ValueEnum;
use std::path::Path;

/// Which channel of a colour picture to measure.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Channel {
    /// Red.
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// Luminance (Rec. 709 weights of linear R, G, B).
    Y,
    /// R, G, B and luminance in one run, each edge found once (on the luminance).
    All,
}

impl Channel {
    /// Its name in tables and CSV.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Channel::R => "r",
            Channel::G => "g",
            Channel::B => "b",
            Channel::Y => "y",
            Channel::All => "all",
        }
    }
}

/// The one band to measure.
pub(crate) fn band(picture: &io::Picture, channel: Channel) -> ndarray::Array2<f64> {
    let b = &picture.bands;
    if b.len() < 3 {
        return b[0].clone();
    }
    match channel {
        Channel::R => b[0].clone(),
        Channel::G => b[1].clone(),
        Channel::B => b[2].clone(),
        Channel::Y | Channel::All => picture.luminance(),
    }
}

/// The edge normal's direction in the picture (unit vector, x right, y down).
pub(crate) fn normal(sfr: &Sfr) -> (f64, f64) {
    let t = sfr.angle_deg.to_radians();
    if sfr.horizontal {
        (-t.sin(), t.cos())
    } else {
        (t.cos(), -t.sin())
    }
}

/// A chart point `(x, y)`.
pub(crate) type Point = (f64, f64);

/// A model's prediction at frequency `f` along `n`: `(|H|, |H|·|sinc(f nₓ) sinc(f n_y)|)`.
pub(crate) fn predicted(transfer: &Transfer, n: (f64, f64), f: f64) -> (f64, f64) {
    let h = transfer.eval(f * n.0, f * n.1).norm();
    let aperture = (blurlab::numeric::sinc(f * n.0) * blurlab::numeric::sinc(f * n.1)).abs();
    (h, h * aperture)
}

/// How many regions and channels a run measured (which columns its table and CSV need).
#[derive(Clone, Copy)]
pub(crate) struct Shape {
    pub(crate) regions: usize,
    pub(crate) channels: usize,
}

/// A chart's edges, one line each (figures in cycles per pixel, or per mm with `--pitch`).
pub(crate) fn table(edges: &[Measured], shape: Shape, units: Units, (w, h): (usize, usize)) {
    let unit = if units.pitch.is_some() {
        "cycles/mm"
    } else {
        "cycles/pixel"
    };
    if shape.regions > 1 {
        blurlab::outln!("{} slanted edges found in the {w}×{h} picture", shape.regions);
    }
    blurlab::outln!("MTF figures in {unit}:");
    blurlab::outln!(
        "{:>4}  {:>7}  {:>15}  {:>8}  {:>17}  {:>7}  {:>7}  {:>7}  {:>7}  {:>8}",
        "edge",
        "channel",
        "middle (x, y)",
        "slant",
        "region X,Y,W,H",
        "MTF50",
        "MTF50P",
        "MTF10",
        "SFR@Nyq",
        "noise σ"
    );
    let f = |v: Option<f64>| {
        v.map_or("—".into(), |v| {
            format!("{:.4}", units.pitch.map_or(v, |p| v * 1000.0 / p))
        })
    };
    for e in edges {
        let (r, s) = (e.roi, &e.sfr);
        let middle = e
            .found
            .map_or(String::new(), |f| format!("({:.1}, {:.1})", f.centre.0, f.centre.1));
        blurlab::outln!(
            "{:>4}  {:>7}  {:>15}  {:>7.2}°  {:>17}  {:>7}  {:>7}  {:>7}  {:>7}  {:>8.1e}",
            e.index + 1,
            e.channel.name(),
            middle,
            s.angle_deg,
            format!("{},{},{},{}", r.x, r.y, r.w, r.h),
            f(s.mtf50()),
            f(s.mtf50p()),
            f(s.mtf10()),
            s.at(0.5).map_or("—".into(), |v| format!("{v:.4}")),
            s.noise
        );
    }
}

/// One edge measured in one channel, and where.
pub(crate) struct Measured {
    /// Which region (0-based, in the order found).
    pub(crate) index: usize,
    pub(crate) roi: Roi,
    /// Where the edge finder found it (`None` with `--roi`).
    pub(crate) found: Option<FoundEdge>,
    pub(crate) channel: Channel,
    pub(crate) sfr: Sfr,
    /// What may bias it.
    pub(crate) warnings: Vec<String>,
}

impl Measured {
    pub(crate) fn of(
        image: &ndarray::Array2<f64>,
        (index, roi, found): (usize, Roi, Option<FoundEdge>),
        degree: usize,
        channel: Channel,
        coded: bool,
    ) -> Result<Measured> {
        let sfr = measure(image, roi, SfrOptions { degree })?;
        Ok(Measured {
            index,
            roi,
            found,
            channel,
            warnings: blurlab::sfr::warnings(image, roi, &sfr, coded),
            sfr,
        })
    }

    /// "edge 3, channel g: " as far as the run needs it.
    pub(crate) fn label(&self, shape: Shape) -> String {
        match (shape.regions > 1, shape.channels > 1) {
            (true, true) => format!("edge {}, channel {}: ", self.index + 1, self.channel.name()),
            (true, false) => format!("edge {}: ", self.index + 1),
            (false, true) => format!("channel {}: ", self.channel.name()),
            (false, false) => String::new(),
        }
    }

    /// The leading CSV cells the run needs (`edge,` and `channel,`).
    pub(crate) fn cells(&self, shape: Shape) -> String {
        let mut s = String::new();
        if shape.regions > 1 {
            s.push_str(&format!("{},", self.index + 1));
        }
        if shape.channels > 1 {
            s.push_str(&format!("{},", self.channel.name()));
        }
        s
    }
}

/// The CSV header cells [`Measured::cells`] fills.
pub(crate) fn header_cells(shape: Shape) -> String {
    let mut s = String::new();
    if shape.regions > 1 {
        s.push_str("edge,");
    }
    if shape.channels > 1 {
        s.push_str("channel,");
    }
    s
}

/// `--out`: one edge's curve, or a chart's field map.
pub(crate) fn figure(
    edges: &[&Measured],
    transfer: Option<&Transfer>,
    image: &ndarray::Array2<f64>,
    path: &Path,
    input: &Path,
) -> Result<Vec<u8>> {
    let svg = path.extension().is_some_and(|e| e == "svg");
    if edges.len() > 1 {
        if svg {
            return Err(Error::invalid(
                "out",
                path.display(),
                "a .png field map (a chart of several edges)",
            ));
        }
        let marks: Vec<(Roi, String)> = edges
            .iter()
            .map(|e| (e.roi, e.sfr.mtf50().map_or("—".into(), |f| format!("{f:.3}"))))
            .collect();
        let title = format!(
            "MTF50 (cycles/pixel) of the {} edges of {}",
            edges.len(),
            input.display()
        );
        return FieldMap {
            image,
            marks: &marks,
            title,
        }
        .png();
    }
    let e = &edges[0];
    let chart = chart(&e.sfr, transfer, normal(&e.sfr), input);
    if svg {
        Ok(chart.svg(900, 600)?.into_bytes())
    } else {
        chart.png(900, 600)
    }
}

/// Frequencies in cycles per pixel, and per mm where the pitch is known.
#[derive(Clone, Copy)]
pub(crate) struct Units {
    /// Pixel pitch, µm.
    pub(crate) pitch: Option<f64>,
}

impl Units {
    pub(crate) fn show(&self, f: Option<f64>) -> String {
        match (f, self.pitch) {
            (None, _) => "not reached".into(),
            (Some(f), None) => format!("{f:.4} cycles/pixel"),
            (Some(f), Some(p)) => format!("{f:.4} cycles/pixel ({:.1} cycles/mm)", f * 1000.0 / p),
        }
    }
}

pub(crate) fn summary(sfr: &Sfr, transfer: Option<&Transfer>, units: Units) {
    let n = normal(sfr);
    let orientation = if sfr.horizontal { "horizontal" } else { "vertical" };
    blurlab::outln!(
        "{orientation} edge {:.3}° from the {orientation}, {} {} used; noise σ {:.2e}",
        sfr.angle_deg,
        sfr.rows,
        if sfr.horizontal { "columns" } else { "rows" },
        sfr.noise
    );
    blurlab::outln!(
        "MTF50 {}, MTF50P {}, MTF10 {}; SFR at Nyquist (0.5 cycles/pixel) {}",
        units.show(sfr.mtf50()),
        units.show(sfr.mtf50p()),
        units.show(sfr.mtf10()),
        sfr.at(0.5).map_or("not reached".into(), |v| format!("{v:.4}"))
    );
    blurlab::outln!(
        "error terms: support {:.1e} (relative), interpolation gap {:.3} px (error ≤ gap²/8·|E''|)",
        sfr.window_bound,
        sfr.max_gap
    );
    if let Some(t) = transfer {
        let worst = sfr
            .points
            .iter()
            .filter(|p| p.frequency <= 0.5)
            .map(|p| (p.frequency, (p.sfr - predicted(t, n, p.frequency).1).abs()))
            .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        blurlab::outln!(
            "largest gap to the model's |H|·aperture below 0.5 cycles/pixel: {:.2e} at {:.3}",
            worst.1,
            worst.0
        );
    }
}

/// `--csv`: every edge's curve (`edge` and `channel` columns first where the run has several).
pub(crate) fn curves_csv(edges: &[Measured], shape: Shape, transfer: Option<&Transfer>, units: Units) -> String {
    let mut s = String::new();
    for (k, e) in edges.iter().enumerate() {
        let block = csv(&e.sfr, transfer, normal(&e.sfr), units);
        for (i, line) in block.lines().enumerate() {
            match (i, k) {
                (0, 0) => s.push_str(&header_cells(shape)),
                (0, _) => continue,
                _ => s.push_str(&e.cells(shape)),
            }
            s.push_str(line);
            s.push('\n');
        }
    }
    s
}

/// `--esf`: every edge's ESF and LSF on the bins' distances along the normal.
pub(crate) fn esf_csv(edges: &[Measured], shape: Shape) -> String {
    let mut s = header_cells(shape) + "distance_px,esf,lsf\n";
    for e in edges {
        // The LSF sits at the ESF's bins 1 … n − 2 (a central difference).
        for (i, [d, v]) in e.sfr.esf.iter().enumerate() {
            let l = i
                .checked_sub(1)
                .and_then(|j| e.sfr.lsf.get(j))
                .map_or(String::new(), |l| format!("{:e}", l[1] + 0.0));
            s.push_str(&e.cells(shape));
            s.push_str(&format!("{d:e},{v:e},{l}\n"));
        }
    }
    s
}

pub(crate) fn csv(sfr: &Sfr, transfer: Option<&Transfer>, n: (f64, f64), units: Units) -> String {
    let mut s = String::from("frequency,sfr,noise_sd");
    if units.pitch.is_some() {
        s.push_str(",cycles_per_mm");
    }
    if transfer.is_some() {
        s.push_str(",model_h,model_h_aperture");
    }
    s.push('\n');
    for p in &sfr.points {
        s.push_str(&format!("{:e},{:e},{:e}", p.frequency, p.sfr, p.noise_sd));
        if let Some(pitch) = units.pitch {
            s.push_str(&format!(",{:e}", p.frequency * 1000.0 / pitch));
        }
        if let Some(t) = transfer {
            let (h, ha) = predicted(t, n, p.frequency);
            s.push_str(&format!(",{h:e},{ha:e}"));
        }
        s.push('\n');
    }
    s
}

/// The highest frequency the SFR chart shows: the sampling frequency. Past it the 4×-binned ESF
/// holds only the sampling's aliases (the CSV keeps every bin).
const CHART_TOP: f64 = 1.0;

pub(crate) fn chart(sfr: &Sfr, transfer: Option<&Transfer>, n: (f64, f64), input: &Path) -> LineChart {
    let shown = sfr
        .points
        .iter()
        .take_while(|p| p.frequency <= CHART_TOP + 1e-9)
        .count();
    let band = &sfr.noise_interval(0.95)[..shown];
    let points = &sfr.points[..shown];
    let measured: Vec<(f64, f64)> = points.iter().map(|p| (p.frequency, p.sfr)).collect();
    let mut series = vec![Series {
        label: "measured SFR".into(),
        points: measured,
        colour: (0, 0, 0),
        dashed: false,
    }];
    if band.iter().any(|b| *b > 0.0) {
        for (sign, label) in [(1.0, "95 % noise interval"), (-1.0, "")] {
            series.push(Series {
                label: label.into(),
                points: points
                    .iter()
                    .zip(band)
                    .map(|(p, b)| (p.frequency, p.sfr + sign * b))
                    .collect(),
                colour: (150, 150, 150),
                dashed: true,
            });
        }
    }
    if let Some(t) = transfer {
        let (h, ha): (Vec<Point>, Vec<Point>) = points
            .iter()
            .map(|p| {
                let (h, ha) = predicted(t, n, p.frequency);
                ((p.frequency, h), (p.frequency, ha))
            })
            .unzip();
        series.push(Series {
            label: "model |H| (continuous)".into(),
            points: h,
            colour: palette(0),
            dashed: false,
        });
        series.push(Series {
            label: "model |H| × pixel aperture".into(),
            points: ha,
            colour: palette(1),
            dashed: false,
        });
    }
    LineChart {
        title: format!("slanted-edge SFR of {} ({:.2}° edge)", input.display(), sfr.angle_deg),
        x_label: "frequency along the edge normal (cycles per pixel)".into(),
        y_label: "SFR".into(),
        series,
        log_x: false,
        log_y: false,
        marks: [
            Some(Mark {
                x: 0.5,
                label: "Nyquist".into(),
            }),
            sfr.mtf50().map(|f| Mark {
                x: f,
                label: format!("MTF50 {f:.3}"),
            }),
        ]
        .into_iter()
        .flatten()
        .collect(),
    }
}

#[cfg(test)]
mod tests {
    use blurlab::chart::{EdgeBlur, SlantedEdge};
    use blurlab::sfr::{measure, Roi, SfrOptions};

    /// The SFR chart spans 0 … 1 cycle/pixel, past which the binned ESF holds only aliases (the
    /// measurement itself runs to 2), and marks Nyquist and the measured MTF50 (its axis had run
    /// to 1.75 with neither marked).
    #[test]
    fn the_sfr_chart_stops_at_the_sampling_frequency_and_marks_nyquist_and_mtf50() {
        let blur = EdgeBlur::BSpline { order: 1, width: 3.0 };
        let picture = SlantedEdge::centred(64, 128, 5.0, blur).picture(64, 128).unwrap();
        let roi = Roi {
            x: 0,
            y: 0,
            w: 64,
            h: 128,
        };
        let sfr = measure(&picture, roi, SfrOptions::default()).unwrap();
        assert!(
            sfr.points.last().unwrap().frequency > 1.5,
            "the measurement runs past the chart"
        );
        let chart = crate::sfr_edges::chart(
            &sfr,
            None,
            crate::sfr_edges::normal(&sfr),
            std::path::Path::new("edge.png"),
        );
        let top = chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold(0.0f64, f64::max);
        assert!((top - 1.0).abs() <= 0.03, "the chart's data end at {top}");
        let marks: Vec<(f64, &str)> = chart.marks.iter().map(|m| (m.x, m.label.as_str())).collect();
        let mtf50 = sfr.mtf50().unwrap();
        assert!(marks.contains(&(0.5, "Nyquist")), "{marks:?}");
        assert!(
            marks.iter().any(|(x, l)| *x == mtf50 && l.starts_with("MTF50")),
            "{marks:?}"
        );
    }
}
