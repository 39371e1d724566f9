//! `blurlab sfr --star`: the MTF against direction from a Siemens star, a table of each
//! segment's MTF50, MTF at a quarter cycle and at Nyquist, and the curves as CSV.

use blurlab::error::{Error, Result};
use blurlab::io;
use blurlab::sfr::{measure_star, StarMtf, StarOptions};
use ndarray::Array2;
use std::path::Path;
use std::process::ExitCode;

/// What `sfr --star` takes besides the picture.
pub struct StarArgs<'a> {
    /// `CX,CY,R`.
    pub spec: &'a str,
    /// Cycles a turn, if given.
    pub cycles: Option<usize>,
    /// Angular segments.
    pub segments: usize,
    /// Where the curves go as CSV, if anywhere.
    pub csv: Option<&'a Path>,
}

/// Measures the star `a.spec` in `image` and reports it.
pub fn star(image: &Array2<f64>, a: StarArgs) -> Result<ExitCode> {
    let spec = a.spec;
    let parts: Vec<Option<f64>> = spec.split(',').map(|p| p.trim().parse().ok()).collect();
    let [Some(cx), Some(cy), Some(radius)] = parts.as_slice() else {
        return Err(Error::invalid("star", spec, "three numbers CX,CY,R (pixels)"));
    };
    let measured = measure_star(
        image,
        StarOptions {
            centre: (*cx, *cy),
            radius: *radius,
            cycles: a.cycles,
            segments: a.segments,
        },
    )?;
    if let Some(path) = a.csv {
        io::write_set(&[(path.to_path_buf(), csv(&measured).into_bytes())])?;
    }
    table(&measured);
    Ok(ExitCode::SUCCESS)
}

/// The table on stdout.
fn table(m: &StarMtf) {
    let show = |v: Option<f64>| v.map_or("not reached".to_string(), |v| format!("{v:.4}"));
    blurlab::outln!(
        "Siemens star: centre ({:.2}, {:.2}), {} cycles a turn; normalised at {:.4} cycles/pixel (its outer rings, taken as 1)",
        m.centre.0,
        m.centre.1,
        m.cycles,
        m.reference_frequency
    );
    blurlab::outln!("segment   direction   rings   MTF50 (c/px)   MTF at 0.25   MTF at Nyquist");
    for s in &m.segments {
        blurlab::outln!(
            "{:>6.1}°   {:>8.1}°   {:>5}   {:>12}   {:>11}   {:>14}",
            s.angle_deg,
            s.direction_deg,
            s.points.len(),
            show(s.crossing(0.5)),
            show(s.at(0.25)),
            show(s.at(0.5))
        );
    }
    blurlab::outln!(
        "(segment: its middle, counter-clockwise from +x; direction: the frequencies', along the circles' tangent)"
    );
}

/// One row per ring and segment.
fn csv(m: &StarMtf) -> String {
    let mut s = String::from("segment_deg,direction_deg,frequency,mtf,samples\n");
    for seg in &m.segments {
        for p in &seg.points {
            s.push_str(&format!(
                "{},{},{:e},{:e},{}\n",
                seg.angle_deg, seg.direction_deg, p.frequency, p.mtf, p.samples
            ));
        }
    }
    s
}
