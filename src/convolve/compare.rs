//! Every engine run on one problem and measured beside the planner's prediction: the user's own
//! "spatial against frequency cost" (`blurlab blur --compare`). The planner is only as good as
//! its constants on this machine and its error models on this image; this shows both.

use super::direct::compensated;
use super::planner::{Estimate, Plan};
use super::problem::Problem;
use super::registry::EngineKind;
use crate::error::Result;
use std::fmt::Write as _;

/// An engine predicted to take longer than this is not run (each is run `1 + rounds` times):
/// `--engine` runs it alone.
pub const MAX_ENGINE_SECONDS: f64 = 10.0;

/// The exact sum's cost relative to the sparse sum's prediction: a TwoProduct and a TwoSum a
/// term where the sparse sum has one multiply-add (measured 4–5× on the 2-core CI machine; 8
/// leaves room), to skip a reference too slow to wait for.
const REFERENCE_COST: f64 = 8.0;

/// What was measured of one engine.
#[derive(Debug, Clone, PartialEq)]
pub enum Measured {
    /// The engine cannot run this kernel.
    Unsupported,
    /// Not run: its predicted seconds pass [`MAX_ENGINE_SECONDS`].
    Skipped,
    /// Run: the first (cold) run's seconds, the median of the warm runs, and the largest error
    /// against the exact sum relative to the source's peak (`None` when the reference was not
    /// computed).
    Ran {
        /// Seconds of the first run, with its allocations' page faults.
        first: f64,
        /// Median seconds of the warm runs.
        median: f64,
        /// `max |engine − exact| / peak` over every band and output pixel.
        error: Option<f64>,
    },
}

/// One engine: the planner's prediction and what it did.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The planner's prediction (time and error bound).
    pub estimate: Estimate,
    /// What it measured.
    pub measured: Measured,
}

/// Every engine's comparison, the planner's choice and the error it planned for.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparisons {
    /// One row per engine, in the registry's order.
    pub rows: Vec<Comparison>,
    /// The planner's choice.
    pub choice: EngineKind,
    /// The largest error allowed, relative to the peak.
    pub relative_error: f64,
    /// Whether errors were measured against the exact (compensated) sum; it is skipped when
    /// predicted past [`MAX_ENGINE_SECONDS`].
    pub reference: bool,
}

/// Runs every engine the kernel allows on `problem` (once cold, then `rounds` warm runs
/// interleaved across the engines, so a drift in the machine's speed moves them all) and
/// measures each one's error against the compensated exact sum.
pub fn compare(problem: &Problem, plan: &Plan, relative_error: f64, rounds: usize) -> Result<Comparisons> {
    let sparse = plan
        .estimates
        .iter()
        .find(|e| e.engine == EngineKind::SPARSE)
        .map_or(f64::INFINITY, |e| e.time);
    let reference = (sparse * REFERENCE_COST <= MAX_ENGINE_SECONDS).then(|| compensated(problem));
    let peak = problem.norms.peak.max(f64::MIN_POSITIVE);
    let runs = |e: &Estimate| e.supported && e.time <= MAX_ENGINE_SECONDS;
    let mut rows = vec![];
    for e in &plan.estimates {
        let measured = if !e.supported {
            Measured::Unsupported
        } else if !runs(e) {
            Measured::Skipped
        } else {
            let start = std::time::Instant::now();
            let out = e.engine.engine().run(problem)?;
            let first = start.elapsed().as_secs_f64();
            let error = reference
                .as_ref()
                .map(|r| crate::metrics::max_abs_diff_bands(&out, r) / peak);
            Measured::Ran {
                first,
                median: f64::NAN,
                error,
            }
        };
        rows.push(Comparison {
            estimate: e.clone(),
            measured,
        });
    }
    let mut times: Vec<Vec<f64>> = vec![vec![]; rows.len()];
    for _ in 0..rounds.max(1) {
        for (row, t) in rows.iter().zip(times.iter_mut()) {
            if let Measured::Ran { .. } = row.measured {
                let start = std::time::Instant::now();
                row.estimate.engine.engine().run(problem)?;
                t.push(start.elapsed().as_secs_f64());
            }
        }
    }
    for (row, mut t) in rows.iter_mut().zip(times) {
        if let Measured::Ran { median, .. } = &mut row.measured {
            t.sort_by(f64::total_cmp);
            *median = t[t.len() / 2];
        }
    }
    Ok(Comparisons {
        rows,
        choice: plan.choice,
        relative_error,
        reference: reference.is_some(),
    })
}

impl Comparisons {
    /// The engine measured fastest (warm median) among those run that satisfy `within`.
    fn fastest(&self, within: impl Fn(&Comparison, Option<f64>) -> bool) -> Option<(EngineKind, f64)> {
        self.rows
            .iter()
            .filter_map(|r| match r.measured {
                Measured::Ran { median, error, .. } if within(r, error) => Some((r.estimate.engine, median)),
                _ => None,
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The engine measured fastest among those whose error *bound* meets the tolerance: the
    /// planner's candidates, so it is what the planner should have picked had its time
    /// constants been this run's.
    pub fn fastest_within_bound(&self) -> Option<(EngineKind, f64)> {
        self.fastest(|r, _| r.estimate.error <= self.relative_error)
    }

    /// The engine measured fastest among those whose *measured* error on this image met the
    /// tolerance (its bound may not promise it on another image).
    pub fn fastest_measured(&self) -> Option<(EngineKind, f64)> {
        self.fastest(|_, error| error.is_some_and(|e| e <= self.relative_error))
    }

    /// The engines whose measured error passed their own predicted bound (a wrong error model:
    /// worth a report).
    pub fn over_bound(&self) -> Vec<EngineKind> {
        self.rows
            .iter()
            .filter(|r| matches!(r.measured, Measured::Ran { error: Some(e), .. } if e > r.estimate.error))
            .map(|r| r.estimate.engine)
            .collect()
    }

    /// The table `blur --compare` prints, and what it says about the planner's choice.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<14} {:>11}   {:>11}   {:>11}   {:>11}   {}\n",
            "engine", "predicted", "first run", "warm median", "error bound", "measured error"
        );
        let ms = |t: f64| format!("{:.3} ms", t * 1e3);
        for r in &self.rows {
            let name = r.estimate.engine.name();
            let mark = if r.estimate.engine == self.choice {
                "  <- planner's choice"
            } else {
                ""
            };
            let line = match &r.measured {
                Measured::Unsupported => format!(
                    "{name:<14} cannot run this kernel (it is not {})",
                    r.estimate.engine.engine().requirement()
                ),
                Measured::Skipped => format!(
                    "{name:<14} {:>11}   not run: predicted past {MAX_ENGINE_SECONDS} s (run it alone with --engine {name})",
                    ms(r.estimate.time)
                ),
                Measured::Ran { first, median, error } => {
                    let measured = match error {
                        Some(e) if *e > r.estimate.error => format!("{e:.2e} (past its bound)"),
                        Some(e) => format!("{e:.2e}"),
                        None => "not measured".into(),
                    };
                    format!(
                        "{name:<14} {:>11}   {:>11}   {:>11}   {:>11.2e}   {measured}",
                        ms(r.estimate.time),
                        ms(*first),
                        ms(*median),
                        r.estimate.error
                    )
                }
            };
            let _ = writeln!(s, "{line}{mark}");
        }
        let _ = writeln!(
            s,
            "errors: max |engine − exact| ÷ the image's peak; {}",
            if self.reference {
                "the exact sum is a compensated dot product (within ~1e-16 of the peak)"
            } else {
                "not measured: the exact sum was predicted to take past the limit"
            }
        );
        let _ = writeln!(s, "{}", self.verdict());
        s
    }

    /// What the measurements say about the planner's choice: against the fastest engine whose
    /// bound meets the tolerance, and the fastest whose measured error did on this image.
    pub fn verdict(&self) -> String {
        let tol = self.relative_error;
        let chosen_median = self
            .rows
            .iter()
            .find(|r| r.estimate.engine == self.choice)
            .and_then(|r| match r.measured {
                Measured::Ran { median, .. } => Some(median),
                _ => None,
            });
        let mut s = match (self.fastest_within_bound(), chosen_median) {
            (Some((best, t)), Some(_)) if best == self.choice => format!(
                "the planner's choice `{}` was the fastest measured of the engines whose bound meets tolerance {tol:.1e} ({:.3} ms)",
                best.name(),
                t * 1e3
            ),
            (Some((best, t)), Some(c)) => format!(
                "`{}` was the fastest measured of the engines whose bound meets tolerance {tol:.1e}: {:.3} ms, {:.2}× faster than the planner's choice `{}` ({:.3} ms); `blurlab calibrate` refits the planner's time constants to this machine",
                best.name(),
                t * 1e3,
                c / t,
                self.choice.name(),
                c * 1e3
            ),
            (None, _) => format!("no engine run has a bound within tolerance {tol:.1e}"),
            (Some(_), None) => format!("the planner's choice `{}` was not run", self.choice.name()),
        };
        if let (Some((fast, t)), Some((best, tb))) = (self.fastest_measured(), self.fastest_within_bound()) {
            if fast != best && t < tb {
                let _ = write!(
                    s,
                    "\non this image `{}` ({:.3} ms) also stayed within tolerance, but its bound does not promise it on another",
                    fast.name(),
                    t * 1e3
                );
            }
        }
        let over = self.over_bound();
        if !over.is_empty() {
            let names: Vec<&str> = over.iter().map(|e| e.name()).collect();
            let _ = write!(
                s,
                "\npast their own error bound (a wrong error model: please report it): {}",
                names.join(", ")
            );
        }
        s
    }
}
