//! blurlab: renders, models and verifies motion blur, after Potmesil & Chakravarty (1983).
//!
//! The modules follow the pipeline (DESIGN.md): numeric primitives → motion paths and shutters →
//! rasterised PSFs → analytic transfer functions → numeric spectra → validation, plots and files.
//!
//! ```
//! use blurlab::{psf, spec::Model};
//! let model = Model::from_specs(&["uniform:length=10"]).unwrap();
//! let p = psf::build(&model, &psf::Options::default()).unwrap();
//! assert!((p.sum() - 1.0).abs() < 1e-12);
//! assert!((p.centroid()[0] - 5.0).abs() < 1e-12);
//! ```

#![warn(missing_docs)]

pub mod composite;
pub mod convolve;
pub mod demo;
pub mod error;
pub mod exact;
pub mod io;
pub mod mesh;
pub mod motion;
pub mod numeric;
pub mod pipeline;
pub mod plot;
pub mod process;
pub mod progress;
pub mod psf;
pub mod render;
pub mod samples;
pub mod scene;
pub mod shutter;
pub mod spec;
pub mod spectrum;
pub mod texture;
pub mod transfer;
pub mod validate;

pub use error::{Error, Result};
