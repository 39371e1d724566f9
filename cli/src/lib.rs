//! What the `blurlab` program shows besides the library's numbers: its charts and colour maps
//! ([`plot`]), the pages and charts of `validate` ([`validate`], and with `--rendered` the
//! rendered-MTF pages: [`rendered_target`] → [`rendered_expected`] → [`rendered`] →
//! [`rendered_curtain`] → [`rendered_page`]), a render's folder ([`run_folder`]) and the paper's
//! figures end to end ([`demo`]), and where the planner's measured constants are kept
//! ([`calibration`]). The binary (`src/bin/blurlab/`) is a thin clap layer over these
//! and the library; the lab (`analysis/`) draws its report charts with [`plot`] too.

#![warn(missing_docs)]

pub mod calibration;
pub mod plot;

pub mod run_folder;
pub mod validate;

pub mod rendered_target;

pub mod rendered_expected;

pub mod rendered;

pub mod rendered_curtain;

pub mod rendered_page;

pub mod demo;
