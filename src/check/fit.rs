//! Which model a kernel from anywhere is: for each family (uniform motion, acceleration from
//! rest, vibration over whole periods, each under a box shutter; a defocus disc; a Gaussian), the
//! parameters — extent, position of displacement zero and, for the motions, the angle — whose
//! rasterised cell integrals fit the kernel's cells best in least squares, with 95 % intervals
//! from the fit's curvature (Gauss–Newton, Student's t from statrs). The fit is in the cells, not
//! in the spectrum's magnitudes: the cells keep the phase (so a line and its mirror image, or a
//! box and a vibration of the same spread, cannot be confused), a 1-row kernel says as much as it
//! holds, and for white noise in the cells least squares there is maximum likelihood
//! (THEORY §3.3). `blurlab check` uses the fits to say what a kernel is.

pub use super::family::Family;
use super::minimise::{cost, levenberg_marquardt, nelder_mead, normal_equations, Residuals};
use crate::error::{Error, Result};
use crate::numeric::invert;
use crate::psf::{Model, Options};
use ndarray::Array2;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// A fitted parameter: its value and the half-width of its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Best value.
    pub value: f64,
    /// Half-width of the 95 % interval (Student's t on the fit's residual degrees of freedom);
    /// infinite for a parameter the cells do not pin (the row of a 1-row kernel's line, say).
    pub half_width: f64,
}

/// One family's best fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The family.
    pub family: Family,
    /// The fitted model.
    pub model: Model,
    /// Extent (length for uniform and accel, amplitude for harmonic, radius for the disc, σ for
    /// the Gaussian), pixels.
    pub extent: Estimate,
    /// Angle, degrees from +x toward +y (y down); `None` for the disc and the Gaussian.
    pub angle: Option<Estimate>,
    /// Sub-pixel phase of displacement zero `(x, y)` in `[0, 1)` (what `psf --origin` takes).
    pub phase: [Estimate; 2],
    /// RMS of kernel − model over the kernel's cells (both normalised to sum 1).
    pub rms: f64,
    /// Cells fitted.
    pub points: usize,
}

impl Fit {
    /// The fitted model in the spec language, with its raster origin.
    pub fn describe(&self) -> String {
        format!(
            "{} --origin {:.3},{:.3}",
            self.model.describe(),
            self.phase[0].value,
            self.phase[1].value
        )
    }

    /// The raster phase to check the fitted model at.
    pub fn origin(&self) -> [f64; 2] {
        [self.phase[0].value, self.phase[1].value]
    }
}

/// Most cells `fit` takes after the kernel's empty border is trimmed: a 128 × 128 kernel (a
/// 121 × 121 disc took 9 s for all five families on one core).
pub const MAX_FIT_CELLS: usize = 128 * 128;

/// Cells of zeros the residuals carry around the kernel, so model mass that spills past the
/// kernel's edge counts against the fit (the rest of the spill is one lumped residual).
const PAD: usize = 3;

/// The kernel as the fit sees it: normalised, its empty border trimmed.
struct Target {
    cells: Array2<f64>,
    /// Where the trimmed grid's first cell sits in the given kernel.
    offset: [usize; 2],
}

impl Target {
    /// The kernel normalised to sum 1, trimmed to the rows and columns holding a weight above
    /// 10⁻¹² of the largest (a kernel written with a wide margin of zeros fits as fast as its
    /// support).
    fn new(kernel: &Array2<f64>, sum: f64) -> Target {
        let peak = kernel.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let live = |v: &f64| v.abs() > 1e-12 * peak;
        let (h, w) = kernel.dim();
        let rows: Vec<usize> = (0..h).filter(|&j| kernel.row(j).iter().any(live)).collect();
        let cols: Vec<usize> = (0..w).filter(|&i| kernel.column(i).iter().any(live)).collect();
        let (y0, y1) = (rows[0], rows[rows.len() - 1]);
        let (x0, x1) = (cols[0], cols[cols.len() - 1]);
        Target {
            cells: kernel.slice(ndarray::s![y0..=y1, x0..=x1]).mapv(|v| v / sum),
            offset: [x0, y0],
        }
    }

    /// `kernel − g·model` over the padded grid (the gain `g` profiled out by least squares, so a
    /// kernel normalised by its own noisy sum is not fitted as shape), then the model's mass
    /// beyond the pad as one residual; `None` where the model cannot be built.
    fn residuals(&self, family: Family, p: &[f64]) -> Option<Vec<f64>> {
        if !(p[0] >= 0.0 && p[0] < 4096.0 && p[1].is_finite() && p[2].is_finite()) {
            return None;
        }
        // rem_euclid of a tiny negative number rounds up to 1.0, outside the phase's domain.
        let frac = |x: f64| {
            let f = x.rem_euclid(1.0);
            if f >= 1.0 {
                0.0
            } else {
                f
            }
        };
        let opts = Options {
            phase: [frac(p[1]), frac(p[2])],
            max_extent: 4096,
            ..Options::default()
        };
        let psf = crate::psf::build(&family.model(p), &opts).ok()?;
        let (o, m) = (psf.origin(), psf.weights());
        // Model cell (i, j) lies on kernel cell (i + dx, j + dy), shifted by the pad.
        let dx = (p[1] - o[0]).round() as i64 + PAD as i64;
        let dy = (p[2] - o[1]).round() as i64 + PAD as i64;
        let (h, w) = self.cells.dim();
        let (ph, pw) = (h + 2 * PAD, w + 2 * PAD);
        let mut model = vec![0.0; ph * pw];
        let mut spill = 0.0;
        for ((j, i), v) in m.indexed_iter() {
            let (x, y) = (i as i64 + dx, j as i64 + dy);
            if (0..pw as i64).contains(&x) && (0..ph as i64).contains(&y) {
                model[y as usize * pw + x as usize] += v;
            } else {
                spill += v;
            }
        }
        let data = |k: usize| {
            let (y, x) = (k / pw, k % pw);
            if (PAD..PAD + h).contains(&y) && (PAD..PAD + w).contains(&x) {
                self.cells[[y - PAD, x - PAD]]
            } else {
                0.0
            }
        };
        let (num, den) = (0..ph * pw).fold((0.0, spill * spill), |(a, b), k| {
            (a + data(k) * model[k], b + model[k] * model[k])
        });
        let gain = if den > 0.0 { num / den } else { 1.0 };
        let mut r: Vec<f64> = (0..ph * pw).map(|k| data(k) - gain * model[k]).collect();
        r.push(-gain * spill);
        Some(r)
    }
}

/// Fits every family to `kernel` (rows are y, positive sum); best first.
pub fn fit(kernel: &Array2<f64>) -> Result<Vec<Fit>> {
    let mut fits = vec![];
    for family in Family::ALL {
        fits.push(fit_family(kernel, family)?);
    }
    fits.sort_by(|a, b| a.rms.total_cmp(&b.rms));
    Ok(fits)
}

/// The best fit of one family to `kernel`.
pub fn fit_family(kernel: &Array2<f64>, family: Family) -> Result<Fit> {
    let target = prepare(kernel)?;
    let r = |p: &[f64]| target.residuals(family, p);
    let near = search(&r, &target, family);
    let deltas = steps(family, &near, 1e-6);
    let best = family.canonical(snap(
        &r,
        family,
        family.canonical(levenberg_marquardt(&r, near, &deltas)),
    ));
    Ok(estimates(&r, &target, family, best))
}

/// Checks a kernel can be fitted and trims it.
fn prepare(kernel: &Array2<f64>) -> Result<Target> {
    let sum: f64 = kernel.iter().sum();
    if let Some(v) = kernel.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid("psf", v, "finite weights"));
    }
    if sum.is_nan() || sum <= 0.0 {
        return Err(Error::invalid(
            "psf",
            format!("sum {sum:e}"),
            "weights with a positive sum",
        ));
    }
    let target = Target::new(kernel, sum);
    let (h, w) = target.cells.dim();
    // Each evaluation rasterises the model and sweeps the padded grid, and a fit takes a few
    // thousand: past MAX_FIT_CELLS that is minutes.
    if w * h > MAX_FIT_CELLS {
        return Err(Error::invalid(
            "psf",
            format!("{w}×{h} cells holding weights"),
            format!(
                "a kernel whose weights span at most {MAX_FIT_CELLS} cells to fit (or a --model to check it against)"
            ),
        ));
    }
    crate::budget::check("psf", format!("{w}×{h} cells"), ((w + 8) * (h + 8)) as f64 * 8.0 * 16.0)?;
    Ok(target)
}

/// Finite-difference (and Nelder–Mead) steps for each parameter, `scale` of its natural size.
fn steps(family: Family, p: &[f64], scale: f64) -> Vec<f64> {
    let mut s = vec![scale * p[0].max(1.0), scale, scale];
    if family.has_angle() {
        s.push(scale * 10.0);
    }
    s
}

/// Near the best parameters: starts from the kernel's moments (both senses of the principal
/// axis, three extents), the three cheapest polished by Nelder–Mead, the best kept.
fn search(r: &Residuals, target: &Target, family: Family) -> Vec<f64> {
    let (centroid, var, axis) = moments(&target.cells);
    let mut starts = vec![];
    for scale in [0.8, 1.0, 1.25] {
        for reverse in [false, true] {
            if reverse && !family.has_angle() {
                continue;
            }
            let mut p = family.start(centroid, var, axis, reverse);
            p[0] *= scale;
            starts.push((cost(r, &p), p));
        }
    }
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let f = |p: &[f64]| cost(r, p);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for (_, start) in starts.iter().take(3) {
        let mut s = steps(family, start, 0.15);
        s[1] = 0.4;
        s[2] = 0.4;
        let mut p = nelder_mead(&f, start, &s, 400);
        // A second simplex from where the first stopped: Nelder–Mead can stall on the kinks
        // that cell integrals have where a path's end crosses a cell edge.
        p = nelder_mead(&f, &p, &steps(family, &p, 0.02), 300);
        let c = f(&p);
        if best.as_ref().is_none_or(|b| c < b.0) {
            best = Some((c, p));
        }
    }
    best.map(|b| b.1).unwrap_or_else(|| starts[0].1.clone())
}

/// Each parameter rounded as coarsely as the cells allow: to the coarsest of 45°, 15°, 5°, 1°,
/// …, 10⁻⁶ (angle) or of ½, 0.1, …, 10⁻⁶ px (extent, position) that fits at least as well. A
/// kernel written with round parameters is then recovered exactly, and its check against the fit
/// meets a bound of rounding size, where a fit that stopped 10⁻¹⁰ short would fail it; and where
/// the cells cannot tell parameters apart (a 1-row line is the same for any angle and row
/// position that keep it in its row) the plainest reading is given.
fn snap(r: &Residuals, family: Family, mut p: Vec<f64>) -> Vec<f64> {
    const LENGTHS: [f64; 8] = [0.5, 0.1, 0.05, 0.01, 1e-3, 1e-4, 1e-5, 1e-6];
    const ANGLES: [f64; 11] = [45.0, 15.0, 5.0, 1.0, 0.5, 0.1, 0.01, 1e-3, 1e-4, 1e-5, 1e-6];
    let mut c = cost(r, &p);
    // Rounding's share of the cost: a residual of ~3·10⁻¹⁶ a cell.
    let floor = r(&p).map_or(0.0, |v| v.len() as f64 * 1e-31);
    let order: Vec<usize> = if p.len() > 3 { vec![3, 1, 2, 0] } else { vec![1, 2, 0] };
    let mut fixed = vec![];
    for k in order {
        fixed.push(k);
        let grid: &[f64] = if k == 3 { &ANGLES } else { &LENGTHS };
        for step in grid {
            let mut q = p.clone();
            q[k] = round_to(q[k], *step);
            // The others follow the rounded one (a 1-row line's length follows its angle).
            let q = polish(r, family, q, &fixed);
            let cq = cost(r, &q);
            if cq <= c * (1.0 + 1e-9) + floor {
                (p, c) = (q, cq.min(c));
                break;
            }
        }
    }
    p
}

/// `x` rounded to a multiple of `step` (a power of ten, or 5, 15, 45), printed and read back so it
/// is the shortest decimal of that many places (−30.1194, not −30.119400000000013), never −0.
fn round_to(x: f64, step: f64) -> f64 {
    let places = (-step.log10()).ceil().max(0.0) as usize;
    let v = (x / step).round() * step;
    format!("{v:.places$}").parse::<f64>().unwrap_or(v) + 0.0
}

/// Levenberg–Marquardt over the parameters not in `fixed`, from `p`.
fn polish(r: &Residuals, family: Family, p: Vec<f64>, fixed: &[usize]) -> Vec<f64> {
    let free: Vec<usize> = (0..p.len()).filter(|k| !fixed.contains(k)).collect();
    if free.is_empty() {
        return p;
    }
    let embed = |x: &[f64]| {
        let mut q = p.clone();
        for (i, &k) in free.iter().enumerate() {
            q[k] = x[i];
        }
        q
    };
    let sub = |x: &[f64]| r(&embed(x));
    let all = steps(family, &p, 1e-6);
    let deltas: Vec<f64> = free.iter().map(|&k| all[k]).collect();
    let x = levenberg_marquardt(&sub, free.iter().map(|&k| p[k]).collect(), &deltas);
    embed(&x)
}

/// The fit at `p` with its intervals: `s² (JᵀJ)⁻¹` on the parameters the cells pin, Student's t
/// on the kernel's cells less the parameters and the gain.
fn estimates(r: &Residuals, target: &Target, family: Family, p: Vec<f64>) -> Fit {
    let res = r(&p).unwrap_or_default();
    let cells = target.cells.len();
    let rss: f64 = res.iter().map(|x| x * x).sum();
    let dof = cells.saturating_sub(p.len() + 1);
    let t = StudentsT::new(0.0, 1.0, dof.max(1) as f64).map_or(f64::NAN, |d| d.inverse_cdf(0.975));
    let s2 = rss / dof.max(1) as f64;
    let n = p.len();
    let mut half = vec![f64::INFINITY; n];
    if let (Some((jtj, _)), true) = (normal_equations(r, &p, &steps(family, &p, 1e-6)), dof > 0) {
        // A parameter whose column is (numerically) zero is one the cells cannot see: it is left
        // unresolved, and the rest are inverted without it.
        // If what is left is still singular, the least-seen parameter goes next.
        let top = (0..n).map(|k| jtj[k][k]).fold(0.0f64, f64::max);
        let mut seen: Vec<usize> = (0..n).filter(|&k| jtj[k][k] > 1e-12 * top && top > 0.0).collect();
        while !seen.is_empty() {
            let sub: Vec<Vec<f64>> = seen
                .iter()
                .map(|&a| seen.iter().map(|&b| jtj[a][b]).collect())
                .collect();
            if let Some(inv) = invert(&sub) {
                for (i, &k) in seen.iter().enumerate() {
                    if inv[i][i] >= 0.0 {
                        half[k] = t * (s2 * inv[i][i]).sqrt();
                    }
                }
                break;
            }
            let least = (0..seen.len()).min_by(|&a, &b| jtj[seen[a]][seen[a]].total_cmp(&jtj[seen[b]][seen[b]]));
            seen.remove(least.unwrap_or(0));
        }
    }
    let est = |k: usize, value: f64| Estimate {
        value,
        half_width: half[k],
    };
    // Back to the given kernel's grid, then to the raster's phase.
    let zero = [p[1] + target.offset[0] as f64, p[2] + target.offset[1] as f64];
    let frac = |x: f64| x.rem_euclid(1.0).min(1.0 - f64::EPSILON / 2.0);
    Fit {
        family,
        model: family.model(&p),
        extent: est(0, p[0]),
        angle: family.has_angle().then(|| est(3, p[3])),
        phase: [est(1, frac(zero[0])), est(2, frac(zero[1]))],
        rms: (rss / cells.max(1) as f64).sqrt(),
        points: cells,
    }
}

/// The weights' centroid (grid units), their variance along and across the principal axis
/// (pixels², less the pixel's own 1/12) and that axis's angle (degrees).
fn moments(kernel: &Array2<f64>) -> ([f64; 2], [f64; 2], f64) {
    // Negative weights (noise) would make the moments meaningless: they count as zero here.
    let total: f64 = kernel.iter().map(|v| v.max(0.0)).sum::<f64>().max(f64::MIN_POSITIVE);
    let (mut mx, mut my) = (0.0, 0.0);
    for ((y, x), v) in kernel.indexed_iter() {
        mx += (x as f64 + 0.5) * v.max(0.0) / total;
        my += (y as f64 + 0.5) * v.max(0.0) / total;
    }
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for ((y, x), v) in kernel.indexed_iter() {
        let (dx, dy, w) = (x as f64 + 0.5 - mx, y as f64 + 0.5 - my, v.max(0.0) / total);
        sxx += dx * dx * w;
        syy += dy * dy * w;
        sxy += dx * dy * w;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let root = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    let (major, minor) = (0.5 * (sxx + syy) + root, 0.5 * (sxx + syy) - root);
    let less = |v: f64| (v - 1.0 / 12.0).max(0.0);
    ([mx, my], [less(major), less(minor)], angle.to_degrees())
}
