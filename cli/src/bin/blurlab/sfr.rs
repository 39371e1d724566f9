//! `blurlab sfr`: the slanted-edge SFR of any picture — one edge in `--roi`, or every slanted
//! edge of a chart found by itself — with what MTF tools report (MTF50, MTF50P, MTF10, the SFR
//! at Nyquist, cycles per mm from `--pitch`, the ESF and LSF), and a model's analytic prediction
//! along the edge normal when one is given.

use crate::args::extension;
use blurlab::error::{Error, Result};
use blurlab::io;
use blurlab::psf::Model;
use blurlab::sfr::{find_edges, measure, FoundEdge, Roi, Sfr, SfrOptions};
use blurlab::transfer::Transfer;
use blurlab_cli::plot::{palette, FieldMap, LineChart, Series};
use clap::{Args, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
}

/// The arguments of `blurlab sfr`.
#[derive(Args)]
pub struct SfrArgs {
    /// Picture (PNG, JPEG or TIFF, decoded from sRGB to linear light unless `--linear`, or
    /// OpenEXR, linear as stored).
    pub input: PathBuf,
    /// Region holding one slanted edge: `X,Y,W,H` in pixels. Without it, the picture's slanted
    /// edges are found by themselves: a picture holding one edge across it is measured whole,
    /// a chart edge by edge (each in a region about its middle).
    #[arg(long)]
    pub roi: Option<String>,
    /// Channel to measure.
    #[arg(long, value_enum, default_value = "y")]
    pub channel: Channel,
    /// Layer of an OpenEXR picture (as for `blur --layer`).
    #[arg(long)]
    pub layer: Option<String>,
    /// Edge fit: 1 (a straight edge) or 2 (a curved one).
    #[arg(long, default_value_t = 1)]
    pub fit: usize,
    /// Also write the curve as CSV (frequency along the normal, SFR, noise sd, and the model's
    /// columns; for a chart, one block of rows per edge, numbered in the first column).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Also write the ESF and LSF as CSV (distance from the edge along its normal in pixels,
    /// ESF, LSF; for a chart, per edge as for `--csv`).
    #[arg(long)]
    pub esf: Option<PathBuf>,
    /// Chart (.png or .svg): the curve with its noise interval; for a chart of several edges,
    /// a field map (the picture with each edge's region and MTF50), PNG.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Read a PNG, JPEG or TIFF's code values as linear light instead of decoding them from
    /// sRGB (a raw or linearised capture; or to compare with tools that measure code values, as
    /// sfrmat5 does without an OECF).
    #[arg(long)]
    pub linear: bool,
    /// Pixel pitch in micrometres: the frequencies are also given in cycles per mm (line pairs
    /// per mm).
    #[arg(long)]
    pub pitch: Option<f64>,
    /// A model (PSF specs, as for `psf`) whose prediction is drawn beside the measurement: its
    /// continuous |H| along the normal, and |H| times the pixel square's aperture, which is what
    /// an area-sampled edge measures.
    #[arg(long, num_args = 1..)]
    pub model: Vec<String>,
}

/// `X,Y,W,H`.
pub(crate) fn parse_roi(text: &str) -> Result<Roi> {
    let parts: Vec<Option<usize>> = text.split(',').map(|p| p.trim().parse().ok()).collect();
    match parts.as_slice() {
        [Some(x), Some(y), Some(w), Some(h)] => Ok(Roi {
            x: *x,
            y: *y,
            w: *w,
            h: *h,
        }),
        _ => Err(Error::invalid("roi", text, "four whole numbers X,Y,W,H (pixels)")),
    }
}

/// The one band to measure.
fn band(picture: &io::Picture, channel: Channel) -> ndarray::Array2<f64> {
    let b = &picture.bands;
    if b.len() < 3 {
        return b[0].clone();
    }
    match channel {
        Channel::R => b[0].clone(),
        Channel::G => b[1].clone(),
        Channel::B => b[2].clone(),
        Channel::Y => picture.luminance(),
    }
}

/// The edge normal's direction in the picture (unit vector, x right, y down).
fn normal(sfr: &Sfr) -> (f64, f64) {
    let t = sfr.angle_deg.to_radians();
    if sfr.horizontal {
        (-t.sin(), t.cos())
    } else {
        (t.cos(), -t.sin())
    }
}

/// A chart point `(x, y)`.
type Point = (f64, f64);

/// A model's prediction at frequency `f` along `n`: `(|H|, |H|·|sinc(f nₓ) sinc(f n_y)|)`.
fn predicted(transfer: &Transfer, n: (f64, f64), f: f64) -> (f64, f64) {
    let h = transfer.eval(f * n.0, f * n.1).norm();
    let aperture = (blurlab::numeric::sinc(f * n.0) * blurlab::numeric::sinc(f * n.1)).abs();
    (h, h * aperture)
}

/// `blurlab sfr`.
pub fn sfr(a: &SfrArgs) -> Result<ExitCode> {
    if let Some(out) = &a.out {
        extension("out", out, &["png", "svg"])?;
    }
    for (field, path) in [("csv", &a.csv), ("esf", &a.esf)] {
        if let Some(p) = path {
            extension(field, p, &["csv"])?;
        }
    }
    if !(1..=2).contains(&a.fit) {
        return Err(Error::invalid("fit", a.fit, "1 (a line) or 2 (a quadratic)"));
    }
    if let Some(p) = a.pitch {
        if !(p.is_finite() && p > 0.0) {
            return Err(Error::invalid("pitch", p, "a pixel pitch in micrometres, positive"));
        }
    }
    let transfer = model_transfer(&a.model)?;
    let (mut picture, _) = io::read_picture_layer(&a.input, a.layer.as_deref())?;
    if a.linear {
        if picture.encoding == io::Encoding::LinearF32 {
            return Err(Error::invalid(
                "linear",
                a.input.display(),
                "a PNG, JPEG or TIFF (an OpenEXR file is linear already)",
            ));
        }
        // The decoder applied the sRGB curve: undone exactly (to rounding), the code values.
        for b in &mut picture.bands {
            b.mapv_inplace(io::linear_to_srgb);
        }
    }
    let image = band(&picture, a.channel);
    let (h, w) = image.dim();
    let edges = match &a.roi {
        Some(text) => vec![Measured::of(&image, parse_roi(text)?, None, a.fit)?],
        None => found_edges(&image, a)?,
    };
    let units = Units { pitch: a.pitch };
    let mut set = vec![];
    if let Some(path) = &a.csv {
        set.push((path.clone(), curves_csv(&edges, transfer.as_ref(), units).into_bytes()));
    }
    if let Some(path) = &a.esf {
        set.push((path.clone(), esf_csv(&edges).into_bytes()));
    }
    if let Some(path) = &a.out {
        set.push((path.clone(), figure(&edges, transfer.as_ref(), &image, path, &a.input)?));
    }
    io::write_set(&set)?;
    let coded = picture.encoding != io::Encoding::LinearF32;
    if edges.len() > 1 {
        table(&edges, units, (w, h));
        for (k, e) in edges.iter().enumerate() {
            for warning in warnings(&image, e, coded) {
                blurlab::outln!("warning: edge {}: {warning}", k + 1);
            }
        }
    } else {
        if let Some(f) = edges[0].found {
            let r = edges[0].roi;
            blurlab::outln!(
                "one slanted edge found: middle ({:.1}, {:.1}), boundary {:.0} px; measured in {}",
                f.centre.0,
                f.centre.1,
                f.length,
                if r == Roi::whole(w, h) {
                    "the whole picture".to_string()
                } else {
                    format!("region {},{},{},{}", r.x, r.y, r.w, r.h)
                }
            );
        }
        summary(&edges[0].sfr, transfer.as_ref(), units);
        for warning in warnings(&image, &edges[0], coded) {
            blurlab::outln!("warning: {warning}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A chart's edges, one line each (figures in cycles per pixel, or per mm with `--pitch`).
fn table(edges: &[Measured], units: Units, (w, h): (usize, usize)) {
    let unit = if units.pitch.is_some() {
        "cycles/mm"
    } else {
        "cycles/pixel"
    };
    blurlab::outln!(
        "{} slanted edges found in the {w}×{h} picture; MTF figures in {unit}:",
        edges.len()
    );
    blurlab::outln!(
        "{:>4}  {:>15}  {:>8}  {:>17}  {:>7}  {:>7}  {:>7}  {:>7}  {:>8}",
        "edge",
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
    for (k, e) in edges.iter().enumerate() {
        let (r, s) = (e.roi, &e.sfr);
        let middle = e
            .found
            .map_or(String::new(), |f| format!("({:.1}, {:.1})", f.centre.0, f.centre.1));
        blurlab::outln!(
            "{:>4}  {:>15}  {:>7.2}°  {:>17}  {:>7}  {:>7}  {:>7}  {:>7}  {:>8.1e}",
            k + 1,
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

/// What may bias an edge's measurement: pixels at the code range's ends in its region (`coded`:
/// the picture came from integer codes, so 0 and 1 are the ends), and a step barely above the
/// noise.
fn warnings(image: &ndarray::Array2<f64>, e: &Measured, coded: bool) -> Vec<String> {
    let r = e.roi;
    let region = image.slice(ndarray::s![r.y..r.y + r.h, r.x..r.x + r.w]);
    let mut out = vec![];
    if coded {
        let n = region.len() as f64;
        let top = region.iter().filter(|&&v| v >= 1.0 - 1e-9).count() as f64 / n;
        let bottom = region.iter().filter(|&&v| v <= 1e-12).count() as f64 / n;
        for (share, end) in [(top, "top"), (bottom, "bottom")] {
            if share >= 0.01 {
                out.push(format!(
                    "clipped: {:.0} % of the region's pixels are at the {end} code, so the ESF's plateau there is cut and the SFR is biased (lower the exposure, or pick a region away from it)",
                    100.0 * share
                ));
            }
        }
    }
    // The step between the ESF's two ends against the noise per pixel.
    let esf = &e.sfr.esf;
    let ends = esf.len().min(16) / 2;
    if ends > 0 {
        let mean = |v: &[[f64; 2]]| v.iter().map(|p| p[1]).sum::<f64>() / v.len() as f64;
        let step = (mean(&esf[esf.len() - ends..]) - mean(&esf[..ends])).abs();
        if step < 20.0 * e.sfr.noise {
            out.push(format!(
                "low contrast: the edge's step {step:.3e} is {:.1} times the noise σ {:.2e} a pixel; the SFR's noise interval is wide",
                step / e.sfr.noise,
                e.sfr.noise
            ));
        }
    }
    out
}

/// One edge measured, and where.
struct Measured {
    roi: Roi,
    /// Where the edge finder found it (`None` with `--roi`).
    found: Option<FoundEdge>,
    sfr: Sfr,
}

impl Measured {
    fn of(image: &ndarray::Array2<f64>, roi: Roi, found: Option<FoundEdge>, degree: usize) -> Result<Measured> {
        Ok(Measured {
            roi,
            found,
            sfr: measure(image, roi, SfrOptions { degree })?,
        })
    }
}

/// Without `--roi`: the picture's slanted edges. One edge whose boundary runs across most of the
/// picture is measured in the whole picture (every row helps against noise); several, each in
/// its own region; none is an error naming the picture, not the `--roi` that was not given.
fn found_edges(image: &ndarray::Array2<f64>, a: &SfrArgs) -> Result<Vec<Measured>> {
    let (h, w) = image.dim();
    let found = find_edges(image)?;
    let across = |e: &FoundEdge| {
        let d = e.direction_deg.to_radians();
        let extent = (w as f64 * d.cos().abs()).max(h as f64 * d.sin().abs());
        e.length >= 0.6 * extent
    };
    match found.as_slice() {
        [one] if across(one) => Ok(vec![Measured::of(image, Roi::whole(w, h), Some(*one), a.fit)?]),
        [] => Err(Error::invalid(
            "input",
            a.input.display(),
            format!(
                "a picture holding a straight edge between two tones, {}°–{}° from an axis and at least {} px long (none was found; give --roi X,Y,W,H for one)",
                blurlab::sfr::SLANTS.0,
                blurlab::sfr::SLANTS.1,
                blurlab::sfr::MIN_RUN
            ),
        )),
        many => many.iter().map(|e| Measured::of(image, e.roi, Some(*e), a.fit)).collect(),
    }
}

/// The model's closed-form transfer function, if one was given.
fn model_transfer(specs: &[String]) -> Result<Option<Transfer>> {
    if specs.is_empty() {
        return Ok(None);
    }
    let model = Model::from_specs(specs)?;
    Transfer::for_model(&model).map(Some).ok_or_else(|| {
        Error::invalid(
            "model",
            specs.join(" "),
            "a model with a closed-form transfer function (see `blurlab validate`)",
        )
    })
}

/// `--out`: one edge's curve, or a chart's field map.
fn figure(
    edges: &[Measured],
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
struct Units {
    /// Pixel pitch, µm.
    pitch: Option<f64>,
}

impl Units {
    fn show(&self, f: Option<f64>) -> String {
        match (f, self.pitch) {
            (None, _) => "not reached".into(),
            (Some(f), None) => format!("{f:.4} cycles/pixel"),
            (Some(f), Some(p)) => format!("{f:.4} cycles/pixel ({:.1} cycles/mm)", f * 1000.0 / p),
        }
    }
}

fn summary(sfr: &Sfr, transfer: Option<&Transfer>, units: Units) {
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

/// `--csv`: every edge's curve (an `edge` column first when there are several).
fn curves_csv(edges: &[Measured], transfer: Option<&Transfer>, units: Units) -> String {
    let many = edges.len() > 1;
    let mut s = String::new();
    for (k, e) in edges.iter().enumerate() {
        let block = csv(&e.sfr, transfer, normal(&e.sfr), units);
        for (i, line) in block.lines().enumerate() {
            if i == 0 && k > 0 {
                continue;
            }
            if many {
                s.push_str(&if i == 0 {
                    "edge,".to_string()
                } else {
                    format!("{},", k + 1)
                });
            }
            s.push_str(line);
            s.push('\n');
        }
    }
    s
}

/// `--esf`: every edge's ESF and LSF on the bins' distances along the normal.
fn esf_csv(edges: &[Measured]) -> String {
    let many = edges.len() > 1;
    let mut s = String::from(if many {
        "edge,distance_px,esf,lsf\n"
    } else {
        "distance_px,esf,lsf\n"
    });
    for (k, e) in edges.iter().enumerate() {
        // The LSF sits at the ESF's bins 1 … n − 2 (a central difference).
        for (i, [d, v]) in e.sfr.esf.iter().enumerate() {
            let l = i
                .checked_sub(1)
                .and_then(|j| e.sfr.lsf.get(j))
                .map_or(String::new(), |l| format!("{:e}", l[1] + 0.0));
            if many {
                s.push_str(&format!("{},", k + 1));
            }
            s.push_str(&format!("{d:e},{v:e},{l}\n"));
        }
    }
    s
}

fn csv(sfr: &Sfr, transfer: Option<&Transfer>, n: (f64, f64), units: Units) -> String {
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

fn chart(sfr: &Sfr, transfer: Option<&Transfer>, n: (f64, f64), input: &Path) -> LineChart {
    let band = sfr.noise_interval(0.95);
    let measured: Vec<(f64, f64)> = sfr.points.iter().map(|p| (p.frequency, p.sfr)).collect();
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
                points: sfr
                    .points
                    .iter()
                    .zip(&band)
                    .map(|(p, b)| (p.frequency, p.sfr + sign * b))
                    .collect(),
                colour: (150, 150, 150),
                dashed: true,
            });
        }
    }
    if let Some(t) = transfer {
        let (h, ha): (Vec<Point>, Vec<Point>) = sfr
            .points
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
    }
}
