//! The slanted-edge SFR (ISO 12233 e-SFR) measured from a picture: each row's edge location, a
//! line (or quadratic) through them, every pixel projected onto the distance from the edge,
//! 4× oversampled bins (the ESF), its central difference (the LSF), cut to its support (the
//! ESF's plateaus past it, chosen from the measured noise: THEORY §9.5) and a DFT;
//! then the two corrections that are exact for the sampling (the bin's box and the difference's
//! sinc), and the frequency axis turned to the edge normal. Alongside the curve it reports what
//! the estimate's own error is made of, computed from the data: the window's effect, the
//! interpolation's largest gap, and the noise. THEORY §9 derives each.

mod bins;
mod edge;
mod find;
mod plateau;
mod risk;
mod roi;
mod star;
mod support;
mod warnings;

pub use bins::OVERSAMPLING;
use bins::{bin, Bins};

pub(crate) use edge::row_locations;
pub use edge::{fit, EdgeFit};
pub use find::{find_edges, measurement_regions, FoundEdge, MIN_RUN, SLANTS};
pub use roi::{Roi, MIN_ROI};
pub use star::{measure_star, StarMtf, StarOptions, StarPoint, StarSegment, MAX_CYCLES, MIN_RADIUS, MIN_SAMPLES};
pub use warnings::warnings;

use crate::error::{Error, Result};
use ndarray::{s, Array2, ArrayView2};
use num_complex::Complex64;
use statrs::distribution::{ContinuousCDF, Normal};

/// Smallest transfer of the bin and difference the curve is divided by (ISO 12233 caps the
/// correction at 10).
pub const MIN_CORRECTION: f64 = 0.1;

/// How to measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SfrOptions {
    /// Degree of the edge fit: 1 (a straight edge) or 2 (a curved one).
    pub degree: usize,
}

impl Default for SfrOptions {
    fn default() -> Self {
        SfrOptions { degree: 1 }
    }
}

/// One frequency of a measured SFR.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SfrPoint {
    /// Frequency along the edge normal, cycles per pixel.
    pub frequency: f64,
    /// The SFR (1 at 0).
    pub sfr: f64,
    /// Standard deviation of `sfr` from the picture's noise (0 for a noiseless one):
    /// [`Sfr::noise`] × `noise_gain`.
    pub noise_sd: f64,
    /// Standard deviation of `sfr` per unit of independent per-pixel noise (to first order): what
    /// a known noise level (a sampled render's) propagates to, without estimating it from the
    /// picture. It is also `‖b‖₂` of the SFR's first-order coefficients over the pixels, so a
    /// deterministic error of at most `ε` per pixel moves the SFR by at most `ε·√pixels·gain`
    /// (Cauchy–Schwarz).
    pub noise_gain: f64,
    /// How far the support's cut (THEORY §9.5) moved `sfr` from the value with the pilot's
    /// wider support: it holds the cut's bias (and some noise), so [`Sfr::noise_interval`] adds
    /// it. 0 where the two supports agree (a clean edge).
    pub cut_shift: f64,
    /// Standard deviation of `sfr` from a given per-pixel variance map (first order; see
    /// [`measure_with_variance`]); `None` when none was given.
    pub given_sd: Option<f64>,
}

/// A measured SFR and what its error is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct Sfr {
    /// The curve, from 0 to about 1.8 cycles per pixel along x (where the corrections reach
    /// [`MIN_CORRECTION`]), turned to the normal.
    pub points: Vec<SfrPoint>,
    /// Angle of the edge from the vertical (or, for a horizontal edge, from the horizontal),
    /// degrees.
    pub angle_deg: f64,
    /// Whether the edge was horizontal (the ROI was measured transposed).
    pub horizontal: bool,
    /// The fitted edge (in the ROI's frame, transposed for a horizontal edge).
    pub edge: EdgeFit,
    /// Rows used (a whole number of phase cycles of the slope).
    pub rows: usize,
    /// Bound on the support's effect, relative: `Σ|ℓ′ₖ − ℓₖ| / |Σ ℓ′ₖ|`, ℓ′ the LSF with the
    /// plateaus past the support (THEORY §9.3, §9.5).
    pub window_bound: f64,
    /// Largest gap between the interpolation's points, pixels: a bin's value departs from the
    /// ESF's box average by at most `max_gap²/8 · sup|E''|` over the bin (THEORY §9).
    pub max_gap: f64,
    /// The noise's standard deviation per pixel, estimated from the spread about a line through
    /// each cell's samples (THEORY §9.4).
    pub noise: f64,
    /// The ESF as binned: `[distance from the edge along its normal (px), mean value]`, one per
    /// bin of `1/OVERSAMPLING` px along the row.
    pub esf: Vec<[f64; 2]>,
    /// The LSF the SFR is the transform of: `[distance along the normal (px), weight]` (the
    /// central difference of the ESF with its plateaus past the support, so zero there).
    pub lsf: Vec<[f64; 2]>,
}

impl Sfr {
    /// The lowest frequency at which the SFR falls to `level` (linear interpolation), if it
    /// does within the curve.
    pub fn crossing(&self, level: f64) -> Option<f64> {
        first_below(&self.points, level)
    }

    /// MTF50: where the SFR falls to 0.5.
    pub fn mtf50(&self) -> Option<f64> {
        self.crossing(0.5)
    }

    /// MTF10: where the SFR falls to 0.1.
    pub fn mtf10(&self) -> Option<f64> {
        self.crossing(0.1)
    }

    /// MTF50P: where the SFR falls to half its peak (the same as MTF50 unless the picture was
    /// sharpened, when the SFR rises above 1 before it falls).
    pub fn mtf50p(&self) -> Option<f64> {
        let peak = self.points.iter().map(|p| p.sfr).fold(f64::MIN, f64::max);
        let from = self.points.iter().position(|p| p.sfr == peak)?;
        first_below(&self.points[from..], 0.5 * peak)
    }

    /// The SFR at frequency `f` along the normal (linear interpolation), if the curve reaches it.
    pub fn at(&self, f: f64) -> Option<f64> {
        self.points.windows(2).find_map(|w| {
            let (a, b) = (w[0], w[1]);
            (a.frequency <= f && f <= b.frequency)
                .then(|| a.sfr + (f - a.frequency) / (b.frequency - a.frequency) * (b.sfr - a.sfr))
        })
    }

    /// Half-width of the two-sided `level` interval of the noise and the support's cut at each
    /// point: the normal quantile (statrs) of `noise_sd`, plus `cut_shift` (conservative: the
    /// shift holds some noise as well as the cut's bias; THEORY §9.4 gives the coverage measured).
    pub fn noise_interval(&self, level: f64) -> Vec<f64> {
        let z = Normal::new(0.0, 1.0)
            .map(|n| n.inverse_cdf(0.5 + level / 2.0))
            .unwrap_or(f64::NAN);
        self.points.iter().map(|p| z * p.noise_sd + p.cut_shift).collect()
    }
}

/// The lowest frequency of `points` at which the SFR falls to `level` (linear interpolation).
fn first_below(points: &[SfrPoint], level: f64) -> Option<f64> {
    points.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        (a.sfr >= level && b.sfr < level)
            .then(|| a.frequency + (a.sfr - level) / (a.sfr - b.sfr) * (b.frequency - a.frequency))
    })
}

/// Measures the SFR of the edge in `roi` of `image` (linear light, one channel).
pub fn measure(image: &Array2<f64>, roi: Roi, options: SfrOptions) -> Result<Sfr> {
    measure_with_variance(image, None, roi, options)
}

/// [`measure`], with each pixel's noise variance known (a sampled render's, in closed form):
/// each point's `given_sd` is then the SFR's standard deviation propagated from that map to
/// first order, `√(Σ_k b_k² Var(v_k))` over the cell means `v_k` (THEORY §9).
pub fn measure_with_variance(
    image: &Array2<f64>,
    variance: Option<&Array2<f64>>,
    roi: Roi,
    options: SfrOptions,
) -> Result<Sfr> {
    let view = crop(image, roi)?;
    let variance = match variance {
        Some(v) if v.dim() != image.dim() => {
            return Err(Error::invalid(
                "variance",
                format!("{:?}", v.dim()),
                format!("a map of the picture's size {:?}", image.dim()),
            ))
        }
        Some(v) => Some(crop(v, roi)?),
        None => None,
    };
    if !(1..=2).contains(&options.degree) {
        return Err(Error::invalid("fit", options.degree, "1 (a line) or 2 (a quadratic)"));
    }
    // A vertical edge varies along x; a horizontal one along y: measure that one transposed.
    let horizontal = mean_abs_gradient(view, 0) > mean_abs_gradient(view, 1);
    let orient = |v: ArrayView2<f64>| -> Array2<f64> {
        if horizontal {
            v.t().to_owned()
        } else {
            v.to_owned()
        }
    };
    let region = orient(view);
    stands_out(region.view())?;
    let region_variance = variance.map(orient);
    let located = row_locations(region.view())?;
    let edge = fit(&located, options.degree)?;
    let mid = region.nrows() as f64 / 2.0;
    let slope = edge.slope(mid);
    let rows = whole_phase_rows(region.nrows(), slope)?;
    let top = (region.nrows() - rows) / 2;
    let bins = bin(
        region.slice(s![top..top + rows, ..]),
        region_variance.as_ref().map(|v| v.slice(s![top..top + rows, ..])),
        &edge,
        top,
    )?;
    let angle_deg = slope.atan().to_degrees();
    Ok(spectrum_of(&bins, edge, rows, angle_deg, horizontal))
}

/// The least step between a region's two sides, in noise deviations per pixel, that counts as
/// an edge: a region of pure noise still yields a best-fitting line, and had been reported with
/// an angle and MTF figures. A step of 3σ is far below any edge an SFR can be read from (the
/// noisy edges of the peer report are 50σ and more) and far above what noise alone gives (the
/// two halves of a noise region differ by about `σ·2/√pixels`).
pub const MIN_STEP_IN_NOISE: f64 = 3.0;

/// Refuses a region whose two sides (its first and last quarter of columns, the edge running
/// down the rows) differ by less than [`MIN_STEP_IN_NOISE`] noise deviations, before any edge is
/// fitted (a fit to noise lands at any angle, so the refusal would otherwise name the angle).
/// The noise is read from neighbours along the edge, `σ = 1.4826 · median|Δ| / √2`: robust to
/// the few differences the edge itself makes, and 0 for a noiseless picture (never refused).
fn stands_out(region: ArrayView2<f64>) -> Result<()> {
    let (h, w) = region.dim();
    let mut steps: Vec<f64> = (1..h)
        .flat_map(|j| (0..w).map(move |i| (j, i)))
        .map(|(j, i)| (region[[j, i]] - region[[j - 1, i]]).abs())
        .collect();
    if steps.is_empty() {
        return Ok(());
    }
    let mid = steps.len() / 2;
    let median = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
    let noise = 1.4826 * median / std::f64::consts::SQRT_2;
    let quarter = (w / 4).max(1);
    let side = |cols: std::ops::Range<usize>| region.slice(s![.., cols]).mean().unwrap_or(0.0);
    let step = (side(w - quarter..w) - side(0..quarter)).abs();
    if noise > 0.0 && step < MIN_STEP_IN_NOISE * noise {
        return Err(Error::invalid(
            "edge",
            format!("a step of {step:.3e} between the sides, noise σ {noise:.3e} per pixel"),
            format!(
                "an edge whose step stands out of the noise (at least {MIN_STEP_IN_NOISE} σ): this region looks like noise, or holds no edge"
            ),
        ));
    }
    Ok(())
}

/// The ROI as a view, checked.
fn crop(image: &Array2<f64>, roi: Roi) -> Result<ArrayView2<'_, f64>> {
    let (h, w) = image.dim();
    if roi.w < MIN_ROI || roi.h < MIN_ROI || roi.x.saturating_add(roi.w) > w || roi.y.saturating_add(roi.h) > h {
        return Err(Error::invalid(
            "roi",
            format!("{},{},{},{}", roi.x, roi.y, roi.w, roi.h),
            format!("a region of at least {MIN_ROI}×{MIN_ROI} pixels inside the {w}×{h} picture"),
        ));
    }
    if let Some(v) = image.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid("image", v, "finite pixel values"));
    }
    Ok(image.slice(s![roi.y..roi.y + roi.h, roi.x..roi.x + roi.w]))
}

/// Mean absolute central difference along `axis` (0: down the rows, 1: along them).
fn mean_abs_gradient(v: ArrayView2<f64>, axis: usize) -> f64 {
    let (h, w) = v.dim();
    let (mut sum, mut n) = (0.0, 0usize);
    for j in 0..h {
        for i in 0..w {
            let (a, b) = if axis == 1 {
                (i.checked_sub(1).map(|p| v[[j, p]]), (i + 1 < w).then(|| v[[j, i + 1]]))
            } else {
                (j.checked_sub(1).map(|p| v[[p, i]]), (j + 1 < h).then(|| v[[j + 1, i]]))
            };
            if let (Some(a), Some(b)) = (a, b) {
                sum += (b - a).abs();
                n += 1;
            }
        }
    }
    sum / n.max(1) as f64
}

/// The most rows, at most `available`, that hold a whole number of phase cycles of `slope`
/// (pixels of x per row), so the samples' phases fill the bins evenly (ISO 12233).
fn whole_phase_rows(available: usize, slope: f64) -> Result<usize> {
    let travel = slope.abs() * available as f64;
    if travel.is_nan() || travel < 1.0 {
        return Err(Error::invalid(
            "roi",
            format!(
                "an edge {:.3}° from the axis over {available} rows",
                slope.atan().to_degrees()
            ),
            "a slanted edge that moves at least 1 pixel across the ROI's rows (about 2° or more, or a taller ROI)",
        ));
    }
    if slope.abs() > 1.0 {
        return Err(Error::invalid(
            "roi",
            format!("an edge {:.1}° from the axis", slope.atan().to_degrees()),
            "an edge within 45° of the vertical or the horizontal",
        ));
    }
    let cycles = travel.floor();
    Ok(((cycles / slope.abs()).floor() as usize).clamp(1, available))
}

/// The LSF, its support, the DFT and corrections of `bins`, with the error terms.
fn spectrum_of(bins: &Bins, edge: EdgeFit, rows: usize, angle_deg: f64, horizontal: bool) -> Sfr {
    let delta = 1.0 / OVERSAMPLING as f64;
    let n = bins.mean.len();
    let cos = angle_deg.to_radians().cos();
    // The fitted edge is at distance 0, bin (0 − first)/Δ.
    let centre = ((-bins.first / delta).round().max(0.0) as usize).min(n - 1);
    let x = |k: usize| bins.first + (k as f64 + 1.5) * delta;
    let (support, pilot) = support::choose(bins, centre, bins.noise, 0.5 * cos, x);
    let e = support.flatten(&bins.mean);
    // Central difference ℓₖ = (E_{k+1} − E_{k−1})/2 at bin centres k = 1 … n − 2; polarity so
    // the ESF rises.
    let sign = if e[n - 1] >= e[0] { 1.0 } else { -1.0 };
    let difference = |e: &[f64]| -> Vec<f64> { (1..n - 1).map(|k| sign * (e[k + 1] - e[k - 1]) / 2.0).collect() };
    let lsf = difference(&e);
    let pilot_lsf = difference(&pilot.flatten(&bins.mean));
    let transform = |lsf: &[f64], f: f64| -> Complex64 {
        lsf.iter()
            .enumerate()
            .map(|(k, l)| Complex64::from_polar(*l, -2.0 * std::f64::consts::PI * f * x(k)))
            .sum()
    };
    let dft = |f: f64| transform(&lsf, f);
    let pilot_dc0 = transform(&pilot_lsf, 0.0);
    let dc0 = dft(0.0);
    let dc = dc0.norm();
    // What the plateaus changed: the DFT moves by at most Σ|ℓ′ − ℓ| at every frequency.
    let window_bound = difference(&bins.mean)
        .iter()
        .zip(&lsf)
        .map(|(raw, kept)| (raw - kept).abs())
        .sum::<f64>()
        / dc;
    let noise = bins.noise;
    // Up to where the corrections divide by at most 10 (as ISO 12233 caps them): at 2 cycles
    // per pixel the difference's transfer is 0 and nothing is measured there.
    let points = (0..=lsf.len() / 2)
        .map(|m| m as f64 / (lsf.len() as f64 * delta))
        .map(|f| {
            (
                f,
                crate::numeric::sinc(2.0 * f * delta) * crate::numeric::sinc(f * delta),
            )
        })
        .take_while(|(_, correction)| *correction >= MIN_CORRECTION)
        .map(|(f, correction)| {
            let value = dft(f);
            let gain = noise_gain(bins, &support, sign, (f, value), (dc0, dc), x);
            // What the cut moved the SFR from the pilot's: its bias, and some noise.
            let shift = transform(&pilot_lsf, f).norm() / pilot_dc0.norm() - value.norm() / dc;
            SfrPoint {
                cut_shift: shift.abs() / correction.abs(),
                frequency: f / cos,
                sfr: value.norm() / dc / correction,
                noise_sd: noise * gain.along / correction.abs(),
                noise_gain: gain.along / correction.abs(),
                given_sd: gain.given.map(|g| g / correction.abs()),
            }
        })
        .collect();
    let esf = bins
        .mean
        .iter()
        .enumerate()
        .map(|(k, v)| [(bins.first + (k as f64 + 0.5) * delta) * cos, *v])
        .collect();
    let lsf = lsf.iter().enumerate().map(|(k, l)| [x(k) * cos, *l]).collect();
    Sfr {
        points,
        angle_deg,
        horizontal,
        edge,
        rows,
        window_bound,
        max_gap: bins.max_gap,
        noise,
        esf,
        lsf,
    }
}

/// The standard deviation of `|F(f)|/|F(0)|` per unit of pixel noise, to first order: the SFR
/// is a function of the cell means `v_k` (independent, variance `σ²/n_k`), through the bins
/// (`Eⱼ = Σ a_jk v_k`), the differences (`ℓ`) and the DFT. `δ|F| = Re(ū·δF)` with `u` the
/// unit phasor of `F`; with `δF = Σⱼ cⱼ(f) δEⱼ`, the ratio moves by
/// `Σⱼ [Re(ū cⱼ(f))/|F(0)| − |F(f)| Re(ū₀ cⱼ(0))/|F(0)|²] δEⱼ`; mapped onto the cells, its
/// variance is `Σ_k b_k²/n_k`; with a given variance map, `Σ_k b_k² Var(v_k)` (the second value).
fn noise_gain(
    bins: &Bins,
    support: &support::Support,
    sign: f64,
    (f, value): (f64, Complex64),
    (dc0, dc): (Complex64, f64),
    x: impl Fn(usize) -> f64,
) -> Gain {
    let n = bins.mean.len();
    // cⱼ(g): Eⱼ enters ℓ_{j−2} as +½ and ℓ_j as −½ (ℓₖ = (E_{k+2} − Eₖ)/2 in bin indices).
    let coefficient = |j: usize, g: f64| {
        let phase = |k: usize| Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * g * x(k));
        let mut c = Complex64::new(0.0, 0.0);
        if j >= 2 && j - 2 < n - 2 {
            c += phase(j - 2) * 0.5;
        }
        if j < n - 2 {
            c -= phase(j) * 0.5;
        }
        c * sign
    };
    let u = if value.norm() > 0.0 {
        value.conj() / value.norm()
    } else {
        Complex64::new(0.0, 0.0)
    };
    let u0 = dc0.conj() / dc;
    let along = cell_coefficients(bins, support, |j| {
        (u * coefficient(j, f)).re / dc - value.norm() * (u0 * coefficient(j, 0.0)).re / (dc * dc)
    });
    let given = bins
        .cell_variance
        .as_ref()
        .map(|v| along.iter().zip(v).map(|(b, v)| b * b * v).sum::<f64>().sqrt());
    Gain {
        along: along
            .iter()
            .zip(&bins.counts)
            .map(|(b, n)| b * b / *n as f64)
            .sum::<f64>()
            .sqrt(),
        given,
    }
}

/// The first-order noise of one point of the SFR, per unit of pixel noise.
struct Gain {
    /// Of the modulus (along the DFT's phasor).
    along: f64,
    /// Of the modulus, from a given variance map.
    given: Option<f64>,
}

/// The coefficients over the cell means of a linear functional with coefficient `a(j)` on bin
/// `j`: a plateau's bins hold its polynomial's values `Σ c_k φ_k(j)`, so their coefficients'
/// moments `Σ_j a(j) φ_k(j)` go to the cells through each `c_k`'s own weights.
fn cell_coefficients(bins: &Bins, support: &support::Support, a: impl Fn(usize) -> f64) -> Vec<f64> {
    let mut per_cell = vec![0.0; bins.counts.len()];
    // Per side, `Σ_j a(j) φ(j)` over the plateau's bins, `φ` its polynomial's basis.
    let mut moments: [Vec<f64>; 2] = [vec![], vec![]];
    for j in 0..bins.mean.len() {
        let a = a(j);
        match support.plateau_of(j) {
            Some(side) => {
                if let Some(p) = &support.plateaus[side] {
                    let m = &mut moments[side];
                    m.resize(p.degree() + 1, 0.0);
                    for (m, t) in m.iter_mut().zip(p.basis(j)) {
                        *m += a * t;
                    }
                }
            }
            None => {
                for &(k, w) in &bins.weights[j] {
                    per_cell[k] += a * w;
                }
            }
        }
    }
    for (side, p) in support.plateaus.iter().enumerate() {
        let Some(p) = p else { continue };
        for (moment, weights) in moments[side].iter().zip(p.weights()) {
            for &(k, w) in weights {
                per_cell[k] += moment * w;
            }
        }
    }
    per_cell
}
