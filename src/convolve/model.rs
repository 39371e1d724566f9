//! What the cost and error models see of a problem: the machine's time constants, the
//! problem's shape and source norms, and the kernel's facts, with the rounding constants every
//! engine's estimate shares.

use super::kernel::{decompose, rank1, stride, Kernel, Stride};
use crate::error::{Error, Result};
use crate::spectrum::Norms;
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

/// One time constant of an engine's cost model: its key in the calibration file, the value
/// shipped with blurlab (seconds per unit of the model), and what one unit is. Each engine
/// declares its own ([`crate::convolve::Engine::constants`]); [`Costs`] holds a value for each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    /// Key in the calibration file (kebab-case).
    pub key: &'static str,
    /// The shipped value, seconds per unit (the median of repeated calibrations on the
    /// development machine; `reports/convolution.md` holds the measurements).
    pub shipped: f64,
    /// What one unit of the model is.
    pub unit: &'static str,
}

/// One problem `blurlab calibrate` times for an engine: the engine run on a `side × side` band
/// of uniform noise with the PSF of `kernel` (a spec). An engine lists as many as it has
/// constants, chosen so that together they tell its constants apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Calibration {
    /// The kernel's spec (`disc:radius=8`).
    pub kernel: &'static str,
    /// The band's side in pixels.
    pub side: usize,
}

/// The fixed cost of running any engine once.
pub const OVERHEAD: Constant = Constant {
    key: "overhead",
    shipped: 4.2e-5,
    unit: "run (fixed cost of any engine)",
};

/// What every engine pays per output cell and band (allocating and writing the output).
pub const PER_OUTPUT: Constant = Constant {
    key: "per-output",
    shipped: 8.2e-10,
    unit: "output cell and band, any engine",
};

/// Most constants a cost model may have (the base two and every engine's).
const CAPACITY: usize = 32;

/// The planner's time constants, one per [`Constant`] that an engine of the registry declares
/// (plus [`OVERHEAD`] and [`PER_OUTPUT`], which every engine pays): keyed by the constant, so
/// that an engine's constants live in its own file and a new engine adds its own without
/// touching this type. [`Costs::default`] holds the shipped values; `blurlab calibrate` measures
/// them on the machine at hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Costs {
    keys: [&'static str; CAPACITY],
    values: [f64; CAPACITY],
    len: usize,
}

/// What a calibration file's key errors add: the keys changed with the engines.
const OLDER: &str = "a file from an older blurlab has other keys: run `blurlab calibrate` again";

impl Costs {
    /// The costs of `constants`, each at its shipped value (a key given twice counts once).
    pub fn shipped(constants: &[Constant]) -> Costs {
        let mut c = Costs {
            keys: [""; CAPACITY],
            values: [0.0; CAPACITY],
            len: 0,
        };
        for k in constants {
            if !c.keys[..c.len].contains(&k.key) {
                assert!(c.len < CAPACITY, "more than {CAPACITY} cost constants");
                (c.keys[c.len], c.values[c.len]) = (k.key, k.shipped);
                c.len += 1;
            }
        }
        c
    }

    /// The value of `constant`. Every constant an engine of the registry declares has one; a
    /// constant none declares is a bug in that engine, not an input error.
    pub fn get(&self, constant: &Constant) -> f64 {
        self.position(constant.key)
            .map(|i| self.values[i])
            .unwrap_or_else(|| panic!("cost constant `{}` is declared by no engine", constant.key))
    }

    /// These costs with `key` set to `value` (a key these costs do not hold is refused).
    pub fn with(mut self, key: &str, value: f64) -> Result<Costs> {
        let i = self
            .position(key)
            .ok_or_else(|| Error::invalid("cost constant", key, self.key_list()))?;
        self.values[i] = value;
        Ok(self)
    }

    /// The constants with their calibration-file keys, in file order.
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        (0..self.len).map(|i| (self.keys[i], self.values[i])).collect()
    }

    /// The fixed cost of any engine.
    pub fn overhead(&self) -> f64 {
        self.get(&OVERHEAD)
    }

    /// What any engine pays per output cell and band.
    pub(crate) fn per_output(&self) -> f64 {
        self.get(&PER_OUTPUT)
    }

    fn position(&self, key: &str) -> Option<usize> {
        self.keys[..self.len].iter().position(|k| *k == key)
    }

    fn key_list(&self) -> String {
        self.keys[..self.len].join(", ")
    }

    /// The calibration file's text: one `key = seconds` line per constant, in file order.
    pub fn to_toml(&self) -> String {
        self.entries().iter().map(|(k, v)| format!("{k} = {v:e}\n")).collect()
    }

    /// Parses a calibration file's text (`source` names it in errors): every key of
    /// [`Costs::default`] must be present, no other key, each a finite positive number of
    /// seconds. The library never looks for this file itself; the CLI reads it and hands the
    /// result on.
    pub fn parse(text: &str, source: &str) -> Result<Costs> {
        let table: toml::Table = toml::from_str(text).map_err(|e| Error::Parse {
            spec: source.to_string(),
            message: e.message().to_string(),
        })?;
        let mut costs = Costs::default();
        if let Some(unknown) = table.keys().find(|k| costs.position(k).is_none()) {
            return Err(Error::invalid(
                format!("{source}: {unknown}"),
                &table[unknown],
                format!("one of the keys {} ({OLDER})", costs.key_list()),
            ));
        }
        for i in 0..costs.len {
            let key = costs.keys[i];
            let v = match table.get(key) {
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
            costs.values[i] = v;
        }
        Ok(costs)
    }

    /// Reads and parses a calibration file (see [`Costs::parse`]).
    pub fn load(path: &Path) -> Result<Costs> {
        crate::io::regular_file("calibration", path, "a readable calibration file")?;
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
    pub(crate) fn with_stride(k: &Kernel, stride: Option<Stride>) -> KernelFacts {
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
pub(crate) fn nlogn(n: usize, m: usize) -> f64 {
    (n * m) as f64 * ((n * m) as f64).log2().max(1.0)
}

/// Share of a 2-D real transform's time in its row pass (the rest is the column pass): in a
/// one-thread profile of the FFT engine on 1152², the forward row pass took 6.3–7.1 ms and each
/// column pass about 5 ms, and the inverse row pass over 1024 of the 1152 rows 4.6–5.9 ms.
pub(crate) const ROW_SHARE: f64 = 0.55;

/// Transforms' worth of work (one = a whole `n`-row 2-D transform) in one circular convolution
/// on an `n`-row grid whose source has `data` non-zero rows and whose result keeps `kept` rows:
/// the engines transform forward only the rows that hold data and back only the rows kept, and
/// every column both ways.
pub(crate) fn convolution_units(n: usize, data: usize, kept: usize) -> f64 {
    let rows = |r: usize| ROW_SHARE * r.min(n) as f64 / n.max(1) as f64;
    2.0 * (1.0 - ROW_SHARE) + rows(data) + rows(kept)
}

/// Transforms' worth of work in a kernel's spectrum on an `n`-row grid: its `kh` rows forward,
/// every column forward.
pub(crate) fn spectrum_units(n: usize, kh: usize) -> f64 {
    (1.0 - ROW_SHARE) + ROW_SHARE * kh.min(n) as f64 / n.max(1) as f64
}
