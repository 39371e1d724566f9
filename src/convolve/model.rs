//! What the cost and error models see of a problem: the machine's time constants, the
//! problem's shape and source norms, and the kernel's facts, with the rounding constants every
//! engine's estimate shares.

use super::kernel::{decompose, rank1, stride, Kernel, Stride};
use crate::error::{Error, Result};
use crate::spectrum::Norms;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Arithmetic of the FFT engines' transforms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// f64 throughout.
    F64,
    /// f32 transforms (input and output converted at the edges).
    F32,
}

impl Precision {
    /// Bytes of one real value.
    pub fn bytes(self) -> usize {
        match self {
            Precision::F64 => 8,
            Precision::F32 => 4,
        }
    }
}

/// Per-engine time constants (seconds per unit of the time model).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Costs {
    /// Fixed cost of any engine.
    pub overhead: f64,
    /// Per output cell and band, any engine (allocating and writing the output).
    pub per_output: f64,
    /// Per output cell and kernel cell summed (`direct` sums every cell, `sparse` the non-zero
    /// ones: they share one inner loop, hence one constant).
    pub direct: f64,
    /// Per cell of each 1D pass.
    pub separable: f64,
    /// Per output cell and run.
    pub running: f64,
    /// Per padded source cell (the running engine's prefix sums).
    pub running_prefix: f64,
    /// Per multiply-add of the lattice engine's `D ⊛ x` or seeds, and per cell it copies out.
    pub lattice: f64,
    /// Per `nm log₂(nm)` of an f64 transform of at most [`SMALL_TRANSFORM`] cells.
    pub fft: f64,
    /// Per `nm log₂(nm)` of an f64 transform of at least [`LARGE_TRANSFORM`] cells: a full-frame
    /// spectrum that no longer fits in the cache costs more per operation (see
    /// [`Costs::full_frame`]).
    pub fft_large: f64,
    /// Per `nm log₂(nm)` of an f32 transform of at most [`SMALL_TRANSFORM`] cells.
    pub fft32: f64,
    /// Per `nm log₂(nm)` of an f32 transform of at least [`LARGE_TRANSFORM`] cells.
    pub fft32_large: f64,
    /// Per `nm log₂(nm)` of an overlap-save tile transform.
    pub overlap_save: f64,
    /// Per `nm log₂(nm)` of an f32 overlap-save tile transform.
    pub overlap_save32: f64,
}

impl Default for Costs {
    /// Constants measured by `blurlab calibrate` on the 2-core development machine
    /// (2026-12-14, after overlap-save, the running engine's blocked prefix sums, the
    /// interleaved calibration and the transform models that count only the rows transformed):
    /// the medians of nine runs. Their spread over the nine, as the largest over the smallest:
    /// `overhead` 1.8, `overlap-save32` 1.5, the rest 1.11–1.34. On this machine an f32
    /// transform of 2304² cost less per `N log₂ N` than one of 576² (`fft32-large` below
    /// `fft32`, in all nine runs). `lattice` came later (2026-12-21, its own constant once the
    /// engine no longer ran a compensated pass), when the machine ran 1.7–3.6× slower: it is
    /// `direct`'s constant times the median of nine calibrations' `lattice / direct`, 1.17
    /// (range 1.00–1.92).
    fn default() -> Self {
        Costs {
            overhead: 4.2e-5,
            per_output: 8.2e-10,
            direct: 9.0e-11,
            separable: 1.12e-10,
            running: 3.2e-10,
            running_prefix: 1.7e-9,
            lattice: 1.05e-10,
            fft: 1.52e-10,
            fft_large: 1.78e-10,
            fft32: 1.11e-10,
            fft32_large: 9.5e-11,
            overlap_save: 1.41e-10,
            overlap_save32: 9.5e-11,
        }
    }
}

/// What a calibration file's key errors add: the keys changed with the engines.
const OLDER: &str = "a file from an older blurlab has other keys: run `blurlab calibrate` again";

impl Costs {
    /// The constants with their calibration-file keys, in file order.
    pub fn entries(&self) -> [(&'static str, f64); 13] {
        [
            ("overhead", self.overhead),
            ("per-output", self.per_output),
            ("direct", self.direct),
            ("separable", self.separable),
            ("running", self.running),
            ("running-prefix", self.running_prefix),
            ("lattice", self.lattice),
            ("fft", self.fft),
            ("fft-large", self.fft_large),
            ("fft32", self.fft32),
            ("fft32-large", self.fft32_large),
            ("overlap-save", self.overlap_save),
            ("overlap-save32", self.overlap_save32),
        ]
    }

    /// Parses a calibration file's text (`source` names it in errors): every one of the thirteen
    /// keys must be present, known, and a finite positive number of seconds. The library never
    /// looks for this file itself; the CLI reads it and hands the result on.
    pub fn parse(text: &str, source: &str) -> Result<Costs> {
        let table: toml::Table = toml::from_str(text).map_err(|e| Error::Parse {
            spec: source.to_string(),
            message: e.message().to_string(),
        })?;
        let keys: Vec<&str> = Costs::default().entries().iter().map(|e| e.0).collect();
        if let Some(unknown) = table.keys().find(|k| !keys.contains(&k.as_str())) {
            return Err(Error::invalid(
                format!("{source}: {unknown}"),
                &table[unknown],
                format!("one of the keys {} ({OLDER})", keys.join(", ")),
            ));
        }
        let mut values = [0.0; 13];
        for (slot, key) in values.iter_mut().zip(&keys) {
            let v = match table.get(*key) {
                Some(toml::Value::Float(x)) => *x,
                Some(toml::Value::Integer(i)) => *i as f64,
                Some(other) => return Err(Error::invalid(format!("{source}: {key}"), other, "a number of seconds")),
                None => {
                    return Err(Error::invalid(
                        format!("{source}: {key}"),
                        "missing",
                        format!("a number of seconds ({OLDER})"),
                    ))
                }
            };
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    format!("{source}: {key}"),
                    v,
                    "a finite positive number of seconds",
                ));
            }
            *slot = v;
        }
        let [overhead, per_output, direct, separable, running, running_prefix, lattice, fft, fft_large, fft32, fft32_large, overlap_save, overlap_save32] =
            values;
        Ok(Costs {
            overhead,
            per_output,
            direct,
            separable,
            running,
            running_prefix,
            lattice,
            fft,
            fft_large,
            fft32,
            fft32_large,
            overlap_save,
            overlap_save32,
        })
    }

    /// Seconds per `N log₂ N` of a full-frame transform of `cells` cells in `precision`: the
    /// small-transform constant up to [`SMALL_TRANSFORM`] cells, the large one from
    /// [`LARGE_TRANSFORM`] on, and in between interpolated linearly in `log₂ N`. One constant
    /// cannot serve both: on this machine a 576² f64 transform's half spectrum (2.7 MB) is near
    /// a core's 2 MB L2 and a 1152² one (10.6 MB) is five times it; the time per `N log₂ N` rose
    /// 1.3–1.7× from 512² to 1024² images and about 1.6× to 2048² (two runs of
    /// `reports/convolution.md`, time against image size), which made the planner take one
    /// full-frame FFT where cache-sized overlap-add tiles (since replaced by overlap-save) were
    /// 10–20 % faster.
    pub fn full_frame(&self, precision: Precision, cells: usize) -> f64 {
        let (small, large) = match precision {
            Precision::F64 => (self.fft, self.fft_large),
            Precision::F32 => (self.fft32, self.fft32_large),
        };
        let lg = |n: usize| (n.max(2) as f64).log2();
        let t = ((lg(cells) - lg(SMALL_TRANSFORM)) / (lg(LARGE_TRANSFORM) - lg(SMALL_TRANSFORM))).clamp(0.0, 1.0);
        small + t * (large - small)
    }

    /// Reads and parses a calibration file (see [`Costs::parse`]).
    pub fn load(path: &Path) -> Result<Costs> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.into(),
            message: e.to_string(),
        })?;
        Costs::parse(&text, &path.display().to_string())
    }
}

/// Cells of the transform `blurlab calibrate` times for the small-transform constants (a 512²
/// band with a radius-8 disc: 576²).
pub const SMALL_TRANSFORM: usize = 576 * 576;

/// Cells of the transform `blurlab calibrate` times for the large-transform constants (a 2048²
/// band with a radius-8 disc: 2304²).
pub const LARGE_TRANSFORM: usize = 2304 * 2304;

/// What the planner knows of a problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Output window `(w, h)`.
    pub out: (usize, usize),
    /// Bands.
    pub bands: usize,
    /// The padded source's norms (largest over the bands).
    pub source: Norms,
}

impl Shape {
    /// A 1×1 single-band problem of peak 1 (for questions that do not depend on the image).
    pub fn unit() -> Shape {
        Shape {
            out: (1, 1),
            bands: 1,
            source: Norms {
                peak: 1.0,
                l1: 1.0,
                l2: 1.0,
            },
        }
    }

    /// Padded source size `(pw, ph)` for a kernel of `(kw, kh)`.
    pub fn padded(&self, kernel: (usize, usize)) -> (usize, usize) {
        (self.out.0 + kernel.0 - 1, self.out.1 + kernel.1 - 1)
    }

    /// Output cells per band.
    pub fn cells(&self) -> f64 {
        (self.out.0 * self.out.1) as f64
    }
}

/// Kernel facts the models need (computed once).
#[derive(Debug, Clone, PartialEq)]
pub struct KernelFacts {
    /// `(kw, kh)`.
    pub size: (usize, usize),
    /// Non-zero weights.
    pub nonzeros: usize,
    /// Rank-1 factors' non-zeros `(row, column)` and L1 residual, if rank 1.
    pub rank1: Option<(usize, usize, f64)>,
    /// Runs and interior deviation, if made of constant runs.
    pub runs: Option<(usize, f64)>,
    /// The difference along a short step, if the kernel repeats along one.
    pub stride: Option<Stride>,
    /// `Σ|w|`.
    pub l1: f64,
    /// `(Σ w²)^½`.
    pub l2: f64,
}

impl KernelFacts {
    /// Analyses a kernel.
    pub fn of(k: &Kernel) -> KernelFacts {
        KernelFacts::with_stride(k, stride(k))
    }

    /// Analyses a kernel whose step is already known (a [`Problem`](super::Problem) finds it
    /// once, for the planner and the lattice engine alike).
    pub fn with_stride(k: &Kernel, stride: Option<Stride>) -> KernelFacts {
        let l1 = k.l1();
        let (c, r, res) = rank1(k);
        let rank = (res <= 1e-12 * l1.max(f64::MIN_POSITIVE)).then(|| {
            (
                r.iter().filter(|x| **x != 0.0).count(),
                c.iter().filter(|x| **x != 0.0).count(),
                res,
            )
        });
        let runs = decompose(k).map(|(runs, _, dev)| (runs.len(), dev));
        KernelFacts {
            size: k.size(),
            nonzeros: k.nonzeros(),
            rank1: rank,
            runs,
            stride,
            l1,
            l2: k.weights.iter().map(|w| w * w).sum::<f64>().sqrt(),
        }
    }
}

/// Unit roundoff of f64.
pub const EPS64: f64 = f64::EPSILON / 2.0;
/// Unit roundoff of f32.
pub const EPS32: f64 = f32::EPSILON as f64 / 2.0;

/// `γ_n = n ε / (1 − n ε)` (Higham's constant for a sum of `n` f64 terms).
pub fn gamma(terms: f64) -> f64 {
    terms * EPS64 / (1.0 - terms * EPS64)
}

/// `N log₂ N` for an `n × m` transform (at least `N`).
pub fn nlogn(n: usize, m: usize) -> f64 {
    (n * m) as f64 * ((n * m) as f64).log2().max(1.0)
}

/// Share of a 2-D real transform's time in its row pass (the rest is the column pass): in a
/// one-thread profile of the FFT engine on 1152², the forward row pass took 6.3–7.1 ms and each
/// column pass about 5 ms, and the inverse row pass over 1024 of the 1152 rows 4.6–5.9 ms.
pub const ROW_SHARE: f64 = 0.55;

/// Transforms' worth of work (one = a whole `n`-row 2-D transform) in one circular convolution
/// on an `n`-row grid whose source has `data` non-zero rows and whose result keeps `kept` rows:
/// the engines transform forward only the rows that hold data and back only the rows kept, and
/// every column both ways.
pub fn convolution_units(n: usize, data: usize, kept: usize) -> f64 {
    let rows = |r: usize| ROW_SHARE * r.min(n) as f64 / n.max(1) as f64;
    2.0 * (1.0 - ROW_SHARE) + rows(data) + rows(kept)
}

/// Transforms' worth of work in a kernel's spectrum on an `n`-row grid: its `kh` rows forward,
/// every column forward.
pub fn spectrum_units(n: usize, kh: usize) -> f64 {
    (1.0 - ROW_SHARE) + ROW_SHARE * kh.min(n) as f64 / n.max(1) as f64
}
