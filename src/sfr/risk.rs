//! Each side's extent chosen by the SFR's estimated squared error below Nyquist: Stein's
//! unbiased risk estimate of the plateau's bias and noise, each a linear functional of the bins
//! (THEORY §9.5). No crate estimates this; it is a few sums per candidate extent.

use num_complex::Complex64;

/// Frequencies (along the edge normal) the risk is summed over, evenly spaced up to Nyquist.
const FREQUENCIES: usize = 32;

/// The parts of the SFR's first-order change that move its modulus: for each frequency, each
/// bin's coefficient in the DFT projected onto the (pilot) DFT's unit phasor.
pub(super) struct Projection {
    /// `terms[f][j]`: `Re(ū(f) · c_j(f))`, `c_j` bin `j`'s coefficient in the DFT at `f`.
    terms: Vec<Vec<f64>>,
}

impl Projection {
    /// The projections at [`FREQUENCIES`] horizontal frequencies up to `f_max`, for bins at
    /// `x(k)` (the LSF's sample `k`, between bins `k` and `k + 2`), with `pilot` the ESF a first
    /// support made (its DFT's phase is the one the modulus moves along).
    pub fn new(pilot: &[f64], f_max: f64, x: impl Fn(usize) -> f64) -> Projection {
        let n = pilot.len();
        let lsf: Vec<f64> = (1..n - 1).map(|k| (pilot[k + 1] - pilot[k - 1]) / 2.0).collect();
        let terms = (1..=FREQUENCIES)
            .map(|i| {
                let f = f_max * i as f64 / FREQUENCIES as f64;
                let phase: Vec<Complex64> = (0..lsf.len())
                    .map(|k| Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * f * x(k)))
                    .collect();
                let value: Complex64 = lsf.iter().zip(&phase).map(|(l, p)| p * l).sum();
                let u = if value.norm() > 0.0 {
                    value.conj() / value.norm()
                } else {
                    Complex64::new(1.0, 0.0)
                };
                // Bin j enters ℓ_{j−2} as +½ and ℓ_j as −½.
                (0..n)
                    .map(|j| {
                        let mut c = Complex64::new(0.0, 0.0);
                        if (2..n).contains(&j) {
                            c += phase[j - 2] * 0.5;
                        }
                        if j < n - 2 {
                            c -= phase[j] * 0.5;
                        }
                        (u * c).re
                    })
                    .collect()
            })
            .collect();
        Projection { terms }
    }

    /// The position in `side` (bins ordered outward from the edge, the ROI's end bin last) at
    /// which the plateau should start, among `starts` (the last of which is the pilot's): the one
    /// of least estimated risk `Σ_f [Var(F̃_s) + D̃_s² − Var(D̃_s)]`, with `F̃_s` the projected
    /// DFT with the plateau from `s` and `D̃_s = F̃_pilot − F̃_s` the cut's change from the
    /// pilot's support, whose bias is taken as 0 (it holds every window of detectable mass and a
    /// margin). Terms that do not depend on `s` are left out; bins are taken as independent with
    /// variances `variance`.
    pub(crate) fn best_start(
        &self,
        e: &[f64],
        variance: &[f64],
        side: &[usize],
        starts: std::ops::Range<usize>,
    ) -> usize {
        let m = side.len();
        let pilot = starts.end.saturating_sub(1).min(m - 1);
        let lo = starts.start.min(pilot);
        let mut risk = vec![0.0; m + 1];
        for terms in &self.terms {
            let c: Vec<f64> = side.iter().map(|&j| terms[j]).collect();
            let v: Vec<f64> = side.iter().map(|&j| variance[j]).collect();
            let ev: Vec<f64> = side.iter().map(|&j| e[j]).collect();
            // The plateau from s: its coefficient on each of its bins C_s / M_s, and the bins'
            // summed variance.
            let tail = |s: usize| -> (f64, f64) {
                let count = (m - s) as f64;
                (c[s..].iter().sum::<f64>() / count, v[s..].iter().sum())
            };
            let (spread_p, sum_v_p) = tail(pilot);
            let sum_e_p: f64 = ev[pilot..].iter().sum();
            for (s, risk) in risk.iter_mut().enumerate().take(pilot + 1).skip(lo) {
                let (spread, sum_v) = tail(s);
                // Var F̃_s over this side: the kept bins' Σ c²v and the plateau's (C/M)²·ΣV.
                let kept: f64 = (0..s).map(|i| c[i] * c[i] * v[i]).sum();
                let variance_f = kept + spread * spread * sum_v;
                // D̃ = F̃_pilot − F̃_s: bins s..pilot at c − C_s/M_s, bins past the pilot at
                // C_p/M_p − C_s/M_s.
                let between = s..pilot;
                let d: f64 =
                    between.clone().map(|i| (c[i] - spread) * ev[i]).sum::<f64>() + (spread_p - spread) * sum_e_p;
                let d_variance: f64 = between.map(|i| (c[i] - spread).powi(2) * v[i]).sum::<f64>()
                    + (spread_p - spread).powi(2) * sum_v_p;
                *risk += variance_f + d * d - d_variance;
            }
        }
        // The estimate is unbiased at each extent but noisy, and its noise makes a lone dip the
        // minimum: the mean over each extent and its two neighbours is minimised instead.
        let smoothed = |s: usize| {
            let around = s.saturating_sub(1).max(lo)..(s + 2).min(pilot + 1);
            let count = around.len().max(1) as f64;
            risk[around].iter().sum::<f64>() / count
        };
        (lo..=pilot)
            .min_by(|&a, &b| smoothed(a).total_cmp(&smoothed(b)))
            .unwrap_or(m)
    }
}
