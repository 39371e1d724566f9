//! Finding the edge: its location in every row (the centroid of the windowed row derivative,
//! ISO 12233's e-SFR step) and a least-squares line or quadratic through those locations.

use crate::error::{Error, Result};
use ndarray::{ArrayView2, Axis};

/// The fitted edge: horizontal position `x(y) = Σ coeffs[k]·yᵏ` of the edge in pixels, for the
/// row whose centre is at height `y` (pixel centres at `j + 0.5`).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeFit {
    /// Polynomial coefficients, lowest order first.
    pub coeffs: Vec<f64>,
    /// Root-mean-square distance of the row locations from the fit, pixels.
    pub residual: f64,
}

impl EdgeFit {
    /// The edge's horizontal position at height `y`.
    pub fn at(&self, y: f64) -> f64 {
        self.coeffs.iter().rev().fold(0.0, |acc, c| acc * y + c)
    }

    /// The edge's slope `dx/dy` at height `y`.
    pub fn slope(&self, y: f64) -> f64 {
        self.coeffs
            .iter()
            .enumerate()
            .skip(1)
            .map(|(k, c)| k as f64 * c * y.powi(k as i32 - 1))
            .sum()
    }
}

/// Hamming window of `n` points centred at `centre` (in point indices), as ISO 12233 uses it.
pub(crate) fn hamming(n: usize, centre: f64) -> Vec<f64> {
    let half = n as f64 / 2.0;
    (0..n)
        .map(|i| {
            let t = (i as f64 - centre) / half;
            if t.abs() >= 1.0 {
                0.08
            } else {
                0.54 + 0.46 * (std::f64::consts::PI * t).cos()
            }
        })
        .collect()
}

/// Centroid of `values` (weights) at positions `0, 1, …`; `None` when they sum to 0.
fn centroid(values: &[f64]) -> Option<f64> {
    let sum: f64 = values.iter().sum();
    (sum.abs() > 0.0).then(|| values.iter().enumerate().map(|(i, v)| i as f64 * v).sum::<f64>() / sum)
}

/// The edge location in each row of `roi` (dark to bright or bright to dark along x): the
/// centroid of the row's central difference, windowed about a first unwindowed centroid.
/// Returns `(y, x)` pairs in pixel coordinates of the ROI (centres at `+ 0.5`).
pub(crate) fn row_locations(roi: ArrayView2<f64>) -> Result<Vec<(f64, f64)>> {
    let w = roi.ncols();
    let mut out = vec![];
    for (j, row) in roi.axis_iter(Axis(0)).enumerate() {
        // d[i] sits between pixels i and i + 2, at the centre of pixel i + 1.
        let d: Vec<f64> = (0..w - 2).map(|i| (row[i + 2] - row[i]) / 2.0).collect();
        let sign = if d.iter().sum::<f64>() < 0.0 { -1.0 } else { 1.0 };
        let d: Vec<f64> = d.iter().map(|v| v * sign).collect();
        let Some(first) = centroid(&d) else { continue };
        let window = hamming(d.len(), first);
        let windowed: Vec<f64> = d.iter().zip(&window).map(|(v, w)| v * w).collect();
        if let Some(c) = centroid(&windowed) {
            out.push((j as f64 + 0.5, c + 1.5));
        }
    }
    if out.len() < roi.nrows() / 2 || out.len() < 8 {
        return Err(Error::invalid(
            "roi",
            format!("{} rows with an edge of {}", out.len(), roi.nrows()),
            "a region in which at least 8 rows, and half of them, cross one edge",
        ));
    }
    Ok(out)
}

/// Least-squares polynomial of `degree` (1 or 2) through `(y, x)` points, by the normal
/// equations in centred, scaled `y` (well conditioned for the few coefficients needed).
pub fn fit(points: &[(f64, f64)], degree: usize) -> Result<EdgeFit> {
    let n = degree + 1;
    let mean = points.iter().map(|p| p.0).sum::<f64>() / points.len() as f64;
    let scale = points.iter().map(|p| (p.0 - mean).abs()).fold(0.0, f64::max).max(1.0);
    let mut a = vec![vec![0.0; n + 1]; n];
    for &(y, x) in points {
        let t = (y - mean) / scale;
        let powers: Vec<f64> = (0..n).map(|k| t.powi(k as i32)).collect();
        for r in 0..n {
            for c in 0..n {
                a[r][c] += powers[r] * powers[c];
            }
            a[r][n] += powers[r] * x;
        }
    }
    let scaled = solve(a).ok_or_else(|| Error::invalid("roi", points.len(), "rows at more than one height"))?;
    // Back from t = (y − mean)/scale to y: expand Σ s_k ((y − mean)/scale)^k.
    let mut coeffs = vec![0.0; n];
    for (k, s) in scaled.iter().enumerate() {
        // (y − m)^k = Σ_i C(k, i) y^i (−m)^(k−i)
        let mut binom = 1.0;
        for (i, c) in coeffs.iter_mut().enumerate().take(k + 1) {
            *c += s / scale.powi(k as i32) * binom * (-mean).powi((k - i) as i32);
            binom = binom * (k - i) as f64 / (i + 1) as f64;
        }
    }
    let fit = EdgeFit { coeffs, residual: 0.0 };
    let residual = (points.iter().map(|&(y, x)| (x - fit.at(y)).powi(2)).sum::<f64>() / points.len() as f64).sqrt();
    Ok(EdgeFit { residual, ..fit })
}

/// Gaussian elimination with partial pivoting on an augmented `n × (n + 1)` matrix.
fn solve(mut a: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let n = a.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        let pivot_row = a[col].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / pivot_row[col];
                for (x, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                    *x -= f * p;
                }
            }
        }
    }
    Some((0..n).map(|i| a[i][n] / a[i][i]).collect())
}
