//! The LSF's support, chosen from the data: beyond it on each side the ESF is taken to be its
//! plateau (the mean of every bin out there), so the LSF is exactly 0 there and only the bins
//! inside carry noise into the SFR. A detection bounds each side's extent; within it the extent
//! minimises the SFR's estimated squared error below Nyquist, the residual rise of the ESF past
//! the extent (bias) against the noise each further bin adds (THEORY §9.5). Noise-free, the rise
//! is what decides: the extent stops only where the ESF is flat to the data's own precision, so
//! a clean edge is measured as before.

use super::bins::{Bins, OVERSAMPLING};
use super::risk::Projection;
use statrs::distribution::{ContinuousCDF, Normal};

/// Fewest bins kept on each side of the edge (1 pixel: the pixel's own aperture reaches ½ √2).
const MIN_EXTENT: usize = OVERSAMPLING;

/// Fewest bins a plateau is averaged over.
const MIN_PLATEAU: usize = 2 * OVERSAMPLING;

/// Bins in a window whose LSF mass is tested (1 pixel).
const WINDOW: usize = OVERSAMPLING;

/// How often noise alone may pass a side's detection: once in 500 sides. The threshold is the
/// two-sided normal quantile for that rate shared out over every window the side tests
/// (Bonferroni: the windows overlap, so the true rate is lower). A false detection keeps every
/// bin out to it, as much as the whole side's noise: at a fixed 3.5 deviations, 3 sides in 40
/// of a noisy Gaussian edge 100 px wide (~170 windows a side) detected 18–40 px out.
const FALSE_DETECTION: f64 = 2e-3;

/// Standard deviations a plateau's fitted slope must exceed for the plateau to count as a tail:
/// one test a side, on a standard deviation made conservative (`√OVERSAMPLING` larger, as if
/// only one bin a pixel were independent), so noise alone passes it far less than once in 10⁴.
const TREND: f64 = 5.0;

/// Bins kept past the last window that holds LSF (½ pixel): what is left past a detected window
/// is below the detection level, and its moment grows with the distance it is moved.
const MARGIN: usize = OVERSAMPLING / 2;

/// One side's plateau: the bins it replaces and the weights (over the cell means) of its value.
pub(super) struct Plateau {
    /// The bins whose value is the plateau's.
    pub bins: std::ops::Range<usize>,
    /// Its value.
    pub value: f64,
    /// Its value as `Σ a·v_k` over the cell means.
    pub weights: Vec<(usize, f64)>,
}

/// The extents chosen and the plateaus beyond them.
pub(super) struct Support {
    /// Left then right.
    pub plateaus: [Option<Plateau>; 2],
}

impl Support {
    /// The ESF with each plateau's bins holding the plateau's value.
    pub fn flatten(&self, mean: &[f64]) -> Vec<f64> {
        let mut e = mean.to_vec();
        for p in self.plateaus.iter().flatten() {
            e[p.bins.clone()].fill(p.value);
        }
        e
    }

    /// Which plateau (0 left, 1 right) bin `j` belongs to, if any.
    pub(crate) fn plateau_of(&self, j: usize) -> Option<usize> {
        self.plateaus
            .iter()
            .position(|p| p.as_ref().is_some_and(|p| p.bins.contains(&j)))
    }
}

/// Chooses each side's extent from bin `centre` (the fitted edge) and builds its plateau; also
/// returns the pilot's support (the estimate's bias is measured against it).
/// `noise` is the per-pixel σ; `f_max` the highest horizontal frequency the choice serves (the
/// normal's Nyquist, turned to the row); `x(k)` the position of the LSF's sample `k`.
///
/// A detection gives a first extent on each side (the pilot), which reaches past the LSF by up
/// to a window and a margin; the DFT of the pilot's LSF gives the phase the SFR's modulus moves
/// along; then each side's extent is the one of least estimated risk between the smallest one
/// allowed and the pilot's (THEORY §9.5). Noise-free, the risk is the bias alone, zero only where
/// the ESF past the extent is flat: a clean edge keeps every bin its LSF touches.
pub(super) fn choose(
    bins: &Bins,
    centre: usize,
    noise: f64,
    f_max: f64,
    x: impl Fn(usize) -> f64,
) -> (Support, Support) {
    let e = &bins.mean;
    let variance: Vec<f64> = bins
        .weights
        .iter()
        .map(|w| noise * noise * w.iter().map(|&(k, a)| a * a / bins.counts[k] as f64).sum::<f64>())
        .collect();
    let sides = [Direction::Left, Direction::Right].map(|d| outward(e.len(), centre, d));
    let pilots = sides
        .clone()
        .map(|side| detect(e, &variance, &side).map(|start| (side, start)));
    let pilot = pilots
        .clone()
        .map(|p| p.map(|(side, start)| plateau(bins, range_of(&side, start))));
    let pilot = Support { plateaus: pilot };
    let projection = Projection::new(&pilot.flatten(e), f_max, x);
    let chosen = Support {
        plateaus: pilots.map(|p| {
            let (side, pilot) = p?;
            let start = projection.best_start(e, &variance, &side, MIN_EXTENT..pilot + 1);
            let end = side.len() - 1;
            (!sloped(e, &variance, &side[start..end])).then(|| plateau(bins, range_of(&side, start)))
        }),
    };
    (chosen, pilot)
}

#[derive(Clone, Copy)]
enum Direction {
    Left,
    Right,
}

/// One side's bins, ordered outward from bin `centre` to the ROI's end (bin 0 or `n − 1`).
fn outward(n: usize, centre: usize, direction: Direction) -> Vec<usize> {
    match direction {
        Direction::Left => (0..centre.min(n)).rev().collect(),
        Direction::Right => (centre.min(n)..n).collect(),
    }
}

/// The bins from position `start` of `side` to the ROI's end, as a range.
fn range_of(side: &[usize], start: usize) -> std::ops::Range<usize> {
    let (a, b) = (side[start], side[side.len() - 1]);
    a.min(b)..a.max(b) + 1
}

/// The pilot's extent on one side: the position in `side` where its plateau starts, or `None`
/// to keep every bin (too few to average, or a plateau that still slopes).
///
/// The extent ends [`MARGIN`] bins past the last window of [`WINDOW`] bins whose LSF mass
/// (`Σ ℓ = (E_{k+W} + E_{k+W−1} − E_k − E_{k−1})/2`, exact from the bins) exceeds its noise's
/// standard deviation times [`detection_threshold`] of the windows tested. Under-reaching costs
/// far more than over-reaching: a residual left past the extent moves its mass to the junction,
/// an error of `2πf·M₁` (its first moment), while each bin kept adds only its noise (THEORY §9.5).
fn detect(e: &[f64], variance: &[f64], side: &[usize]) -> Option<usize> {
    let n = e.len();
    // The bins whose windows are tested: all but the end bin.
    let m = side.len().saturating_sub(1);
    if m < MIN_EXTENT + MIN_PLATEAU + WINDOW {
        return None;
    }
    // The window's mass between bins a (nearer) and b (farther) along this side: half the sum
    // of the two bins past b less the two before a (or the mirror on the left).
    let mass = |r: usize| -> (f64, f64) {
        let (near, far) = (side[r], side[r + WINDOW - 1]);
        let (lo, hi) = (near.min(far), near.max(far));
        if lo == 0 || hi + 1 >= n {
            return (0.0, f64::INFINITY);
        }
        let value = ((e[hi + 1] + e[hi]) - (e[lo] + e[lo - 1])) / 2.0;
        let var = (variance[hi + 1] + variance[hi] + variance[lo] + variance[lo - 1]) / 4.0;
        (value.abs(), var.sqrt())
    };
    let tested = m - MIN_PLATEAU - WINDOW;
    let threshold = detection_threshold(tested);
    let last = (0..tested)
        .filter(|&r| {
            let (value, sd) = mass(r);
            value > threshold * sd
        })
        .max()
        .map_or(0, |r| r + WINDOW);
    let start = (last + MARGIN).max(MIN_EXTENT).min(m - MIN_PLATEAU);
    // A tail too faint for any one window but rising across the whole plateau (a lens's
    // flare): the LSF is kept to the ROI's end on this side.
    (!sloped(e, variance, &side[start..m])).then_some(start)
}

/// Standard deviations a window's mass must exceed when `tested` windows are tested on a side:
/// the two-sided normal quantile (statrs) of the rate [`FALSE_DETECTION`] shared over them, 4.4
/// for the ~170 windows of each side of a region 100 px wide.
fn detection_threshold(tested: usize) -> f64 {
    let tail = FALSE_DETECTION / (2.0 * tested.max(1) as f64);
    Normal::new(0.0, 1.0).map_or(f64::INFINITY, |n| n.inverse_cdf(1.0 - tail))
}

/// Whether the ESF over `bins` rises or falls: its weighted least-squares slope against the bin
/// index exceeds [`TREND`] standard deviations (each bin weighted by its noise's inverse
/// variance; the slope's deviation taken `√OVERSAMPLING` larger, for the correlation of the bins
/// a pixel's samples share). A flat plateau holds no LSF, a sloped one does.
fn sloped(e: &[f64], variance: &[f64], bins: &[usize]) -> bool {
    let w: Vec<f64> = bins.iter().map(|&j| 1.0 / variance[j].max(f64::MIN_POSITIVE)).collect();
    let total: f64 = w.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return false;
    }
    let mean_x = bins.iter().zip(&w).map(|(&j, w)| j as f64 * w).sum::<f64>() / total;
    let mean_e = bins.iter().zip(&w).map(|(&j, w)| e[j] * w).sum::<f64>() / total;
    let sxx: f64 = bins.iter().zip(&w).map(|(&j, w)| w * (j as f64 - mean_x).powi(2)).sum();
    let sxe: f64 = bins
        .iter()
        .zip(&w)
        .map(|(&j, w)| w * (j as f64 - mean_x) * (e[j] - mean_e))
        .sum();
    if sxx <= 0.0 {
        return false;
    }
    let slope = sxe / sxx;
    let sd = (OVERSAMPLING as f64 / sxx).sqrt();
    slope.abs() > TREND * sd
}

/// The plateau over `range`: the mean of its bins, as weights over the cell means.
fn plateau(bins: &Bins, range: std::ops::Range<usize>) -> Plateau {
    let count = range.len() as f64;
    let mut weights: Vec<(usize, f64)> = vec![];
    for j in range.clone() {
        for &(k, a) in &bins.weights[j] {
            match weights.iter_mut().rev().find(|w| w.0 == k) {
                Some(w) => w.1 += a / count,
                None => weights.push((k, a / count)),
            }
        }
    }
    let value = range.clone().map(|j| bins.mean[j]).sum::<f64>() / count;
    Plateau {
        bins: range,
        value,
        weights,
    }
}
