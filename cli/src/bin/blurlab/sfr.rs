//! `blurlab sfr`: the slanted-edge SFR of any picture — one edge in `--roi`, or every slanted
//! edge of a chart found by itself — with what MTF tools report (MTF50, MTF50P, MTF10, the SFR
//! at Nyquist, cycles per mm from `--pitch`, the ESF and LSF), and a model's analytic prediction
//! along the edge normal when one is given.

use crate::args::extension;
use crate::sfr_edges::{band, curves_csv, esf_csv, figure, summary, table, Channel, Measured, Shape, Units};
use crate::sfr_star::StarArgs;
use blurlab::error::{Error, Result};
use blurlab::io;
use blurlab::psf::Model;
use blurlab::sfr::{measurement_regions, FoundEdge, Roi};
use blurlab::transfer::Transfer;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// The arguments of `blurlab sfr`.
#[derive(Args)]
pub struct SfrArgs {
    /// Picture (PNG, JPEG or TIFF, decoded from sRGB to linear light unless `--linear`, or
    /// OpenEXR, linear as stored).
    pub input: PathBuf,
    /// Region holding one slanted edge: `X,Y,W,H` in pixels. Without it, the picture's slanted
    /// edges are found by themselves: a picture holding one edge across it is measured whole,
    /// a chart edge by edge (each in a region about its middle).
    #[arg(long, allow_hyphen_values = true)]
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
    #[arg(long, allow_hyphen_values = true)]
    pub pitch: Option<f64>,
    /// A model (PSF specs, as for `psf`) whose prediction is drawn beside the measurement: its
    /// continuous |H| along the normal, and |H| times the pixel square's aperture, which is what
    /// an area-sampled edge measures.
    #[arg(long, num_args = 1..)]
    pub model: Vec<String>,
    /// Instead of edges, a Siemens star: `CX,CY,R`, its centre (pixels, refined from the
    /// picture within 1.5 px) and radius; the MTF is measured against direction, in
    /// `--segments` angular segments.
    #[arg(long, allow_hyphen_values = true)]
    pub star: Option<String>,
    /// The star's cycles a turn (found from its outer ring if not given).
    #[arg(long, requires = "star")]
    pub cycles: Option<usize>,
    /// The star's angular segments, each measured on its own.
    #[arg(long, requires = "star", default_value_t = 8)]
    pub segments: usize,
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
        for mut b in picture.bands.bands_mut() {
            b.mapv_inplace(io::linear_to_srgb);
        }
    }
    // The edges are found once, on the channel asked for (the luminance for all of them).
    let finder = if a.channel == Channel::All {
        Channel::Y
    } else {
        a.channel
    };
    let image = band(&picture, finder);
    if let Some(spec) = &a.star {
        return star(&image, spec, a);
    }
    let (h, w) = image.dim();
    let rois = match &a.roi {
        Some(text) => vec![(parse_roi(text)?, None)],
        None => found_regions(&image, a)?,
    };
    let channels = match (a.channel, picture.bands.len() >= 3) {
        (Channel::All, true) => vec![Channel::R, Channel::G, Channel::B, Channel::Y],
        (Channel::All, false) => vec![Channel::Y],
        (c, _) => vec![c],
    };
    let coded = picture.encoding != io::Encoding::LinearF32;
    let mut edges = vec![];
    for &c in &channels {
        let values = if c == finder { image.clone() } else { band(&picture, c) };
        for (index, &(roi, found)) in rois.iter().enumerate() {
            edges.push(Measured::of(&values, (index, roi, found), a.fit, c, coded)?);
        }
    }
    edges.sort_by_key(|e| e.index);
    let shape = Shape {
        regions: rois.len(),
        channels: channels.len(),
    };
    let units = Units { pitch: a.pitch };
    let mut set = vec![];
    if let Some(path) = &a.csv {
        set.push((
            path.clone(),
            curves_csv(&edges, shape, transfer.as_ref(), units).into_bytes(),
        ));
    }
    if let Some(path) = &a.esf {
        set.push((path.clone(), esf_csv(&edges, shape).into_bytes()));
    }
    if let Some(path) = &a.out {
        let shown: Vec<&Measured> = edges
            .iter()
            .filter(|e| e.channel == channels[channels.len() - 1])
            .collect();
        set.push((path.clone(), figure(&shown, transfer.as_ref(), &image, path, &a.input)?));
    }
    io::write_set(&set)?;
    if let [(r, Some(f))] = rois.as_slice() {
        blurlab::outln!(
            "one slanted edge found: middle ({:.1}, {:.1}), boundary {:.0} px; measured in {}",
            f.centre.0,
            f.centre.1,
            f.length,
            if *r == Roi::whole(w, h) {
                "the whole picture".to_string()
            } else {
                format!("region {},{},{},{}", r.x, r.y, r.w, r.h)
            }
        );
    }
    if edges.len() > 1 {
        table(&edges, shape, units, (w, h));
    } else {
        summary(&edges[0].sfr, transfer.as_ref(), units);
    }
    for e in &edges {
        for warning in &e.warnings {
            blurlab::outln!("warning: {}{warning}", e.label(shape));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `--star`: the star's measurement, after refusing the edge flags it does not take.
fn star(image: &ndarray::Array2<f64>, spec: &str, a: &SfrArgs) -> Result<ExitCode> {
    for (field, given) in [
        ("roi", a.roi.is_some()),
        ("out", a.out.is_some()),
        ("esf", a.esf.is_some()),
        ("model", !a.model.is_empty()),
        ("pitch", a.pitch.is_some()),
    ] {
        if given {
            return Err(Error::invalid(
                field,
                "given",
                "nothing with --star (it takes --csv, --cycles and --segments)",
            ));
        }
    }
    let star = StarArgs {
        spec,
        cycles: a.cycles,
        segments: a.segments,
        csv: a.csv.as_deref(),
    };
    crate::sfr_star::star(image, star)
}

/// Without `--roi`: the picture's slanted edges ([`measurement_regions`]); none is an error
/// naming the picture, not the `--roi` that was not given.
fn found_regions(image: &ndarray::Array2<f64>, a: &SfrArgs) -> Result<Vec<(Roi, Option<FoundEdge>)>> {
    let found = measurement_regions(image)?;
    if found.is_empty() {
        return Err(Error::invalid(
            "input",
            a.input.display(),
            format!(
                "a picture holding a straight edge between two tones, {}°–{}° from an axis and at least {} px long (none was found; give --roi X,Y,W,H for one)",
                blurlab::sfr::SLANTS.0,
                blurlab::sfr::SLANTS.1,
                blurlab::sfr::MIN_RUN
            ),
        ));
    }
    Ok(found.into_iter().map(|(r, e)| (r, Some(e))).collect())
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
