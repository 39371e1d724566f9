//! Statistics of repeated measurements: the mean with its two-sided Student-t confidence
//! interval, for figures that come from random samples (seeded references, fitted rates,
//! timings), and the exact (Clopper–Pearson) bound on a rate from a count of events in trials,
//! for "0 failures in 10⁵ cases". The t and beta quantiles come from statrs.

use blurlab::error::{Error, Result};
use statrs::distribution::{Beta, ContinuousCDF, StudentsT};

/// A sample mean with a confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanInterval {
    /// The sample mean.
    pub mean: f64,
    /// Half the interval's width: the mean is `mean ± half_width` at `level`.
    pub half_width: f64,
    /// Confidence level, e.g. 0.99.
    pub level: f64,
    /// How many samples.
    pub count: usize,
}

impl MeanInterval {
    /// The interval `mean ± t·s/√n` of `samples` at `level` (two-sided, `n − 1` degrees of
    /// freedom). Needs at least two finite samples and a level in (0, 1).
    pub fn of(samples: &[f64], level: f64) -> Result<MeanInterval> {
        let n = samples.len();
        if n < 2 || samples.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "samples",
                format!("{n} values"),
                "at least two finite values",
            ));
        }
        if !(level > 0.0 && level < 1.0) {
            return Err(Error::invalid("level", level, "a confidence level in (0, 1)"));
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let t = StudentsT::new(0.0, 1.0, (n - 1) as f64)
            .map_err(|e| Error::Unsupported(format!("Student-t: {e}")))?
            .inverse_cdf(0.5 + level / 2.0);
        Ok(MeanInterval {
            mean,
            half_width: t * (var / n as f64).sqrt(),
            level,
            count: n,
        })
    }

    /// The interval's ends.
    pub fn bounds(&self) -> (f64, f64) {
        (self.mean - self.half_width, self.mean + self.half_width)
    }
}

/// The upper end of the two-sided Clopper–Pearson interval at `level` for the probability of an
/// event seen `events` times in `trials`: the rate below which the truth lies with that
/// confidence, exact rather than a normal approximation (which says nothing at 0 events). It is
/// the `(1 + level)/2` quantile of Beta(events + 1, trials − events); 1 when every trial was an
/// event.
pub fn rate_upper_bound(events: u64, trials: u64, level: f64) -> Result<f64> {
    if trials == 0 || events > trials {
        return Err(Error::invalid(
            "trials",
            format!("{events} of {trials}"),
            "at least one trial and events ≤ trials",
        ));
    }
    if !(level > 0.0 && level < 1.0) {
        return Err(Error::invalid("level", level, "a confidence level in (0, 1)"));
    }
    if events == trials {
        return Ok(1.0);
    }
    let beta = Beta::new(events as f64 + 1.0, (trials - events) as f64)
        .map_err(|e| Error::Unsupported(format!("beta distribution: {e}")))?;
    Ok(beta.inverse_cdf(0.5 + level / 2.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_bound_is_clopper_pearson() {
        // With no events the quantile has a closed form: 1 − (1 − q)^(1/n), q = (1 + level)/2.
        for n in [1u64, 30, 100_000] {
            let closed = 1.0 - 0.025f64.powf(1.0 / n as f64);
            let b = rate_upper_bound(0, n, 0.95).unwrap();
            assert!(
                (b - closed).abs() < 1e-9 * closed.max(1e-300),
                "n = {n}: {b} against {closed}"
            );
        }
        // One event in ten: Beta(2, 9)'s 0.975 quantile is 0.445016 (as tabulated for the
        // Clopper–Pearson interval of 1/10).
        assert!((rate_upper_bound(1, 10, 0.95).unwrap() - 0.445_016).abs() < 1e-5);
        assert_eq!(rate_upper_bound(5, 5, 0.95).unwrap(), 1.0);
        assert!(rate_upper_bound(3, 2, 0.95).is_err() && rate_upper_bound(0, 0, 0.95).is_err());
    }

    #[test]
    fn the_interval_uses_the_t_quantile() {
        // t(0.975, 4 dof) = 2.7764451…; samples 1..=5 have mean 3 and s = √2.5.
        let m = MeanInterval::of(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.95).unwrap();
        assert!((m.mean - 3.0).abs() < 1e-15);
        let expected = 2.776_445_105_197_793 * (2.5f64 / 5.0).sqrt();
        assert!((m.half_width - expected).abs() < 1e-9, "{}", m.half_width);
        assert!(MeanInterval::of(&[1.0], 0.95).is_err());
        assert!(MeanInterval::of(&[1.0, f64::NAN], 0.95).is_err());
        assert!(MeanInterval::of(&[1.0, 2.0], 1.0).is_err());
    }
}
