//! An MTF section of a model: the continuous `|H|`, the analytic pixel-grid `|P|` with its
//! bound, and the rasterised PSF's own `|P|`, side by side along one direction (what `blurlab
//! mtf` draws and writes as CSV).

use crate::error::Result;
use crate::psf::{self, Model, Options, Psf};
use crate::transfer::{grid::GridTransfer, Transfer};

/// Most cell visits an MTF section may make (each of its frequencies is an exact DTFT over every
/// cell): measured at 1.8 ns a visit on a 2-core EPYC, counting the closed-form grid's own section
/// beside the PSF's, so 14 s at the cap (`mtf still disc:radius=112 --points 75000`, 13.8 s).
pub const MAX_SECTION_WORK: f64 = 4e9;

/// One frequency of an MTF section. The analytic values are `None` where the model has no
/// closed form (or its alias sum cannot be evaluated there), never a NaN standing in for one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MtfRow {
    /// Frequency, cycles per pixel, x.
    pub u: f64,
    /// Frequency, cycles per pixel, y.
    pub v: f64,
    /// Continuous `|H|`.
    pub analytic: Option<f64>,
    /// Analytic pixel-grid `|P|`.
    pub grid: Option<f64>,
    /// `|P|` of the rasterised PSF (exact DTFT).
    pub numeric: f64,
    /// Bound on `|numeric − grid|`.
    pub bound: Option<f64>,
}

impl MtfRow {
    /// The frequency's distance from zero, cycles per pixel.
    pub fn rho(&self) -> f64 {
        self.u.hypot(self.v)
    }
}

/// Samples a model's MTF along `angle_deg` from 0 to the edge of the baseband square: analytic
/// continuous `|H|`, analytic pixel-grid `|P|` (each where a closed form exists), and
/// the numeric `|P|` (exact DTFT of the rasterised PSF, equal to the zero-padded FFT on its grid).
pub fn mtf_section(model: &Model, opts: &Options, angle_deg: f64, n: usize) -> Result<(Psf, Vec<MtfRow>)> {
    let psf = psf::build(model, opts)?;
    // Each frequency's exact DTFT visits every cell: refuse a section that would take minutes.
    let work = psf.weights().len() as f64 * n as f64;
    if work > MAX_SECTION_WORK {
        return Err(crate::Error::invalid(
            "points",
            n,
            format!(
                "a section within {MAX_SECTION_WORK:.0e} cell visits: {} cells × {n} frequencies is {work:.2e} (fewer points or a coarser grid)",
                psf.weights().len()
            ),
        ));
    }
    // The pixel-grid transfer rasterises the PSF again and may hold exact weights of its own:
    // with this PSF, up to 32 bytes a cell (measured peak: 24).
    crate::budget::check(
        "supersample",
        format!("{} ({} PSF cells)", opts.supersample, psf.weights().len()),
        psf.weights().len() as f64 * 32.0,
    )?;
    let transfer = Transfer::for_model(model);
    let grid = GridTransfer::for_model(model, opts)?;
    let (c, s) = (
        crate::numeric::cospi(angle_deg / 180.0),
        crate::numeric::sinpi(angle_deg / 180.0),
    );
    let rho_max = 0.5 / c.abs().max(s.abs()) / psf.pitch();
    let rows = super::section(&psf, angle_deg, rho_max, n)
        .into_iter()
        .map(|(rho, p)| {
            let (u, v) = (rho * c, rho * s);
            let analytic = transfer.as_ref().map(|t| t.eval(u, v).norm()).filter(|h| h.is_finite());
            let (grid, bound) = grid
                .as_ref()
                .map(|g| g.eval(u, v))
                .filter(|(q, b)| q.norm().is_finite() && b.is_finite())
                .map(|(q, b)| (q.norm(), b + psf.error_bound()))
                .unzip();
            MtfRow {
                u,
                v,
                analytic,
                grid,
                numeric: p.norm(),
                bound,
            }
        })
        .collect();
    Ok((psf, rows))
}
