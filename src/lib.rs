//! blurlab: renders, models and verifies motion blur, after Potmesil & Chakravarty (1983).
//!
//! The modules are the paper's pipeline, in floors: a module uses only modules on the floors
//! above it, never one below and never one beside it (`tests/architecture.rs` checks this).
//!
//! | floor | modules | what they own |
//! |---|---|---|
//! | 0 | [`error`] | the one error type |
//! | 1 | [`numeric`], [`geometry`], [`metrics`], [`budget`], [`progress`] | primitives: special functions, 3-vectors and rigid transforms, image error measures, the memory budget, progress bars |
//! | 2 | [`io`] | files (atomic writes, PNG, EXR, NPY, CSV), on plain arrays |
//! | 3 | [`psf`] | image-plane paths, shutters, the spec language, rasterised PSFs |
//! | 4 | [`transfer`] | analytic and pixel-grid transfer functions (THEORY §2–§3) |
//! | 5 | [`spectrum`], [`sfr`] | FFTs of PSFs and the one derived FFT error model; the slanted-edge SFR measured from pictures (THEORY §9) |
//! | 6 | [`check`] | a kernel from anywhere held against a model, and which model it is (THEORY §3.3) |
//! | 7 | [`convolve`] | convolution engines and the planner |
//! | 8 | [`scene`] | scene files: schema, validation, built-ins, 3-D motion, assets |
//! | 9 | [`render`] | stage 1: camera, tracer, typed samples, layers, the reference |
//! | 10 | [`blur`] | stage 2: regions and kernels per layer, the merge rules |
//! | 11 | [`pipeline`] | one scene end to end: both stages, the reference, the errors |
//!
//! ```
//! use blurlab::psf::{self, Model};
//! let model = Model::from_specs(&["uniform:length=10"]).unwrap();
//! let p = psf::build(&model, &psf::Options::default()).unwrap();
//! assert!((p.sum() - 1.0).abs() < 1e-12);
//! assert!((p.centroid()[0] - 5.0).abs() < 1e-12);
//! ```

#![warn(missing_docs)]

pub mod error;

pub mod budget;
pub mod geometry;
pub mod metrics;
pub mod numeric;
pub mod progress;

pub mod io;

pub mod psf;

pub mod transfer;

pub mod sfr;
pub mod spectrum;

pub mod check;

pub mod convolve;

pub mod scene;

pub mod render;

pub mod blur;

pub mod pipeline;

pub use error::{Error, Result};
