//! blurlab: renders, models and verifies motion blur, after Potmesil & Chakravarty (1983).
//!
//! # A user's guide
//!
//! Every length is in pixels (`x` right, `y` down, pixel `(i, j)` covering `[i, i+1) × [j, j+1)`),
//! every frequency in cycles per pixel, every time in the exposure's own units. Bad input is an
//! [`Error`] naming the field, the value and what was expected; nothing here panics on input,
//! prints, spawns a process or reads a file it was not given.
//!
//! **A PSF from a spec.** The spec language (`blurlab specs`) names a motion path, a shutter and
//! optics; [`psf::build`] rasterises the model so that each weight is the exact integral of the
//! PSF over its cell (THEORY §2.2).
//!
//! ```
//! use blurlab::psf::{self, Model};
//! let model = Model::from_specs(&["uniform:length=10", "trapezoid:ramp=0.2"])?;
//! let p = psf::build(&model, &psf::Options::default())?;
//! assert!((p.sum() - 1.0).abs() < 1e-12);
//! assert!((p.centroid()[0] - 5.0).abs() < 1e-9);
//! # Ok::<(), blurlab::Error>(())
//! ```
//!
//! **Its transfer function.** [`transfer::Transfer`] is the continuous `H(u, v)` where a closed
//! form exists; [`transfer::grid::GridTransfer`] the pixel-grid transfer function a rasterised
//! PSF's DTFT must equal, with a bound on what its evaluation leaves out (THEORY §3).
//!
//! ```
//! use blurlab::psf::{Model, Options};
//! use blurlab::transfer::{grid::GridTransfer, Transfer};
//! let model = Model::from_specs(&["uniform:length=8"])?;
//! let h = Transfer::for_model(&model).expect("uniform motion has a closed form");
//! // |H| = |sinc(8u)|: the first zero at 1/8 cycles per pixel.
//! assert!(h.eval(0.125, 0.0).norm() < 1e-12);
//! let grid = GridTransfer::for_model(&model, &Options::default())?.expect("a pixel-grid form");
//! let (p, bound) = grid.eval(0.1, 0.0);
//! assert!(p.norm() < 1.0 && bound < 1e-9);
//! # Ok::<(), blurlab::Error>(())
//! ```
//!
//! **An MTF section.** [`spectrum::mtf_section`] samples the continuous `|H|`, the analytic
//! pixel-grid `|P|` and the rasterised PSF's own `|P|` along one direction; the last two agree
//! within the stated bound.
//!
//! ```
//! use blurlab::psf::{Model, Options};
//! let model = Model::from_specs(&["uniform:length=12,angle=30"])?;
//! let (_, rows) = blurlab::spectrum::mtf_section(&model, &Options::default(), 30.0, 64)?;
//! for r in &rows {
//!     let (grid, bound) = (r.grid.unwrap(), r.bound.unwrap());
//!     assert!((r.numeric - grid).abs() <= bound);
//! }
//! # Ok::<(), blurlab::Error>(())
//! ```
//!
//! **A blur with the planner.** [`convolve::convolve_auto`] asks every engine for its predicted
//! time and error and runs the fastest one whose error bound, relative to the image's peak, meets
//! the request; the [`convolve::planner::Plan`] says which and why. Images are
//! [`bands::Bands`] throughout: one or more planes of one size (here one grey plane).
//!
//! ```
//! use blurlab::bands::Bands;
//! use blurlab::convolve::{convolve_auto, planner::Costs, Boundary, Kernel};
//! use blurlab::psf::{self, Model};
//! let p = psf::build(&Model::from_specs(&["uniform:length=9"])?, &psf::Options::default())?;
//! let image = Bands::from(ndarray::Array2::from_shape_fn((64, 64), |(y, x)| ((x / 8 + y / 8) % 2) as f64));
//! let (out, plan) = convolve_auto(&image, &Kernel::from_psf(&p)?, Boundary::Reflect, None, 1e-6, &Costs::default())?;
//! assert_eq!(out[0].dim(), (64, 64));
//! println!("{}", plan.explain());
//! # Ok::<(), blurlab::Error>(())
//! ```
//!
//! **An SFR measurement.** [`sfr::measure`] is the slanted-edge SFR (ISO 12233 e-SFR) of a
//! picture in linear light, with MTF50, MTF10 and the noise interval (THEORY §9).
//!
//! ```
//! use blurlab::sfr::{measure, Roi, SfrOptions};
//! // A 5° edge, area-sampled: each pixel holds the share of it right of the edge.
//! let tan = 5f64.to_radians().tan();
//! let edge = ndarray::Array2::from_shape_fn((64, 64), |(y, x)| {
//!     let at = 32.0 + (y as f64 + 0.5 - 32.0) * tan;
//!     (x as f64 + 1.0 - at).clamp(0.0, 1.0)
//! });
//! let sfr = measure(&edge, Roi::whole(64, 64), SfrOptions::default())?;
//! assert!((sfr.angle_deg - 5.0).abs() < 0.05);
//! assert!(sfr.mtf50().is_some());
//! # Ok::<(), blurlab::Error>(())
//! ```
//!
//! **A kernel check.** [`check::check`] holds a kernel from anywhere against a model's pixel-grid
//! transfer function with the bound a kernel of that model, stored that way, must meet;
//! [`check::fit::fit`] says which motion family it is when it is not (THEORY §3.3).
//!
//! ```
//! use blurlab::check::{check, Storage};
//! use blurlab::psf::{self, Model};
//! let model = Model::from_specs(&["uniform:length=12,angle=30"])?;
//! let kernel = psf::build(&model, &psf::Options::default())?.weights().clone();
//! assert!(check(&kernel, Storage::F64, &model, [0.5, 0.5])?.passed());
//! let other = Model::from_specs(&["uniform:length=13,angle=30"])?;
//! assert!(!check(&kernel, Storage::F64, &other, [0.5, 0.5])?.passed());
//! # Ok::<(), blurlab::Error>(())
//! ```
//!
//! **A render.** [`pipeline::compute`] runs a scene end to end: stage 1 (the typed samples and
//! the instantaneous image), stage 2 (the paper's blur and merge), and on request the
//! distribution-ray-traced reference, the RMSE between them and the hybrid render.
//!
//! ```
//! use blurlab::pipeline::{compute, Options};
//! let mut scene = blurlab::scene::Scene::builtin("disc")?;
//! (scene.camera.width, scene.camera.height) = (48, 36);
//! let (images, summary) = compute(&scene, "disc", &Options { reference: Some(4), ..Options::default() })?;
//! assert_eq!(images.blurred[0].dim(), (36, 48));
//! assert!(summary.rmse_blurred.unwrap() < 0.1);
//! # Ok::<(), blurlab::Error>(())
//! ```
//!
//! # The modules
//!
//! The modules are the paper's pipeline, in floors: a module uses only modules on the floors
//! below it, never one above and never one beside it (`tests/architecture.rs` checks this).
//!
//! | floor | modules | what they own |
//! |---|---|---|
//! | 0 | [`error`] | the one error type |
//! | 1 | [`numeric`], [`geometry`], [`bands`], [`budget`], [`progress`] | primitives: special functions, 3-vectors and rigid transforms, the one image type (equally sized bands), the memory budget, progress bars |
//! | 2 | [`io`], [`metrics`] | files (atomic writes, PNG, EXR, NPY, CSV); image error measures |
//! | 3 | [`psf`], [`chart`] | image-plane paths, shutters, the spec language, rasterised PSFs; the built-in test chart |
//! | 4 | [`transfer`] | analytic and pixel-grid transfer functions (THEORY §2–§3) |
//! | 5 | [`spectrum`], [`sfr`] | FFTs of PSFs and the one derived FFT error model; the slanted-edge SFR measured from pictures (THEORY §9) |
//! | 6 | [`check`] | a kernel from anywhere held against a model, and which model it is (THEORY §3.3) |
//! | 7 | [`convolve`] | convolution engines and the planner |
//! | 8 | [`scene`] | scene files: schema, validation, built-ins, 3-D motion, assets |
//! | 9 | [`render`] | stage 1: camera, tracer, typed samples, layers, the reference |
//! | 10 | [`blur`] | stage 2: regions and kernels per layer, the merge rules |
//! | 11 | [`pipeline`] | one scene end to end: both stages, the reference, the errors |

#![warn(missing_docs)]

pub mod error;

pub mod bands;
pub mod budget;
pub mod geometry;
pub mod numeric;
pub mod progress;

pub mod io;
pub mod metrics;

pub mod chart;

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
