//! Argument helpers shared by the subcommands: the rasterisation options, `--engine`, and
//! output-extension checks.

use blurlab::convolve::EngineKind;
use blurlab::error::{Error, Result};
use blurlab::psf::{Model, Options};
use clap::Args;
use std::path::Path;

/// `--engine`: `auto` (`None`: the planner's choice) or an engine.
#[derive(Clone, Copy)]
pub struct EngineChoice(pub Option<EngineKind>);

/// Parses `--engine`: `auto` or an engine's name from the registry.
pub fn parse_engine(s: &str) -> std::result::Result<EngineChoice, String> {
    if s == "auto" {
        return Ok(EngineChoice(None));
    }
    EngineKind::from_name(s).map(|e| EngineChoice(Some(e))).ok_or_else(|| {
        let names: Vec<&str> = EngineKind::all().iter().map(|e| e.name()).collect();
        format!("expected `auto` or one of {}", names.join(", "))
    })
}

/// Parses `--boundary`: a rule by its name (`zero`, `clamp`, `reflect`, `wrap`).
pub fn parse_boundary(s: &str) -> std::result::Result<blurlab::convolve::Boundary, String> {
    s.parse().map_err(|_| {
        let names: Vec<&str> = blurlab::convolve::Boundary::ALL.iter().map(|b| b.name()).collect();
        format!("expected one of {}", names.join(", "))
    })
}

/// `--origin x,y`: the sub-pixel position of displacement zero, each in [0, 1).
pub fn parse_origin(text: &str) -> Result<[f64; 2]> {
    let bad = || Error::invalid("origin", text, "two numbers \"x,y\" in [0, 1)");
    let parts: Vec<&str> = text.split(',').collect();
    let [x, y] = parts.as_slice() else { return Err(bad()) };
    let phase = [
        x.trim().parse::<f64>().map_err(|_| bad())?,
        y.trim().parse::<f64>().map_err(|_| bad())?,
    ];
    Options {
        phase,
        ..Options::default()
    }
    .validate()?;
    Ok(phase)
}

#[derive(Args, Clone)]
pub struct RasterArgs {
    /// Sub-pixel position of displacement zero, "x,y" in [0, 1).
    #[arg(long, default_value = "0.5,0.5", allow_hyphen_values = true)]
    origin: String,
    /// Grid cells per pixel.
    #[arg(long, default_value_t = 1)]
    supersample: u32,
    /// Largest PSF extent in pixels.
    #[arg(long, default_value_t = 4096)]
    max_extent: usize,
    /// Reference time: displacement is measured from the path's position then (default: exposure start).
    #[arg(long, allow_hyphen_values = true)]
    pub reference: Option<f64>,
}

impl RasterArgs {
    pub fn options(&self) -> Result<Options> {
        let o = Options {
            phase: parse_origin(&self.origin)?,
            supersample: self.supersample,
            max_extent: self.max_extent,
        };
        o.validate()?;
        Ok(o)
    }

    pub fn model(&self, specs: &[String]) -> Result<Model> {
        let mut m = Model::from_specs(specs)?;
        m.reference = self.reference;
        Ok(m)
    }
}

/// The lower-case extension of `path` if it is one of `allowed`, else an error naming `field`.
pub fn extension(field: &str, path: &Path, allowed: &[&str]) -> Result<String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if allowed.contains(&ext.as_str()) {
        return Ok(ext);
    }
    let list: Vec<String> = allowed.iter().map(|e| format!(".{e}")).collect();
    let names = match list.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => list.join(""),
    };
    Err(Error::invalid(
        field,
        path.display(),
        format!("a file ending in {names}"),
    ))
}
