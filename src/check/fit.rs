//! Which model a kernel from anywhere is: for each motion family (uniform motion, acceleration
//! from rest, vibration over whole periods, each under a box shutter), the parameters — extent,
//! angle and the sub-pixel phase of displacement zero — whose pixel-grid transfer function fits
//! the kernel's best (least squares over the magnitudes of its zero-padded FFT), with 95 %
//! intervals from the fit's curvature (Gauss–Newton, Student's t from statrs). A family's
//! residual says how well a kernel has that family's density along its path; `blurlab check`
//! uses it to say what a kernel is when it is not the model it was held against (THEORY §3.3).
//!
//! The minimisers (Nelder–Mead, then Levenberg–Marquardt) and the 4 × 4 inverse are written here: no maintained pure-Rust
//! crate on the design card does either without bringing a linear-algebra stack.

use crate::error::{Error, Result};
use crate::psf::{Model, Options, PathSpec};
use crate::spectrum::Spectrum;
use crate::transfer::grid::GridTransfer;
use ndarray::Array2;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// A motion family the fit tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Constant speed along a line.
    Uniform,
    /// Acceleration from rest along a line.
    Accel,
    /// Vibration along a line over whole periods.
    Harmonic,
}

impl Family {
    /// Every family, in the order tried.
    pub const ALL: [Family; 3] = [Family::Uniform, Family::Accel, Family::Harmonic];

    /// The family's spec kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Family::Uniform => "uniform",
            Family::Accel => "accel",
            Family::Harmonic => "harmonic",
        }
    }

    /// What its density along the path is, in words (for verdicts).
    pub fn density(&self) -> &'static str {
        match self {
            Family::Uniform => "constant speed (an even density along the path)",
            Family::Accel => "a path that accelerates from rest (density falling as 1/√distance)",
            Family::Harmonic => "a vibration (density peaked at the turning points)",
        }
    }

    /// The family of a model's motion, if it is one of these.
    pub fn of(model: &Model) -> Option<Family> {
        match model.motion {
            Some(PathSpec::Uniform { .. }) => Some(Family::Uniform),
            Some(PathSpec::Accel { .. }) => Some(Family::Accel),
            Some(PathSpec::Harmonic { .. }) => Some(Family::Harmonic),
            _ => None,
        }
    }

    /// The model for parameters `[extent, angle°]` (extent: length, or amplitude).
    fn model(&self, extent: f64, angle: f64) -> Model {
        let motion = match self {
            Family::Uniform => PathSpec::Uniform {
                length: Some(extent),
                angle: Some(angle),
                vector: None,
            },
            Family::Accel => PathSpec::Accel {
                length: Some(extent),
                acceleration: None,
                velocity: None,
                angle: Some(angle),
            },
            Family::Harmonic => PathSpec::Harmonic {
                amplitude: extent,
                period: 1.0,
                phase: None,
                angle: Some(angle),
            },
        };
        Model {
            motion: Some(motion),
            ..Model::default()
        }
    }
}

/// A fitted parameter: its value and the half-width of its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Best value.
    pub value: f64,
    /// Half-width of the 95 % interval (Student's t on the fit's residual degrees of freedom).
    pub half_width: f64,
}

/// One family's best fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The family.
    pub family: Family,
    /// The fitted model.
    pub model: Model,
    /// Extent (length for uniform and accel, amplitude for harmonic), pixels.
    pub extent: Estimate,
    /// Angle, degrees from +x toward +y (y down).
    pub angle: Estimate,
    /// Sub-pixel phase of displacement zero `(x, y)` in `[0, 1)`.
    pub phase: [Estimate; 2],
    /// RMS of `|FFT| − |P|` over the frequencies fitted.
    pub rms: f64,
    /// Frequencies fitted.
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
}

/// Largest kernel side `fit` takes, cells.
pub const MAX_FIT_SIDE: usize = 128;

/// Most frequencies a fit compares (a subgrid of the kernel's DFT, half-plane).
const FIT_POINTS: usize = 512;

/// Fits every family to `kernel` (rows are y, positive sum); best first.
pub fn fit(kernel: &Array2<f64>) -> Result<Vec<Fit>> {
    let sum: f64 = kernel.iter().sum();
    if kernel.iter().any(|v| !v.is_finite()) || sum.is_nan() || sum <= 0.0 {
        return Err(Error::invalid(
            "psf",
            format!("sum {sum:e}"),
            "finite weights with a positive sum",
        ));
    }
    let (h, w) = kernel.dim();
    // Each cost evaluation takes a DTFT of the model over up to FIT_POINTS frequencies, and a
    // fit takes thousands: kernels past MAX_FIT_SIDE would take minutes.
    if w.max(h) > MAX_FIT_SIDE {
        return Err(Error::invalid(
            "psf",
            format!("{w}×{h} cells"),
            format!("a kernel of at most {MAX_FIT_SIDE} cells a side to fit (or a --model to check it against)"),
        ));
    }
    crate::budget::check("psf", format!("{w}×{h} cells"), (w * h) as f64 * 16.0 * 2.0)?;
    // The unpadded DFT: its coefficients are the DTFT at k/w exactly (the kernel fits in its
    // own grid) and, for white noise in the cells, independent up to the conjugate symmetry —
    // so one of each ± pair is kept, and the residuals are independent, as the intervals assume.
    let (nx, ny) = (w, h);
    let spec = Spectrum::of_array(kernel.mapv(|v| v / sum).view(), nx, ny, 1.0);
    let stride = (((nx * ny) as f64 / (2 * FIT_POINTS) as f64).sqrt().ceil() as usize).max(1);
    let mut grid = vec![];
    for ky in (0..=ny / 2).step_by(stride) {
        for kx in (0..nx).step_by(stride) {
            // On the rows that are their own mirror (0, and ny/2 for even ny), half the columns.
            let own_mirror = ky == 0 || 2 * ky == ny;
            if (own_mirror && kx > nx / 2) || (kx, ky) == (0, 0) {
                continue;
            }
            grid.push((kx, ky, spec.at(kx, ky).norm()));
        }
    }
    if grid.len() < 8 {
        return Err(Error::invalid(
            "psf",
            format!("{w}×{h} cells"),
            "a kernel of at least 16 cells to fit (its DFT gives the frequencies)",
        ));
    }
    let (extent_var, angle) = principal_axis(kernel, sum);
    let mut fits = vec![];
    for family in Family::ALL {
        // The starting extent from the variance along the axis (less the pixel's 1/12):
        // L²/12 (uniform), 4L²/45 (from rest, x = L t²), A²/2 (vibration).
        let var = (extent_var - 1.0 / 12.0).max(1e-6);
        let extent = match family {
            Family::Uniform => (12.0 * var).sqrt(),
            Family::Accel => (45.0 * var / 4.0).sqrt(),
            Family::Harmonic => (2.0 * var).sqrt(),
        };
        // Starts around the moments' guess (both senses of the axis: accel is not symmetric;
        // four phases); the minimiser runs from the three cheapest.
        let mut starts = vec![];
        for scale in [0.85, 1.0, 1.2] {
            for a in [angle, angle + 180.0] {
                for (px, py) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    let p = [extent * scale, a, px, py];
                    starts.push((cost(family, &p, &grid, (nx, ny)), p));
                }
            }
        }
        starts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best: Option<Fit> = None;
        for (_, start) in starts.iter().take(3) {
            let f = fit_family(family, &grid, (nx, ny), *start)?;
            if best.as_ref().is_none_or(|b| f.rms < b.rms) {
                best = Some(f);
            }
        }
        fits.extend(best.map(|f| choose_sense(f, kernel, sum)));
    }
    fits.sort_by(|a, b| a.rms.total_cmp(&b.rms));
    Ok(fits)
}

/// Of the parameter sets a kernel's DFT magnitudes cannot tell apart, the one that is the
/// kernel. Magnitudes cannot tell a kernel from its point reflection about a cell centre,
/// `(θ, p) ↔ (θ + 180°, 1 − p)`; and the symmetric families describe one kernel twice, from either
/// end: uniform motion `(θ, p) ≡ (θ + 180°, p + L·d)` (the same segment walked back), vibration
/// `(θ, p) ≡ (θ + 180°, p)`. Each candidate is rasterised and laid over the kernel at the best
/// whole-pixel offset; the closest wins, and between equals the angle in (−90°, 90°].
fn choose_sense(f: Fit, kernel: &Array2<f64>, sum: f64) -> Fit {
    let normalised = kernel.mapv(|v| v / sum);
    let reflect = |(a, p): (f64, [f64; 2])| (a + 180.0, [1.0 - p[0], 1.0 - p[1]]);
    let walk_back = |(a, p): (f64, [f64; 2])| {
        let (c, s) = (a.to_radians().cos(), a.to_radians().sin());
        match f.family {
            Family::Uniform => Some((a + 180.0, [p[0] + f.extent.value * c, p[1] + f.extent.value * s])),
            Family::Harmonic => Some((a + 180.0, p)),
            Family::Accel => None,
        }
    };
    let fitted = (f.angle.value, [f.phase[0].value, f.phase[1].value]);
    let mut candidates = vec![fitted, reflect(fitted)];
    candidates.extend([fitted, reflect(fitted)].into_iter().filter_map(walk_back));
    let tidy = |(a, p): (f64, [f64; 2])| ((a + 180.0).rem_euclid(360.0) - 180.0, p.map(|x| x.rem_euclid(1.0)));
    let score = |c: &(f64, [f64; 2])| {
        let opts = Options {
            phase: c.1,
            ..Options::default()
        };
        let gap = crate::psf::build(&f.family.model(f.extent.value, c.0), &opts)
            .map_or(f64::INFINITY, |psf| overlay_gap(&normalised, psf.weights()));
        // Gaps equal to rounding tie; then an angle in (−90°, 90°] first.
        ((gap * 1e12).round(), !(-90.0 < c.0 && c.0 <= 90.0))
    };
    let best = candidates
        .into_iter()
        .map(tidy)
        .min_by(|a, b| score(a).partial_cmp(&score(b)).unwrap_or(std::cmp::Ordering::Equal))
        .unwrap_or(fitted);
    let keep = |e: Estimate, value: f64| Estimate { value, ..e };
    Fit {
        model: f.family.model(f.extent.value, best.0),
        angle: keep(f.angle, best.0),
        phase: [keep(f.phase[0], best.1[0]), keep(f.phase[1], best.1[1])],
        ..f
    }
}

/// The smallest sum of squared differences between `kernel` and `psf` laid over it at a
/// whole-pixel offset within 2 px of the one that aligns their centroids (cells outside either
/// count as zero).
fn overlay_gap(kernel: &Array2<f64>, psf: &Array2<f64>) -> f64 {
    let centroid = |a: &Array2<f64>| {
        let total: f64 = a.iter().sum();
        a.indexed_iter().fold([0.0, 0.0], |c, ((y, x), v)| {
            [c[0] + x as f64 * v / total, c[1] + y as f64 * v / total]
        })
    };
    let (ck, cp) = (centroid(kernel), centroid(psf));
    let base = [(ck[0] - cp[0]).round() as i64, (ck[1] - cp[1]).round() as i64];
    let (kh, kw) = kernel.dim();
    let squares = |a: &Array2<f64>| a.iter().map(|v| v * v).sum::<f64>();
    let (k2, p2) = (squares(kernel), squares(psf));
    let mut best = f64::INFINITY;
    for dy in base[1] - 2..=base[1] + 2 {
        for dx in base[0] - 2..=base[0] + 2 {
            // ‖k − p‖² = ‖k‖² + ‖p‖² − 2⟨k, p⟩ over the overlap.
            let mut cross = 0.0;
            for ((y, x), v) in psf.indexed_iter() {
                let (ky, kx) = (y as i64 + dy, x as i64 + dx);
                if (0..kh as i64).contains(&ky) && (0..kw as i64).contains(&kx) {
                    cross += v * kernel[[ky as usize, kx as usize]];
                }
            }
            best = best.min(k2 + p2 - 2.0 * cross);
        }
    }
    best.max(0.0)
}

/// The weights' variance along their principal axis and that axis's angle (degrees).
fn principal_axis(kernel: &Array2<f64>, sum: f64) -> (f64, f64) {
    let (mut mx, mut my) = (0.0, 0.0);
    for ((y, x), v) in kernel.indexed_iter() {
        mx += x as f64 * v / sum;
        my += y as f64 * v / sum;
    }
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for ((y, x), v) in kernel.indexed_iter() {
        let (dx, dy) = (x as f64 - mx, y as f64 - my);
        sxx += dx * dx * v / sum;
        syy += dy * dy * v / sum;
        sxy += dx * dy * v / sum;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let major = 0.5 * (sxx + syy) + (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    (major, angle.to_degrees())
}

/// The residuals `|FFT| − |P|` of `family` at parameters `p = [extent, angle, phase x, phase y]`
/// (`None` where the model cannot be built there).
fn residuals(family: Family, p: &[f64; 4], grid: &[(usize, usize, f64)], n: (usize, usize)) -> Option<Vec<f64>> {
    if !(p[0] > 0.0 && p[0] < 4096.0) {
        return None;
    }
    let opts = Options {
        phase: [p[2].rem_euclid(1.0), p[3].rem_euclid(1.0)],
        ..Options::default()
    };
    let g = GridTransfer::for_model(&family.model(p[0], p[1]), &opts).ok()??;
    let model: Vec<f64> = grid
        .iter()
        .map(|&(kx, ky, _)| g.eval_on_grid(kx, n.0, ky, n.1, 1.0).0.norm())
        .collect();
    // The kernel was normalised by its own (noisy) sum, which scales every magnitude alike: the
    // best common gain is profiled out (least squares), so that error is not fitted as shape.
    let (num, den) = grid
        .iter()
        .zip(&model)
        .fold((0.0, 0.0), |(a, b), (&(_, _, m), p)| (a + m * p, b + p * p));
    let gain = if den > 0.0 { num / den } else { 1.0 };
    Some(grid.iter().zip(&model).map(|(&(_, _, m), p)| m - gain * p).collect())
}

fn cost(family: Family, p: &[f64; 4], grid: &[(usize, usize, f64)], n: (usize, usize)) -> f64 {
    residuals(family, p, grid, n).map_or(f64::INFINITY, |r| r.iter().map(|x| x * x).sum())
}

/// Nelder–Mead from `start`, then the Gauss–Newton covariance at the minimum.
fn fit_family(family: Family, grid: &[(usize, usize, f64)], n: (usize, usize), start: [f64; 4]) -> Result<Fit> {
    let f = |p: &[f64; 4]| cost(family, p, grid, n);
    let steps = [0.2 * start[0].max(1.0), 5.0, 0.25, 0.25];
    // Nelder–Mead gets near the minimum from a rough start; Levenberg–Marquardt finishes it in
    // a few Gauss–Newton steps (each a Jacobian of 8 evaluations against hundreds of simplex
    // moves).
    let near = nelder_mead(&f, start, steps, 200);
    let (best, jtj) = levenberg_marquardt(family, grid, n, near);
    let r = residuals(family, &best, grid, n).unwrap_or_default();
    let m = r.len();
    // Four parameters and the profiled gain.
    let dof = m.saturating_sub(5).max(1);
    let rss: f64 = r.iter().map(|x| x * x).sum();
    let t = StudentsT::new(0.0, 1.0, dof as f64).map_or(f64::NAN, |d| d.inverse_cdf(0.975));
    let s2 = rss / dof as f64;
    let half = |k: usize| match invert(jtj) {
        Some(inv) if inv[k][k] >= 0.0 => t * (s2 * inv[k][k]).sqrt(),
        // A parameter the magnitudes cannot see (the phase of a symmetric kernel, say).
        _ => f64::INFINITY,
    };
    let est = |k: usize, value: f64| Estimate {
        value,
        half_width: half(k),
    };
    let angle = (best[1] + 180.0).rem_euclid(360.0) - 180.0;
    Ok(Fit {
        family,
        model: family.model(best[0], angle),
        extent: est(0, best[0]),
        angle: est(1, angle),
        phase: [est(2, best[2].rem_euclid(1.0)), est(3, best[3].rem_euclid(1.0))],
        rms: (rss / m.max(1) as f64).sqrt(),
        points: m,
    })
}

/// The residuals' Jacobian at `p` by central differences, and `JᵀJ`, `Jᵀr` with `r` at `p`.
fn normal_equations(
    family: Family,
    grid: &[(usize, usize, f64)],
    n: (usize, usize),
    p: &[f64; 4],
) -> Option<([[f64; 4]; 4], [f64; 4])> {
    let r = residuals(family, p, grid, n)?;
    let deltas = [1e-4 * p[0].max(1.0), 1e-3, 1e-4, 1e-4];
    let mut jac = vec![[0.0; 4]; r.len()];
    for k in 0..4 {
        let (mut hi, mut lo) = (*p, *p);
        hi[k] += deltas[k];
        lo[k] -= deltas[k];
        let (a, b) = (residuals(family, &hi, grid, n)?, residuals(family, &lo, grid, n)?);
        for (row, (x, y)) in jac.iter_mut().zip(a.iter().zip(&b)) {
            row[k] = (x - y) / (2.0 * deltas[k]);
        }
    }
    let (mut jtj, mut jtr) = ([[0.0; 4]; 4], [0.0; 4]);
    for (row, ri) in jac.iter().zip(&r) {
        for a in 0..4 {
            jtr[a] += row[a] * ri;
            for b in 0..4 {
                jtj[a][b] += row[a] * row[b];
            }
        }
    }
    Some((jtj, jtr))
}

/// Levenberg–Marquardt from `start` (at most 40 steps, until the cost stops falling by more
/// than 1e-12 relative); returns the minimum and `JᵀJ` there (zero if it cannot be formed).
fn levenberg_marquardt(
    family: Family,
    grid: &[(usize, usize, f64)],
    n: (usize, usize),
    start: [f64; 4],
) -> ([f64; 4], [[f64; 4]; 4]) {
    let f = |p: &[f64; 4]| cost(family, p, grid, n);
    let (mut p, mut c, mut lambda) = (start, f(&start), 1e-3);
    for _ in 0..40 {
        let Some((jtj, jtr)) = normal_equations(family, grid, n, &p) else {
            break;
        };
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj;
            for (k, row) in a.iter_mut().enumerate() {
                row[k] += lambda * jtj[k][k].max(1e-300);
            }
            let Some(inv) = invert(a) else {
                lambda *= 10.0;
                continue;
            };
            let mut q = p;
            for k in 0..4 {
                q[k] -= (0..4).map(|b| inv[k][b] * jtr[b]).sum::<f64>();
            }
            let cq = f(&q);
            if cq < c {
                let done = c - cq <= 1e-12 * c;
                (p, c, lambda) = (q, cq, lambda / 3.0);
                improved = !done;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    let jtj = normal_equations(family, grid, n, &p).map_or([[0.0; 4]; 4], |e| e.0);
    (p, jtj)
}

/// Minimises `f` by Nelder–Mead (reflection 1, expansion 2, contraction ½, shrink ½) from
/// `start` with initial steps `steps`, for at most `rounds` iterations or until the simplex's
/// values agree to 1e-15 relative.
fn nelder_mead(f: &dyn Fn(&[f64; 4]) -> f64, start: [f64; 4], steps: [f64; 4], rounds: usize) -> [f64; 4] {
    let mut simplex: Vec<([f64; 4], f64)> = (0..5)
        .map(|i| {
            let mut p = start;
            if i > 0 {
                p[i - 1] += steps[i - 1];
            }
            (p, f(&p))
        })
        .collect();
    for _ in 0..rounds {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (lo, hi) = (simplex[0].1, simplex[4].1);
        if (hi - lo).abs() <= 1e-15 * (lo.abs() + 1e-300) {
            break;
        }
        let mut centre = [0.0; 4];
        for (p, _) in &simplex[..4] {
            for k in 0..4 {
                centre[k] += p[k] / 4.0;
            }
        }
        let towards = |t: f64| {
            let mut q = [0.0; 4];
            for k in 0..4 {
                q[k] = centre[k] + t * (simplex[4].0[k] - centre[k]);
            }
            q
        };
        let r = towards(-1.0);
        let fr = f(&r);
        if fr < simplex[0].1 {
            let e = towards(-2.0);
            let fe = f(&e);
            simplex[4] = if fe < fr { (e, fe) } else { (r, fr) };
        } else if fr < simplex[3].1 {
            simplex[4] = (r, fr);
        } else {
            let c = towards(if fr < simplex[4].1 { -0.5 } else { 0.5 });
            let fc = f(&c);
            if fc < simplex[4].1.min(fr) {
                simplex[4] = (c, fc);
            } else {
                let best = simplex[0].0;
                for s in simplex.iter_mut().skip(1) {
                    for (x, b) in s.0.iter_mut().zip(best) {
                        *x = b + 0.5 * (*x - b);
                    }
                    s.1 = f(&s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex[0].0
}

/// The inverse of a 4 × 4 matrix by Gauss–Jordan elimination with partial pivoting (`None` if
/// singular to working precision).
fn invert(mut a: [[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for c in 0..4 {
        let pivot = (c..4).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[pivot][c].abs() <= 1e-13 * scale {
            return None;
        }
        a.swap(c, pivot);
        inv.swap(c, pivot);
        let d = a[c][c];
        for k in 0..4 {
            a[c][k] /= d;
            inv[c][k] /= d;
        }
        for r in 0..4 {
            if r != c {
                let m = a[r][c];
                for k in 0..4 {
                    a[r][k] -= m * a[c][k];
                    inv[r][k] -= m * inv[c][k];
                }
            }
        }
    }
    Some(inv)
}
