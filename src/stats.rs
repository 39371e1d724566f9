//! Statistics of repeated measurements: the mean with its two-sided Student-t confidence
//! interval, for figures that come from random samples (seeded references, fitted rates,
//! timings). The t quantile comes from statrs.

use crate::error::{Error, Result};
use statrs::distribution::{ContinuousCDF, StudentsT};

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

#[cfg(test)]
mod tests {
    use super::*;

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
