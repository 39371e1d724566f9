//! The travelling curtain's part of the rendered-MTF page (THEORY §4.3): for each target seen
//! through a slit or a rolling shutter, the reference's SFR against the derived prediction and
//! against the paper's (3-16) in both readings of its `d`, the edge's skew, and the paper's
//! method's error; and the figure of a rolling shutter's skew, the paper's method beside the
//! reference.

use super::rendered::{cutoffs, Row};
use blurlab::error::Result;
use blurlab::pipeline::{compute, Options};
use blurlab::scene::Scene;
use ndarray::Array2;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The scene of the skew figure (built in; `scenes/rolling.toml`).
pub const SKEW_SCENE: &str = "rolling";

/// Reference time samples per point sample for the skew figure.
pub const SKEW_SAMPLES: u32 = 16;

/// Degrees of the edge with unit normal `n` from the vertical, as the SFR reports it.
fn edge_angle(n: [f64; 2]) -> f64 {
    (-n[1]).atan2(n[0]).to_degrees()
}

/// `(largest |reference − prediction|, its ratio to the reference's bound)` over the row.
fn gap(row: &Row, prediction: impl Fn(&super::rendered::Compared) -> f64) -> (f64, f64) {
    row.points.iter().fold((0.0f64, 0.0f64), |(g, r), p| {
        let e = (p.reference - prediction(p)).abs();
        (g.max(e), r.max(e / p.reference_bound))
    })
}

/// Whether a prediction holds (every point within the reference's bound), as a word.
fn verdict(ratio: f64) -> &'static str {
    if ratio <= 1.0 {
        "holds"
    } else {
        "fails"
    }
}

/// The curtain's section of the page: a table of the rows whose scene has a curtain (empty
/// when none has).
pub fn section(rows: &[Row]) -> String {
    let rows: Vec<&Row> = rows.iter().filter(|r| r.target.curtain.is_some()).collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Travelling curtains: the derived model against the paper's (3-16)\n\n\
         Each row's scene has a `camera.curtain` (THEORY §4.3): every point of the film sees the shutter \
         delayed by when the slit reaches it. The **derived** prediction is the motion's `|H|` read at \
         `f·n/k` times the aperture (n the instant's edge normal, k the stretch `|n − (n·v)∇D|`, D the \
         delay across the film): a slit moving with the motion stretches the blur by 1/k, one moving \
         against it shrinks it, and a rolling shutter skews the edge. The **paper's** prediction is the \
         motion's `|H|` along the instant's edge normal (as if every point saw the same window) times \
         (3-16)'s triangle `1 − |f|/d`, read two ways: with `d` the diffraction cut-off of the aperture \
         strip the slit leaves open, `w p/(λ δ)` cycles per pixel (w the slit's width, p the pitch, δ its \
         distance; infinite at the film), and literally, `d` = slit width over aperture radius taken as \
         cycles per pixel (what `focal-plane:cutoff` takes). A prediction **holds** where the reference's \
         SFR stays within its bound (the same bound as the table above: it is derived from the closed-form \
         picture, not from either prediction).\n\n\
         | target | curtain | k | edge: measured / derived / paper's | reference − derived (÷ bound) | reference − (3-16), diffraction d (÷ bound) | reference − (3-16), literal d (÷ bound) | d: diffraction / literal (c/px) | paper's method − derived; RMS against the true picture |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let t = &r.target;
        let c = t.curtain.expect("rows with a curtain");
        let (derived, dr) = gap(r, |p| p.continuous);
        let (quoted, qr) = gap(r, |p| p.quoted);
        let (literal, lr) = gap(r, |p| p.literal);
        let paper = r
            .points
            .iter()
            .map(|p| (p.paper - p.continuous).abs())
            .fold(0.0, f64::max);
        let (d_diffraction, d_literal) = cutoffs(t);
        let show = |d: Option<f64>| d.map_or("∞".to_string(), |d| format!("{d:.3}"));
        let curtain = format!(
            "{:?}, travel {}{}{}",
            c.curtain.direction,
            c.curtain.travel,
            if c.curtain.distance > 0.0 {
                format!(", δ = {}", c.curtain.distance)
            } else {
                String::new()
            },
            if c.curtain.lines { ", lines" } else { "" }
        )
        .to_lowercase();
        let instant = t.skew.map_or(t.normal, |k| k.normal);
        let _ = writeln!(
            md,
            "| [{}](#{}) | {curtain} | {:.4} | {:.2}° / {:.2}° / {:.2}° | {derived:.1e} ({dr:.2}): {} | {quoted:.1e} ({qr:.2}): {} | {literal:.1e} ({lr:.2}): {} | {} / {} | {paper:.1e}; {:.1e} |",
            r.name,
            r.name,
            t.skew.map_or(1.0, |k| k.stretch),
            r.angle_deg,
            edge_angle(t.normal),
            edge_angle(instant),
            verdict(dr),
            verdict(qr),
            verdict(lr),
            show(d_diffraction),
            show(d_literal),
            r.paper_rms,
        );
    }
    md += "\nA still scene gets the same dose everywhere (every film point's window has the shutter's whole \
           mass, whatever its delay), so the still defocused edge's transfer function is the lens's alone, \
           and (3-16)'s triangle is absent from a geometric render: its cut-off is a diffraction effect \
           (THEORY §4.3), here far above the pixel grid's frequencies, while the literal reading applies a \
           blur no ray carries. Under motion the paper's prediction misses by the curtain's stretch and skew, \
           which the derived model carries. The paper's method under a curtain is blurred in bands of \
           output lines, each with its own delayed window (`blur::bands`): its SFR departs from the derived \
           prediction by the staircase of its bands (at most the band tolerance, 0.1 px, of \
           displacement), and its row in the table above is held against the SFR of its own closed-form banded picture.\n\n";
    md += &format!(
        "![A rolling shutter's skew: the instant, the paper's method and the reference](rendered-mtf/{SKEW_SCENE}.png)\n\n\
         *The `{SKEW_SCENE}` scene (`blurlab scenes`): rows read top to bottom over one time unit, each exposed \
         for 0.1. Left to right: the instant, the paper's method (bands of rows), the reference \
         ({SKEW_SAMPLES} time samples per point sample). Upright edges of things moving right lean: a \
         point moving at v pixels per unit time is seen in row r at x₀ + v·(r + ½)·T_r/H, a slope of v·T_r/H \
         pixels per row (THEORY §4.3).*\n"
    );
    md
}

/// The skew figure: the instant, the paper's method and the reference of [`SKEW_SCENE`] side
/// by side (sRGB PNG), as a file to write.
pub fn skew_figure(dir: &Path) -> Result<(PathBuf, Vec<u8>)> {
    let scene = Scene::load_or_builtin(Path::new(SKEW_SCENE))?;
    let options = Options {
        reference: Some(SKEW_SAMPLES),
        seed: 1,
        ..Options::default()
    };
    let (images, _) = compute(&scene, SKEW_SCENE, &options)?;
    let reference = images.reference.expect("a reference was asked for");
    let gap = 4;
    let (h, w) = images.blurred[0].dim();
    let bands = blurlab::bands::Bands::from_fn(3, |b| {
        let mut out = Array2::from_elem((h, 3 * w + 2 * gap), 1.0);
        for (k, picture) in [&images.instantaneous, &images.blurred, &reference].iter().enumerate() {
            let x0 = k * (w + gap);
            out.slice_mut(ndarray::s![.., x0..x0 + w]).assign(&picture[b]);
        }
        out
    })?;
    let path = dir.join("rendered-mtf").join(format!("{SKEW_SCENE}.png"));
    let bytes = blurlab::io::picture_bytes(
        &blurlab::io::Picture {
            bands,
            alpha: None,
            encoding: blurlab::io::Encoding::Srgb8,
        },
        &path,
    )?;
    Ok((path, bytes))
}
