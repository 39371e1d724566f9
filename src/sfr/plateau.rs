//! A plateau: the ESF past one side of the LSF's support, replaced by a weighted least-squares
//! polynomial in the bin index through its bins, so the LSF there carries the plateau's shape and
//! almost none of its noise (THEORY §9.5). A flat plateau is degree 0, the bins' mean; a lens's
//! flare tail, which rises across the whole plateau, gets the lowest degree whose next term the
//! data cannot tell from noise. Everything is a linear functional of the cell means, so the noise
//! propagation of `sfr` goes through the coefficients' weights. The fits are 2×2 to 5×5 normal
//! equations (`numeric::invert`).

use super::bins::{Bins, OVERSAMPLING};
use std::ops::Range;

/// Standard deviations a polynomial's top coefficient must exceed to count: a conservative test
/// (the deviation taken `√OVERSAMPLING` larger, as if only one bin a pixel were independent, for
/// the correlation of the bins a pixel's samples share), so noise alone passes it far less than
/// once in 10⁴.
pub(super) const TREND: f64 = 5.0;

/// Deviations (the same conservative ones as [`TREND`]'s) within which a tail's next polynomial
/// term counts as absent: a term left out is a bias in the LSF's tail, so the test is at the
/// two-sided 95 % level rather than [`TREND`]'s near-certainty. At 5 deviations, a 3 % flare
/// through a Gaussian of σ 12 px on a Gaussian edge at 12° was fitted by a line and the SFR at
/// 0.1 cycles per pixel was 7·10⁻³ low on average (100 seeds, noise σ 0.005); at 2, 3·10⁻⁴.
const NEXT_TERM: f64 = 2.0;

/// Highest degree a tail is fitted with; a tail that needs more keeps its bins.
const MAX_DEGREE: usize = 3;

/// One side's plateau: the bins it replaces and the polynomial `Σ c_k t^k`, `t = (j − centre) /
/// scale`, that gives their values, each coefficient as weights over the cell means.
pub(super) struct Plateau {
    /// The bins whose values are the polynomial's.
    pub bins: Range<usize>,
    centre: f64,
    scale: f64,
    coefficients: Vec<f64>,
    /// Coefficient `k` as `Σ a·v_k` over the cell means: `(cell, a)`.
    weights: Vec<Vec<(usize, f64)>>,
}

impl Plateau {
    /// The powers `t^k` of bin `j`'s scaled offset, `k = 0 … degree`.
    pub fn basis(&self, j: usize) -> Vec<f64> {
        powers((j as f64 - self.centre) / self.scale, self.coefficients.len())
    }

    /// The plateau's value at bin `j`.
    pub fn at(&self, j: usize) -> f64 {
        self.basis(j).iter().zip(&self.coefficients).map(|(t, c)| t * c).sum()
    }

    /// Each coefficient's weights over the cell means.
    pub fn weights(&self) -> &[Vec<(usize, f64)>] {
        &self.weights
    }

    /// The polynomial's degree (0: flat).
    pub fn degree(&self) -> usize {
        self.coefficients.len() - 1
    }
}

/// The flat plateau over `range`: the plain mean of its bins.
pub(super) fn flat(bins: &Bins, range: Range<usize>) -> Plateau {
    let count = range.len() as f64;
    let mut weights = Accumulated::default();
    for j in range.clone() {
        for &(k, a) in &bins.weights[j] {
            weights.add(k, a / count);
        }
    }
    Plateau {
        centre: 0.0,
        scale: 1.0,
        coefficients: vec![range.clone().map(|j| bins.mean[j]).sum::<f64>() / count],
        bins: range,
        weights: vec![weights.0],
    }
}

/// The tail over `range`: the polynomial of [`tail_degree`], or `None` when none follows it
/// (the tail's bins are then kept as they are).
pub(super) fn tail(bins: &Bins, variance: &[f64], range: Range<usize>) -> Option<Plateau> {
    let degree = tail_degree(&bins.mean, variance, range.clone())?;
    Fit::new(&bins.mean, variance, range.clone(), degree).map(|fit| fit.plateau(bins, range))
}

/// The lowest degree (1 … [`MAX_DEGREE`]) whose next degree's top coefficient is within
/// [`NEXT_TERM`] deviations over `range`, if one is.
pub(super) fn tail_degree(e: &[f64], variance: &[f64], range: Range<usize>) -> Option<usize> {
    (1..=MAX_DEGREE)
        .find(|&d| Fit::new(e, variance, range.clone(), d + 1).is_some_and(|f| f.significance() <= NEXT_TERM))
}

/// Whether the ESF over `range` rises or falls: its weighted least-squares slope exceeds
/// [`TREND`] deviations. A flat plateau holds no LSF, a sloped one does.
pub(super) fn sloped(e: &[f64], variance: &[f64], range: Range<usize>) -> bool {
    Fit::new(e, variance, range, 1).is_some_and(|f| f.significance() > TREND)
}

/// A weighted least-squares polynomial fit of `e` over a range of bins, each bin weighted by
/// its noise's inverse variance.
struct Fit {
    centre: f64,
    scale: f64,
    /// `(Σ w φφᵀ)⁻¹`.
    inverse: Vec<Vec<f64>>,
    coefficients: Vec<f64>,
    /// Each bin's weight `w`.
    w: Vec<f64>,
}

impl Fit {
    /// The fit of degree `degree`, or `None` if the range is too short or the weights unusable.
    fn new(e: &[f64], variance: &[f64], range: Range<usize>, degree: usize) -> Option<Fit> {
        if range.len() <= degree + 1 {
            return None;
        }
        let w: Vec<f64> = range
            .clone()
            .map(|j| 1.0 / variance[j].max(f64::MIN_POSITIVE))
            .collect();
        let total: f64 = w.iter().sum();
        if !(total.is_finite() && total > 0.0) {
            return None;
        }
        let centre = range.clone().zip(&w).map(|(j, w)| j as f64 * w).sum::<f64>() / total;
        let scale = (range.len() as f64 / 2.0).max(1.0);
        let n = degree + 1;
        let (mut normal, mut rhs) = (vec![vec![0.0; n]; n], vec![0.0; n]);
        for (j, w) in range.zip(&w) {
            let phi = powers((j as f64 - centre) / scale, n);
            for r in 0..n {
                rhs[r] += w * phi[r] * e[j];
                for c in 0..n {
                    normal[r][c] += w * phi[r] * phi[c];
                }
            }
        }
        let inverse = crate::numeric::invert(&normal)?;
        let coefficients = (0..n).map(|r| (0..n).map(|c| inverse[r][c] * rhs[c]).sum()).collect();
        Some(Fit {
            centre,
            scale,
            inverse,
            coefficients,
            w,
        })
    }

    /// The top coefficient in its standard deviations, taken `√OVERSAMPLING` larger.
    fn significance(&self) -> f64 {
        let d = self.coefficients.len() - 1;
        self.coefficients[d].abs() / (OVERSAMPLING as f64 * self.inverse[d][d]).sqrt()
    }

    /// The plateau over `range` (the fit's own) with this polynomial: coefficient `k` is
    /// `Σ_j [(Σ w φφᵀ)⁻¹ φ_j]_k w_j E_j`, so its weights over the cells follow from the bins'.
    fn plateau(self, bins: &Bins, range: Range<usize>) -> Plateau {
        let n = self.coefficients.len();
        let mut weights: Vec<Accumulated> = (0..n).map(|_| Accumulated::default()).collect();
        for (j, w) in range.clone().zip(&self.w) {
            let phi = powers((j as f64 - self.centre) / self.scale, n);
            for (k, weights) in weights.iter_mut().enumerate() {
                let g = (0..n).map(|c| self.inverse[k][c] * phi[c]).sum::<f64>() * w;
                for &(cell, a) in &bins.weights[j] {
                    weights.add(cell, a * g);
                }
            }
        }
        Plateau {
            bins: range,
            centre: self.centre,
            scale: self.scale,
            coefficients: self.coefficients,
            weights: weights.into_iter().map(|a| a.0).collect(),
        }
    }
}

/// `1, t, t², …` (`n` terms).
fn powers(t: f64, n: usize) -> Vec<f64> {
    std::iter::successors(Some(1.0), |p| Some(p * t)).take(n).collect()
}

/// Weights over the cell means, summed per cell (cells arrive in runs, so the search is short).
#[derive(Default)]
struct Accumulated(Vec<(usize, f64)>);

impl Accumulated {
    fn add(&mut self, k: usize, a: f64) {
        match self.0.iter_mut().rev().find(|w| w.0 == k) {
            Some(w) => w.1 += a,
            None => self.0.push((k, a)),
        }
    }
}
