//! The lab: everything that produces `reports/` besides the command line's own `validate` and
//! `demo` pages, and the baselines that exist only for those reports.
//!
//! - [`report`]: regenerates `reports/` with its index (the `report` program), running the parts
//!   below, the demo's figures (from the command line's crate), the peers script and the fuzzer.
//! - [`convolution`] with [`bench`](mod@bench) and [`planner_grid`]: the convolution engines' crossovers,
//!   growth, the planner against the measured fastest; [`peers_data`]: what `analysis/peers`
//!   compares with SciPy, OpenCV and FFTW; [`roofline`]: the machine's measured arithmetic peak
//!   and memory bandwidth beside each spatial engine's achieved rate.
//! - [`speed_vs_error`] with [`speed_measure`]: the paper's method, the hybrid, accumulation
//!   ([`accumulate`]), a velocity-buffer blur ([`vector_blur`]) and distribution ray tracing
//!   against a high-sample reference and, for the `disc` scene, its [`closed_form`];
//!   [`shading_cost`]: the same on the heavy scenes, with their shading cost swept.
//! - [`sfr_peers`]: the slanted-edge SFR against sfrmat5 and MTF Mapper on the same pictures.
//! - [`sfr_real`]: sfrmat5's captured edges measured by both, and the page that holds them all.
//! - [`stats`]: confidence intervals for figures that come from random samples.

#![warn(missing_docs)]

pub mod stats;

pub mod accumulate;
pub mod closed_form;
pub mod vector_blur;

pub mod bench;
pub mod convolution;
pub mod peers_data;
pub mod planner_grid;
pub mod roofline;

pub mod shading_cost;
pub mod speed_measure;
pub mod speed_vs_error;

pub mod sfr_peers;
pub mod sfr_real;

pub mod report;
