//! The captured edges that ship with sfrmat5 (`test_images/v_edge.png`, `h_edge.png`, a real
//! camera's slanted edge each way), measured by blurlab and by sfrmat5 on the same code values:
//! sfrmat5 reads a PNG's codes without an OECF, so blurlab reads them as linear too (its
//! `sfr --linear`). No closed form is known here; the two curves are held against each other.
//! And the page: the synthetic cases of [`crate::sfr_peers`], then these.

use crate::sfr_peers::{measure_all, page, sfrmat5_curves, Curve, Peers};
use blurlab::error::Result;
use blurlab::sfr::{measure, Roi, SfrOptions};
use std::path::{Path, PathBuf};

/// The test pictures, in sfrmat5's checkout.
pub const FILES: [&str; 2] = ["v_edge.png", "h_edge.png"];

/// One captured edge, both tools.
#[derive(Debug, Clone)]
pub struct RealRow {
    /// File name.
    pub name: String,
    /// blurlab's MTF50, cycles per pixel.
    pub blurlab_mtf50: Option<f64>,
    /// sfrmat5's.
    pub sfrmat5_mtf50: Option<f64>,
    /// Largest `|blurlab − sfrmat5|` below 0.5 cycles per pixel (both curves interpolated at
    /// 0.01 steps).
    pub largest_gap: f64,
    /// RMS of the same.
    pub rms_gap: f64,
    /// blurlab's own first-order noise deviation, the mean over its points below 0.5 cycles per
    /// pixel.
    pub blurlab_sd: f64,
}

/// blurlab's curve of a PNG read as code values: the decoder's sRGB curve undone, the Rec. 709
/// luminance weights sfrmat5 is given, the whole picture as the region.
fn blurlab_curve(path: &Path) -> Result<(Curve, Option<f64>, f64)> {
    let mut picture = blurlab::io::read_picture(path)?;
    for mut b in picture.bands.bands_mut() {
        b.mapv_inplace(blurlab::io::linear_to_srgb);
    }
    let values = picture.luminance();
    let (h, w) = values.dim();
    let sfr = measure(&values, Roi::whole(w, h), SfrOptions::default())?;
    let below: Vec<f64> = sfr
        .points
        .iter()
        .filter(|p| p.frequency <= 0.5)
        .map(|p| p.noise_sd)
        .collect();
    let sd = below.iter().sum::<f64>() / below.len().max(1) as f64;
    Ok((
        sfr.points.iter().map(|p| (p.frequency, p.sfr)).collect(),
        sfr.mtf50(),
        sd,
    ))
}

/// `curve` at `f` (linear interpolation).
fn at(curve: &Curve, f: f64) -> Option<f64> {
    curve
        .windows(2)
        .find(|w| w[0].0 <= f && f <= w[1].0)
        .map(|w| w[0].1 + (f - w[0].0) / (w[1].0 - w[0].0) * (w[1].1 - w[0].1))
}

/// Where `curve` first falls to 0.5.
fn mtf50(curve: &Curve) -> Option<f64> {
    curve
        .windows(2)
        .find(|w| w[0].1 >= 0.5 && w[1].1 < 0.5)
        .map(|w| w[0].0 + (w[0].1 - 0.5) / (w[0].1 - w[1].1) * (w[1].0 - w[0].0))
}

/// Both tools on each captured edge of sfrmat5's checkout `dir`.
pub fn measure_real(dir: &Path, scratch: &Path) -> Result<Vec<RealRow>> {
    let files: Vec<PathBuf> = FILES.iter().map(|f| dir.join("test_images").join(f)).collect();
    let theirs = sfrmat5_curves(dir, &files, scratch)?;
    let mut rows = vec![];
    for (file, theirs) in files.iter().zip(theirs) {
        let (ours, ours50, blurlab_sd) = blurlab_curve(file)?;
        let theirs = theirs?;
        let gaps: Vec<f64> = (0..=50)
            .filter_map(|i| Some(at(&ours, i as f64 / 100.0)? - at(&theirs, i as f64 / 100.0)?))
            .collect();
        rows.push(RealRow {
            name: file.file_name().map(|n| n.to_string_lossy().into()).unwrap_or_default(),
            blurlab_mtf50: ours50,
            sfrmat5_mtf50: mtf50(&theirs),
            largest_gap: gaps.iter().fold(0.0, |m, g| m.max(g.abs())),
            rms_gap: (gaps.iter().map(|g| g * g).sum::<f64>() / gaps.len().max(1) as f64).sqrt(),
            blurlab_sd,
        });
    }
    Ok(rows)
}

/// The page's section on the captured edges, with its verdict against each part of the issue's
/// bar (curves within 0.01, MTF50 within 2 %).
pub fn section(rows: &[RealRow]) -> String {
    let show = |v: Option<f64>| v.map_or("—".into(), |v| format!("{v:.4}"));
    let mut s = String::from(
        "\n## Captured edges (sfrmat5's `test_images`)\n\nA real camera's slanted edge each way, 8-bit. \
         Both tools read the code values as they are (sfrmat5 applies no OECF; blurlab as with \
         `sfr --linear`), luminance weights 0.213, 0.715, 0.072, a first-order edge fit, the whole \
         picture as the region. There is no closed form, so the two curves are held against each \
         other, at 0.01 steps below 0.5 cycles per pixel.\n\n",
    );
    let ratio = |r: &RealRow| Some(r.blurlab_mtf50? / r.sfrmat5_mtf50?);
    let curves_met = rows.iter().all(|r| r.largest_gap <= 0.01);
    let mtf50_met = rows.iter().all(|r| ratio(r).is_some_and(|q| (q - 1.0).abs() <= 0.02));
    let verdict = |met: bool| if met { "met" } else { "**not met**" };
    s.push_str(&format!(
        "**Verdict:** MTF50 within 2 % of sfrmat5's: {}; the curves within 0.01: {} (largest gap {:.4}). \
         The gap holds both tools' noise: sfrmat5's window spans the region and keeps the noise of every \
         bin in the flare tail, which blurlab models by a polynomial (THEORY §9.5); blurlab's own \
         deviation is the last column.\n\n\
         | edge | blurlab MTF50 | sfrmat5 MTF50 | ratio | largest gap | RMS gap | blurlab's mean noise deviation |\n|---|---|---|---|---|---|---|\n",
        verdict(mtf50_met),
        verdict(curves_met),
        rows.iter().map(|r| r.largest_gap).fold(0.0, f64::max),
    ));
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} |\n",
            r.name,
            show(r.blurlab_mtf50),
            show(r.sfrmat5_mtf50),
            ratio(r).map_or("—".into(), |q| format!("{q:.4}")),
            r.largest_gap,
            r.rms_gap,
            r.blurlab_sd
        ));
    }
    s
}

/// Writes `out/sfr-peers.md` over `seeds` seeds; says what happened. With neither peer on this
/// machine an earlier file is kept (a page of blurlab alone compares nothing).
pub fn regenerate(out: &Path, seeds: u64) -> Result<String> {
    let peers = Peers::from_env();
    if peers.sfrmat5.is_none() && peers.mtf_mapper.is_none() {
        return Ok(
            "not regenerated (neither $SFRMAT5_DIR nor $MTF_MAPPER names a peer here); the file is from an earlier run"
                .into(),
        );
    }
    let scratch = std::env::temp_dir().join(format!("blurlab-sfr-peers-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)
        .map_err(|e| blurlab::Error::Unsupported(format!("{}: {e}", scratch.display())))?;
    let rows = measure_all(&peers, seeds, &scratch);
    let real = match &peers.sfrmat5 {
        Some(dir) if dir.join("test_images").is_dir() => Some(measure_real(dir, &scratch)),
        _ => None,
    };
    let _ = std::fs::remove_dir_all(&scratch);
    let command = format!(
        "SFRMAT5_DIR=… MTF_MAPPER=… cargo run --release -p blurlab-lab --bin sfr-peers -- {} --seeds {seeds}",
        out.display()
    );
    let mut text = page(&rows?, &peers, seeds, &command);
    if let Some(real) = real {
        text.push_str(&section(&real?));
    }
    blurlab::io::write_atomic(&out.join("sfr-peers.md"), text.as_bytes())?;
    Ok("regenerated".into())
}
