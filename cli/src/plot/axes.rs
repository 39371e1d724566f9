//! Where an axis puts its ticks and what it writes there. Log axes are drawn linearly in
//! `log₁₀` units with ticks chosen here: plotters' own log axis labels some decades of a wide
//! range and none of others, and formats labels with float noise ("0000000004e-7").

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, KeyPointWeight, Ranged};
use std::ops::Range;

/// An axis: its range in drawing units (values, or `log₁₀` of values) and its ticks.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    /// The range in drawing units.
    pub range: Range<f64>,
    /// Tick positions in drawing units.
    pub at: Vec<f64>,
    /// Whether drawing units are `log₁₀` of values.
    pub log: bool,
}

impl Ticks {
    /// A linear axis over `lo..hi` with at most about `most` ticks at 1, 2 or 5 × 10ᵏ steps.
    pub fn linear(lo: f64, hi: f64, most: usize) -> Ticks {
        let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - 0.5, lo + 0.5) };
        let raw = (hi - lo) / most.max(1) as f64;
        let decade = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * decade)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * decade);
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        Ticks {
            range: lo..hi,
            at: (first..=last).map(|k| k as f64 * step).collect(),
            log: false,
        }
    }

    /// A log axis over values `lo..hi` (both > 0): ticks at every decade when the range spans
    /// more than four, else at 1, 2 and 5 × 10ᵏ.
    pub fn log(lo: f64, hi: f64) -> Ticks {
        let (a, b) = (lo.log10(), hi.log10());
        let (a, b) = if b > a { (a, b) } else { (a - 0.5, a + 0.5) };
        let mut at = vec![];
        for k in (a.floor() as i64)..=(b.ceil() as i64) {
            let marks: &[f64] = if b - a > 4.0 { &[1.0] } else { &[1.0, 2.0, 5.0] };
            for m in marks {
                let v = k as f64 + m.log10();
                if v >= a - 1e-9 && v <= b + 1e-9 {
                    at.push(v);
                }
            }
        }
        Ticks {
            range: a..b,
            at,
            log: true,
        }
    }

    /// The position of `value` in drawing units (`None` if a log axis gets a value ≤ 0 or the
    /// value is not finite).
    pub fn place(&self, value: f64) -> Option<f64> {
        match (self.log, value.is_finite()) {
            (_, false) => None,
            (true, _) if value <= 0.0 => None,
            (true, _) => Some(value.log10()),
            (false, _) => Some(value),
        }
    }

    /// The label of the tick at `v` (drawing units).
    pub fn label(&self, v: f64) -> String {
        if self.log {
            power_label(v)
        } else {
            short(v)
        }
    }
}

/// A plotters axis with exactly these ticks and no minor grid lines (plotters' own key-point
/// combinator gives up its value formatter, so the axis is implemented here).
impl Ranged for Ticks {
    type ValueType = f64;
    type FormatOption = DefaultFormatting;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.range.start) / (self.range.end - self.range.start);
        limit.0 + ((limit.1 - limit.0) as f64 * t + 1e-3).floor() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        match hint.weight() {
            KeyPointWeight::Bold => self.at.clone(),
            KeyPointWeight::Any => vec![],
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

/// `10ᵛ` written shortly: `1e-15`, `2e-7`, `0.5`, `200`.
pub(crate) fn power_label(v: f64) -> String {
    let x = 10f64.powf(v);
    if (1e-3..1e4).contains(&x) {
        return short(x);
    }
    let k = (v + 1e-9).floor();
    let m = x / 10f64.powf(k);
    if (m - m.round()).abs() < 1e-6 {
        format!("{}e{}", m.round() as i64, k as i64)
    } else {
        format!("{m:.1}e{}", k as i64)
    }
}

/// A number in a few characters: `0`, `0.25`, `1.5e-3`.
pub(crate) fn short(v: f64) -> String {
    if v.abs() < 1e-12 {
        "0".into()
    } else if (1e-3..1e4).contains(&v.abs()) {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.1e}")
    }
}

/// One number format for every tick of an axis, so that its labels do not mix `1e-4` with
/// `0.001`: decimals when the axis's largest magnitude lies in [10⁻³, 10⁴), with as many
/// places as a tenth of its span needs; else scientific with two significant digits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Format {
    /// Fixed-point with this many decimal places.
    Fixed(usize),
    /// `a.be±k`.
    Scientific,
}

impl Format {
    /// The format for an axis from `a` to `b`.
    pub fn for_range(a: f64, b: f64) -> Format {
        let top = a.abs().max(b.abs());
        let span = (b - a).abs();
        if !(1e-3..1e4).contains(&top) || span <= 0.0 || !span.is_finite() {
            return Format::Scientific;
        }
        Format::Fixed((-(span / 10.0).log10().floor()).max(0.0) as usize)
    }

    /// The label of the value `v`.
    pub fn label(self, v: f64) -> String {
        match self {
            _ if v.abs() < 1e-300 => "0".into(),
            Format::Fixed(places) => {
                // A tick a rounding away from zero (−1e-17) reads 0, not −0.
                let v = if format!("{:.places$}", v.abs()).trim_matches(['0', '.']).is_empty() {
                    0.0
                } else {
                    v
                };
                let s = format!("{v:.places$}");
                if s.contains('.') {
                    s.trim_end_matches('0').trim_end_matches('.').to_string()
                } else {
                    s
                }
            }
            Format::Scientific => format!("{v:.1e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_axis_labels_every_tick_in_one_format() {
        let bar = Format::for_range(0.0, 0.0015);
        let labels: Vec<String> = [0.0, 0.0005, 0.001, 0.0015].iter().map(|v| bar.label(*v)).collect();
        assert_eq!(labels, ["0", "0.0005", "0.001", "0.0015"]);
        let tiny = Format::for_range(0.0, 3e-4);
        assert_eq!(tiny.label(1e-4), "1.0e-4");
        assert_eq!(tiny.label(2e-4), "2.0e-4");
        assert_eq!(Format::for_range(-0.5, 3.5).label(-0.5), "-0.5");
        assert_eq!(Format::for_range(-0.5, 0.5).label(-1e-17), "0");
        assert_eq!(Format::for_range(0.0, 40.0).label(35.0), "35");
    }

    #[test]
    fn ticks_are_round_numbers_inside_the_range() {
        let t = Ticks::linear(0.0, 0.5, 6);
        assert_eq!(t.at, vec![0.0, 0.1, 0.2, 0.30000000000000004, 0.4, 0.5]);
        assert_eq!(
            t.at.iter().map(|v| t.label(*v)).collect::<Vec<_>>(),
            ["0", "0.1", "0.2", "0.3", "0.4", "0.5"]
        );
        let l = Ticks::log(1e-18, 1e-12);
        assert_eq!(l.at.len(), 7, "every decade of six");
        assert_eq!(l.label(l.at[0]), "1e-18");
        let l = Ticks::log(8.0, 300.0);
        let labels: Vec<String> = l.at.iter().map(|v| l.label(*v)).collect();
        assert_eq!(labels, ["10", "20", "50", "100", "200"]);
    }
}
