//! The LSF's support, chosen from the data: beyond it on each side the ESF is taken to be its
//! plateau (the mean of every bin out there, or a flare tail's polynomial: `plateau.rs`), so the
//! LSF is exactly 0 there (or the tail's smooth derivative) and only the bins inside carry noise
//! into the SFR. A detection bounds each side's extent; within it the extent
//! minimises the SFR's estimated squared error below Nyquist, the residual rise of the ESF past
//! the extent (bias) against the noise each further bin adds (THEORY §9.5). Noise-free, the rise
//! is what decides: the extent stops only where the ESF is flat to the data's own precision, so
//! a clean edge is measured as before.

use super::bins::{Bins, OVERSAMPLING};
use super::plateau::{flat, sloped, tail, tail_degree, Plateau};
use super::risk::Projection;
use statrs::distribution::{ContinuousCDF, Normal};

/// Fewest bins kept on each side of the edge (1 pixel: the pixel's own aperture reaches ½ √2).
const MIN_EXTENT: usize = OVERSAMPLING;

/// Fewest bins a plateau is averaged over.
const MIN_PLATEAU: usize = 2 * OVERSAMPLING;

/// Bins in the windows whose LSF mass is tested: 1, 2, 4, 8 and 16 pixels. A window's mass is
/// the difference of the ESF at its two ends, so its noise does not grow with its width while
/// a broad tail's mass does: the wider windows see tails too faint for the narrow ones.
const WINDOWS: [usize; 5] = [
    OVERSAMPLING,
    2 * OVERSAMPLING,
    4 * OVERSAMPLING,
    8 * OVERSAMPLING,
    16 * OVERSAMPLING,
];

/// How often noise alone may pass a side's detection: once in 500 sides. The threshold is the
/// two-sided normal quantile for that rate shared out over every window the side tests
/// (Bonferroni: the windows overlap, so the true rate is lower). A false detection keeps every
/// bin out to it, as much as the whole side's noise: at a fixed 3.5 deviations, 3 sides in 40
/// of a noisy Gaussian edge 100 px wide (~170 windows of 1 px a side) detected 18–40 px out.
const FALSE_DETECTION: f64 = 2e-3;

/// Bins kept past the last window that holds LSF (½ pixel): what is left past a detected window
/// is below the detection level, and its moment grows with the distance it is moved.
const MARGIN: usize = OVERSAMPLING / 2;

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
            for j in p.bins.clone() {
                e[j] = p.at(j);
            }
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
    let pilot = pilots.clone().map(|p| {
        p.and_then(|(side, start)| match start {
            Extent::Flat(start) => Some(flat(bins, range_of(&side, start))),
            // The pilot keeps a tail's bins: the SFR's shift from it then holds the polynomial's
            // misfit (and the tail's noise), which the interval adds, as it does a cut's bias.
            Extent::Sloped(_) => None,
        })
    });
    let pilot = Support { plateaus: pilot };
    let projection = Projection::new(&pilot.flatten(e), f_max, x);
    let chosen = Support {
        plateaus: pilots.map(|p| match p? {
            // The cut by risk weighs a flat plateau's bias; a tail's polynomial keeps the
            // detection's extent.
            (side, Extent::Sloped(start)) => tail(bins, &variance, range_of(&side, start)),
            (side, Extent::Flat(pilot)) => {
                let start = projection.best_start(e, &variance, &side, MIN_EXTENT..pilot + 1);
                let range = range_of(&side, start);
                if sloped(e, &variance, range.clone()) {
                    tail(bins, &variance, range)
                } else {
                    Some(flat(bins, range))
                }
            }
        }),
    };
    (chosen, pilot)
}

/// Where one side's plateau starts (a position along the side), and whether it is flat or a
/// sloped tail.
#[derive(Clone, Copy)]
enum Extent {
    Flat(usize),
    Sloped(usize),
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

/// The pilot's extent on one side: the position in `side` where its plateau starts, flat or a
/// sloped tail, or `None` to keep every bin (too few to average).
///
/// The extent ends [`MARGIN`] bins past the last window whose LSF mass
/// (`Σ ℓ = (E_{k+W} + E_{k+W−1} − E_k − E_{k−1})/2`, exact from the bins) exceeds its noise's
/// standard deviation times [`detection_threshold`] of all the windows tested. The widths of
/// [`WINDOWS`] are tried from the narrowest; a wider window is tested only where it starts at or
/// past the extent found so far (over the LSF's core every width detects, and a wide window
/// would only blur where the core ends). Under-reaching costs far more than over-reaching: a
/// residual left past the extent moves its mass to the junction, an error of `2πf·M₁` (its first
/// moment), while each bin kept adds only its noise and the cut by risk takes back what the
/// detection over-reached (THEORY §9.5).
fn detect(e: &[f64], variance: &[f64], side: &[usize]) -> Option<Extent> {
    let n = e.len();
    // The bins whose windows are tested: all but the end bin.
    let m = side.len().saturating_sub(1);
    if m < MIN_EXTENT + MIN_PLATEAU + WINDOWS[0] {
        return None;
    }
    // The mass of the window of `width` bins from position r along this side: half the sum
    // of the two bins past its far end less the two before its near end (or the mirror on the
    // left).
    let mass = |r: usize, width: usize| -> (f64, f64) {
        let (near, far) = (side[r], side[r + width - 1]);
        let (lo, hi) = (near.min(far), near.max(far));
        if lo == 0 || hi + 1 >= n {
            return (0.0, f64::INFINITY);
        }
        let value = ((e[hi + 1] + e[hi]) - (e[lo] + e[lo - 1])) / 2.0;
        let var = (variance[hi + 1] + variance[hi] + variance[lo] + variance[lo - 1]) / 4.0;
        (value.abs(), var.sqrt())
    };
    // Windows of each width: every start that leaves a plateau's worth of bins past it.
    let starts = |width: usize| 0..(m - MIN_PLATEAU).saturating_sub(width);
    let tested: usize = WINDOWS.iter().map(|&w| starts(w).len()).sum();
    let threshold = detection_threshold(tested);
    let place = |last: usize| (last + MARGIN).max(MIN_EXTENT).min(m - MIN_PLATEAU);
    let mut last = 0;
    let mut tried_tail = false;
    for width in WINDOWS {
        last = starts(width)
            .filter(|&r| r >= last || width == WINDOWS[0])
            .filter(|&r| {
                let (value, sd) = mass(r, width);
                value > threshold * sd
            })
            .map(|r| r + width)
            .fold(last, usize::max);
        // A tail that rises across the whole plateau past the narrowest extent that shows it,
        // and that a low-degree polynomial follows (a lens's flare), is that polynomial from
        // there: the wider windows would only keep its bins, and their noise. One try: a tail
        // no polynomial follows is left to the wider windows.
        let start = place(last);
        if !tried_tail && sloped(e, variance, range_of(side, start)) {
            if tail_degree(e, variance, range_of(side, start)).is_some() {
                return Some(Extent::Sloped(start));
            }
            tried_tail = true;
        }
    }
    let start = place(last);
    Some(if sloped(e, variance, range_of(side, start)) {
        Extent::Sloped(start)
    } else {
        Extent::Flat(start)
    })
}

/// Standard deviations a window's mass must exceed when `tested` windows are tested on a side:
/// the two-sided normal quantile (statrs) of the rate [`FALSE_DETECTION`] shared over them, 4.7
/// for the ~710 windows (of all widths) of each side of a region 100 px wide.
fn detection_threshold(tested: usize) -> f64 {
    let tail = FALSE_DETECTION / (2.0 * tested.max(1) as f64);
    Normal::new(0.0, 1.0).map_or(f64::INFINITY, |n| n.inverse_cdf(1.0 - tail))
}
