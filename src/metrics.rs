//! How far apart two images are: RMSE and PSNR over every pixel and band, the same over a
//! region mask, a per-pixel error map, and the largest absolute difference. Pure functions of
//! arrays, so stage 2's pipeline, the reports and the tests measure with one definition.

use crate::bands::Bands;
use ndarray::Array2;

/// Root-mean-square difference over every pixel and band.
pub fn rmse(a: &Bands, b: &Bands) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (x, y) in a.iter().zip(b) {
        for (p, q) in x.iter().zip(y.iter()) {
            s += (p - q) * (p - q);
            n += 1;
        }
    }
    (s / n.max(1) as f64).sqrt()
}

/// RMSE over the pixels where `mask` holds, and how many pixels that is.
pub fn masked_rmse(a: &Bands, b: &Bands, mask: &Array2<bool>) -> (f64, usize) {
    let (mut s, mut n) = (0.0, 0usize);
    for (x, y) in a.iter().zip(b) {
        for ((p, q), m) in x.iter().zip(y.iter()).zip(mask.iter()) {
            if *m {
                s += (p - q) * (p - q);
                n += 1;
            }
        }
    }
    ((s / n.max(1) as f64).sqrt(), n / a.len().max(1))
}

/// PSNR in dB for a peak of 1 (linear light): `20 log₁₀(1 / rmse)` (∞ for identical images).
pub fn psnr(rmse: f64) -> f64 {
    if rmse > 0.0 {
        -20.0 * rmse.log10()
    } else {
        f64::INFINITY
    }
}

/// Per-pixel RMS difference over the bands.
pub fn error_map(a: &Bands, b: &Bands) -> Array2<f64> {
    Array2::from_shape_fn(a.dim(), |(y, x)| {
        let s: f64 = a.iter().zip(b).map(|(p, q)| (p[[y, x]] - q[[y, x]]).powi(2)).sum();
        (s / a.len() as f64).sqrt()
    })
}

/// The largest `|a − b|` over paired values (0 for empty input). Takes any iterables of `f64`,
/// so arrays, slices and views of either compare alike.
pub fn max_abs_diff<'a, 'b>(a: impl IntoIterator<Item = &'a f64>, b: impl IntoIterator<Item = &'b f64>) -> f64 {
    a.into_iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The largest `|v|` (0 for empty input).
pub fn max_abs<'a>(a: impl IntoIterator<Item = &'a f64>) -> f64 {
    a.into_iter().map(|x| x.abs()).fold(0.0, f64::max)
}

/// The largest `|a − b|` over every pixel of every paired band.
pub fn max_abs_diff_bands(a: &Bands, b: &Bands) -> f64 {
    a.iter().zip(b).map(|(x, y)| max_abs_diff(x, y)).fold(0.0, f64::max)
}

/// Spearman's rank correlation of paired values: Pearson's correlation of their ranks, ties
/// given their mean rank (so a map that is zero over most of the frame is ranked fairly). `NaN`
/// when either side is constant or there are fewer than two pairs.
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len().min(rb.len());
    if n < 2 {
        return f64::NAN;
    }
    let mean = (n as f64 + 1.0) / 2.0;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        let (dx, dy) = (x - mean, y - mean);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}

/// Ranks 1 … n of `v`, ties at their mean rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
    let mut r = vec![0.0; v.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && v[order[end]] == v[order[start]] {
            end += 1;
        }
        let rank = (start + end + 1) as f64 / 2.0; // mean of start+1 … end
        for &i in &order[start..end] {
            r[i] = rank;
        }
        start = end;
    }
    r
}

/// How well a predicted error map finds the pixels whose true error exceeds `tolerance`:
/// `(recall, precision, true count, predicted count)`. Recall is the share of truly bad pixels
/// predicted bad (1 when none is bad); precision the share of predicted-bad pixels truly bad
/// (1 when none is predicted).
pub fn detection(predicted: &Array2<f64>, truth: &Array2<f64>, tolerance: f64) -> (f64, f64, usize, usize) {
    let (mut both, mut real, mut flagged) = (0usize, 0usize, 0usize);
    for (p, t) in predicted.iter().zip(truth.iter()) {
        let (p, t) = (*p > tolerance, *t > tolerance);
        both += (p && t) as usize;
        real += t as usize;
        flagged += p as usize;
    }
    let share = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f64 / b as f64 };
    (share(both, real), share(both, flagged), real, flagged)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_ranks_ties_at_their_mean() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((spearman(&a, &[10.0, 20.0, 30.0, 40.0]) - 1.0).abs() < 1e-15);
        assert!((spearman(&a, &[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-15);
        // Ties: ranks [1.5, 1.5, 3, 4] against [1, 2, 3, 4]: r = 4.5 / √(4.5 · 5).
        let r = spearman(&[0.0, 0.0, 1.0, 2.0], &a);
        assert!((r - 4.5 / (4.5f64 * 5.0).sqrt()).abs() < 1e-15, "{r}");
        assert!(spearman(&[1.0, 1.0], &[1.0, 2.0]).is_nan());
    }

    #[test]
    fn detection_counts_hits_against_truth() {
        let p = Array2::from_shape_vec((1, 4), vec![0.5, 0.5, 0.0, 0.0]).unwrap();
        let t = Array2::from_shape_vec((1, 4), vec![0.5, 0.0, 0.5, 0.0]).unwrap();
        assert_eq!(detection(&p, &t, 0.1), (0.5, 0.5, 2, 2));
        assert_eq!(detection(&p, &p.mapv(|_| 0.0), 0.1), (1.0, 0.0, 0, 2));
    }
}
