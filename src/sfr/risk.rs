//! Each side's extent chosen by the SFR's estimated squared error below Nyquist: Stein's
//! unbiased risk estimate of the plateau's bias and noise, each a linear functional of the bins
//! (THEORY §9.5). No crate estimates this; it is a few prefix sums.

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
    /// which the plateau should start, among `starts`: the one of least estimated risk
    /// `Σ_f [Var(F̃_s) + B̃_s² − Var(B̃_s)]`, with `B̃_s` the change the plateau from `s` makes
    /// to the projected DFT and `F̃_s` the projected DFT with it. Terms that do not depend on
    /// `s` are left out; bins are taken as independent with variances `variance`.
    pub(crate) fn best_start(
        &self,
        e: &[f64],
        variance: &[f64],
        side: &[usize],
        starts: std::ops::Range<usize>,
    ) -> usize {
        let m = side.len();
        let mut risk = vec![0.0; m + 1];
        for terms in &self.terms {
            // Suffix sums over side[s..]: Σ c, Σ c², Σ c·v... each bin's (c̃, E, v).
            let (mut sc, mut se, mut sv, mut sce, mut scv, mut sccv) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for s in (0..m).rev() {
                let j = side[s];
                let (c, v) = (terms[j], variance[j]);
                sc += c;
                se += e[j];
                sv += v;
                sce += c * e[j];
                scv += c * v;
                sccv += c * c * v;
                let count = (m - s) as f64;
                let spread = sc / count;
                // B̃ = Σ c̃E − C̃·mean(E); its variance Σ (c̃ − C̃/M)² v; the plateau's own
                // share of F̃'s variance (C̃/M)² V; the kept bins' share is Σ_{i<s} c̃²v =
                // const − Σ_{i≥s} c̃²v.
                let bias = sce - spread * se;
                let bias_variance = sccv - 2.0 * spread * scv + spread * spread * sv;
                let kept_variance = -sccv + spread * spread * sv;
                risk[s] += kept_variance + bias * bias - bias_variance;
            }
        }
        // The estimate is unbiased at each extent but noisy, and its noise makes a lone dip the
        // minimum: the mean over each extent and its two neighbours is minimised instead.
        let smoothed: Vec<f64> = (0..=m)
            .map(|s| {
                let around = s.saturating_sub(1)..(s + 2).min(m + 1);
                let count = around.len() as f64;
                risk[around].iter().sum::<f64>() / count
            })
            .collect();
        starts.min_by(|&a, &b| smoothed[a].total_cmp(&smoothed[b])).unwrap_or(m)
    }
}
