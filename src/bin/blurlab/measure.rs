//! `blurlab sfr`: the slanted-edge SFR of any picture, with the analytic prediction of a model
//! along the edge normal when one is given.

use crate::args::extension;
use blurlab::error::{Error, Result};
use blurlab::io;
use blurlab::plot::{palette, LineChart, Series};
use blurlab::psf::Model;
use blurlab::sfr::{measure, Roi, Sfr, SfrOptions};
use blurlab::transfer::Transfer;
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
    /// Picture (PNG, decoded from sRGB to linear light, or OpenEXR, linear as stored).
    pub input: PathBuf,
    /// Region holding one slanted edge: `X,Y,W,H` in pixels (default: the whole picture).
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
    /// columns).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Chart (.png or .svg).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A model (PSF specs, as for `psf`) whose prediction is drawn beside the measurement: its
    /// continuous |H| along the normal, and |H| times the pixel square's aperture, which is what
    /// an area-sampled edge measures.
    #[arg(long, num_args = 1..)]
    pub model: Vec<String>,
}

/// `X,Y,W,H`.
fn parse_roi(text: &str) -> Result<Roi> {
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
        Channel::Y => &b[0] * 0.2126 + &b[1] * 0.7152 + &b[2] * 0.0722,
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
    if let Some(csv) = &a.csv {
        extension("csv", csv, &["csv"])?;
    }
    let transfer = match a.model.is_empty() {
        true => None,
        false => {
            let model = Model::from_specs(&a.model)?;
            Some(Transfer::for_model(&model).ok_or_else(|| {
                Error::invalid(
                    "model",
                    a.model.join(" "),
                    "a model with a closed-form transfer function (see `blurlab validate`)",
                )
            })?)
        }
    };
    let (picture, _) = io::read_picture_layer(&a.input, a.layer.as_deref())?;
    let image = band(&picture, a.channel);
    let (h, w) = image.dim();
    let roi = match &a.roi {
        Some(text) => parse_roi(text)?,
        None => Roi { x: 0, y: 0, w, h },
    };
    let sfr = measure(&image, roi, SfrOptions { degree: a.fit })?;
    let n = normal(&sfr);
    let mut set = vec![];
    if let Some(path) = &a.csv {
        set.push((path.clone(), csv(&sfr, transfer.as_ref(), n).into_bytes()));
    }
    if let Some(path) = &a.out {
        let chart = chart(&sfr, transfer.as_ref(), n, &a.input);
        let bytes = if path.extension().is_some_and(|e| e == "svg") {
            chart.svg(900, 600)?.into_bytes()
        } else {
            chart.png(900, 600)?
        };
        set.push((path.clone(), bytes));
    }
    io::write_set(&set)?;
    summary(&sfr, transfer.as_ref(), n);
    Ok(ExitCode::SUCCESS)
}

fn summary(sfr: &Sfr, transfer: Option<&Transfer>, n: (f64, f64)) {
    let show = |x: Option<f64>| x.map_or("not reached".to_string(), |f| format!("{f:.4} cycles/pixel"));
    blurlab::outln!(
        "{} edge {:.3}° from the {}, {} rows used; noise σ {:.2e}",
        if sfr.horizontal { "horizontal" } else { "vertical" },
        sfr.angle_deg,
        if sfr.horizontal { "horizontal" } else { "vertical" },
        sfr.rows,
        sfr.noise
    );
    blurlab::outln!("MTF50 {}, MTF10 {}", show(sfr.mtf50()), show(sfr.mtf10()));
    blurlab::outln!(
        "error terms: window {:.1e} (relative), interpolation gap {:.3} px (error ≤ gap²/8·|E''|)",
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

fn csv(sfr: &Sfr, transfer: Option<&Transfer>, n: (f64, f64)) -> String {
    let mut s = String::from("frequency,sfr,noise_sd");
    if transfer.is_some() {
        s.push_str(",model_h,model_h_aperture");
    }
    s.push('\n');
    for p in &sfr.points {
        s.push_str(&format!("{:e},{:e},{:e}", p.frequency, p.sfr, p.noise_sd));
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
        let at = |i: usize| {
            sfr.points.iter().map(move |p| {
                (
                    p.frequency,
                    [predicted(t, n, p.frequency).0, predicted(t, n, p.frequency).1][i],
                )
            })
        };
        series.push(Series {
            label: "model |H| (continuous)".into(),
            points: at(0).collect(),
            colour: palette(0),
            dashed: false,
        });
        series.push(Series {
            label: "model |H| × pixel aperture".into(),
            points: at(1).collect(),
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
