//! The spec language shared by the CLI and (later) scene files.
//!
//! A PSF model is a list of components: at most one motion path, one shutter, one defocus disc
//! and one focal-plane shutter. Each component is written either as TOML inline-table syntax,
//! `{kind = "uniform", length = 10, angle = 30}`, or in the shorthand `uniform:length=10,angle=30`
//! whose values are TOML values (`points=[[0,0,0],[1,5,0]]`, `paths=[{kind="still"}]`). Both parse
//! into the same serde types ([`PathSpec`], [`ShutterSpec`], [`DiscSpec`], [`FocalPlaneSpec`]),
//! which reject unknown keys and name the key in their errors.

use super::disc::DiscSpec;
use super::focal_plane::FocalPlaneSpec;
use super::gauss::GaussSpec;
use super::path::PathSpec;
use super::shutter::ShutterSpec;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Component kinds that are motion paths.
pub const PATH_KINDS: &[&str] = &[
    "still",
    "uniform",
    "accel",
    "harmonic",
    "keyframes",
    "spline",
    "arc",
    "sum",
];
/// Component kinds that are shutters.
pub const SHUTTER_KINDS: &[&str] = &["box", "trapezoid", "multi", "table", "between-lens"];

/// A complete PSF model: motion ⊛ defocus ⊛ focal-plane shutter, over a shutter's exposure.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Model {
    /// Image-plane motion (none: no motion blur).
    pub motion: Option<PathSpec>,
    /// Shutter (default: box over `[0, 1]`).
    pub shutter: Option<ShutterSpec>,
    /// Defocus disc.
    pub disc: Option<DiscSpec>,
    /// Gaussian blur (a lens's residual blur, a sensor's diffusion).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gauss: Option<GaussSpec>,
    /// Focal-plane shutter transfer function.
    pub focal_plane: Option<FocalPlaneSpec>,
    /// The instant the stationary image shows; displacement is measured from `p(reference)`
    /// (default: the exposure's start).
    pub reference: Option<f64>,
}

/// Splits `s` at commas outside brackets, braces and quotes.
fn split_top_level(s: &str) -> Vec<&str> {
    let (mut depth, mut quote, mut start) = (0i32, None::<char>, 0usize);
    let mut parts = vec![];
    for (i, ch) in s.char_indices() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"') | (None, '\'') => quote = Some(ch),
            (None, '[') | (None, '{') => depth += 1,
            (None, ']') | (None, '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts.into_iter().map(str::trim).filter(|p| !p.is_empty()).collect()
}

/// How a spec in TOML inline-table syntax starts.
const INLINE_TABLE: char = '{';

/// What is wrong with `value` of `key`, in the user's terms: TOML's own message (`expected
/// newline, \`#\``) says nothing to someone who wrote `angle=30deg`, so a number followed by a
/// unit, or a bare word, is named as such.
fn value_error(key: &str, value: &str, toml: &str) -> String {
    let number_end = value
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE_".contains(c)))
        .unwrap_or(value.len());
    let (number, unit) = value.split_at(number_end);
    if !number.is_empty() && number.parse::<f64>().is_ok() && !unit.trim().is_empty() {
        return format!(
            "value of `{key}`: `{value}` is a number with a unit (`{}`); write the number alone: lengths are in pixels, angles in degrees, times in exposure units (`{key}={number}`)",
            unit.trim()
        );
    }
    if value.is_empty() {
        return format!("value of `{key}` is missing (`{key}=NUMBER`)");
    }
    if value.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return format!("value of `{key}`: `{value}` is neither a number nor a quoted string");
    }
    format!("value of `{key}`: `{value}`: {toml}")
}

/// Parses one component spec into a TOML table with a `kind` key.
pub(crate) fn parse_table(spec: &str) -> Result<toml::Table> {
    let err = |message: String| Error::Parse {
        spec: spec.to_string(),
        message,
    };
    let trimmed = spec.trim();
    if trimmed.starts_with(INLINE_TABLE) {
        let doc = format!("v = {trimmed}");
        let t: toml::Table = toml::from_str(&doc).map_err(|e| err(e.message().to_string()))?;
        return match t.get("v") {
            Some(toml::Value::Table(t)) => Ok(t.clone()),
            _ => Err(err("expected an inline table".into())),
        };
    }
    let (kind, rest) = match trimmed.split_once(':') {
        Some((k, r)) => (k.trim(), r),
        None => (trimmed, ""),
    };
    if kind.is_empty() || !kind.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(err(format!("`{kind}` is not a component kind")));
    }
    let mut table = toml::Table::new();
    table.insert("kind".into(), toml::Value::String(kind.to_string()));
    for part in split_top_level(rest) {
        let (key, value) = part
            .split_once('=')
            .ok_or_else(|| err(format!("`{part}` is not key=value")))?;
        let key = key.trim();
        let doc = format!("v = {}", value.trim());
        let v: toml::Table = toml::from_str(&doc).map_err(|e| err(value_error(key, value.trim(), e.message())))?;
        if table.insert(key.to_string(), v["v"].clone()).is_some() {
            return Err(err(format!("key `{key}` given twice")));
        }
    }
    Ok(table)
}

fn from_table<T: serde::de::DeserializeOwned>(spec: &str, table: toml::Table) -> Result<T> {
    toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| Error::Parse {
            spec: spec.to_string(),
            message: e.message().to_string(),
        })
}

/// A slit at the film travelling at `speed` pixels per unit time toward `angle` degrees
/// (default 0), seen by the spec's one moving point (THEORY §4.3).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
struct CurtainSpec {
    speed: f64,
    angle: Option<f64>,
}

impl CurtainSpec {
    /// A point moving at `v` reaches film point `r(t)` when the slit does iff `s(t − u·r(t)/V)`:
    /// for uniform motion that is the shutter mapped by `α = 1 − u·v/V` in time, so the trace is
    /// `1/α` as long (and as exposed). Other paths, and a slit the point outruns, are refused.
    fn apply(self, m: &mut Model, spec: &str) -> Result<()> {
        let speed = crate::error::positive("curtain.speed", self.speed)?;
        let angle = crate::error::finite("curtain.angle", self.angle.unwrap_or(0.0))?.to_radians();
        let Some(motion @ PathSpec::Uniform { .. }) = &m.motion else {
            return Err(Error::invalid(
                "curtain",
                spec,
                "a uniform motion path with it (a curtain maps the window affinely only for uniform motion)",
            ));
        };
        let crate::psf::Path::Polynomial { v0, .. } = motion.compile("motion")? else {
            unreachable!("a uniform path compiles to a polynomial")
        };
        let alpha = 1.0 - (angle.cos() * v0[0] + angle.sin() * v0[1]) / speed;
        if alpha <= 1e-9 {
            return Err(Error::invalid(
                "curtain.speed",
                speed,
                "a slit faster than the motion along it (slower, the point rides the slit and its trace has no end)",
            ));
        }
        let shutter = m.shutter.clone().unwrap_or_default();
        let t_ref = m.reference.unwrap_or(shutter.compile("shutter")?.window().0);
        m.shutter = Some(shutter.time_mapped(alpha, (1.0 - alpha) * t_ref));
        m.reference = Some(t_ref);
        Ok(())
    }
}

impl Model {
    /// Builds a model from component specs (each at most once).
    pub fn from_specs<S: AsRef<str>>(specs: &[S]) -> Result<Model> {
        let mut m = Model::default();
        let mut curtain = None;
        for spec in specs {
            let spec = spec.as_ref();
            let table = parse_table(spec)?;
            let kind = match table.get("kind") {
                Some(toml::Value::String(k)) => k.clone(),
                _ => {
                    return Err(Error::Parse {
                        spec: spec.into(),
                        message: "missing `kind`".into(),
                    })
                }
            };
            let twice = |what: &str| Error::Parse {
                spec: spec.into(),
                message: format!("a second {what} (give at most one)"),
            };
            if PATH_KINDS.contains(&kind.as_str()) {
                if m.motion.is_some() {
                    return Err(twice("motion path"));
                }
                m.motion = Some(from_table(spec, table)?);
            } else if SHUTTER_KINDS.contains(&kind.as_str()) {
                if m.shutter.is_some() {
                    return Err(twice("shutter"));
                }
                m.shutter = Some(from_table(spec, table)?);
            } else if kind == "disc" {
                if m.disc.is_some() {
                    return Err(twice("disc"));
                }
                let mut t = table;
                t.remove("kind");
                m.disc = Some(from_table(spec, t)?);
            } else if kind == "gauss" {
                if m.gauss.is_some() {
                    return Err(twice("gauss"));
                }
                let mut t = table;
                t.remove("kind");
                m.gauss = Some(from_table(spec, t)?);
            } else if kind == "focal-plane" {
                if m.focal_plane.is_some() {
                    return Err(twice("focal-plane shutter"));
                }
                let mut t = table;
                t.remove("kind");
                m.focal_plane = Some(from_table(spec, t)?);
            } else if kind == "curtain" {
                if curtain.is_some() {
                    return Err(twice("curtain"));
                }
                let mut t = table;
                t.remove("kind");
                curtain = Some((spec.to_string(), from_table::<CurtainSpec>(spec, t)?));
            } else {
                return Err(Error::Parse {
                    spec: spec.into(),
                    message: format!(
                        "unknown kind `{kind}`; expected a path ({}), a shutter ({}), `disc`, `gauss`, `focal-plane` or `curtain`",
                        PATH_KINDS.join(", "),
                        SHUTTER_KINDS.join(", ")
                    ),
                });
            }
        }
        if let Some((spec, c)) = curtain {
            c.apply(&mut m, &spec)?;
        }
        Ok(m)
    }

    /// A model from a motion path spec and an optional shutter spec, each checked to be of its
    /// class (so `--motion disc:radius=3` is refused, naming the field).
    pub fn from_motion(motion: &str, shutter: Option<&str>) -> Result<Model> {
        let kind_of = |spec: &str| -> Result<String> {
            Ok(parse_table(spec)?
                .get("kind")
                .and_then(|k| k.as_str())
                .unwrap_or("")
                .to_string())
        };
        let k = kind_of(motion)?;
        if !PATH_KINDS.contains(&k.as_str()) {
            return Err(Error::invalid(
                "motion",
                motion,
                format!("a motion path ({})", PATH_KINDS.join(", ")),
            ));
        }
        let mut specs = vec![motion];
        if let Some(s) = shutter {
            let k = kind_of(s)?;
            if !SHUTTER_KINDS.contains(&k.as_str()) {
                return Err(Error::invalid(
                    "shutter",
                    s,
                    format!("a shutter ({})", SHUTTER_KINDS.join(", ")),
                ));
            }
            specs.push(s);
        }
        Model::from_specs(&specs)
    }

    /// The motion's direction in degrees from +x toward +y, where the spec names one (else 0):
    /// the direction an MTF section is taken along by default.
    pub fn motion_direction(&self) -> f64 {
        match &self.motion {
            Some(PathSpec::Uniform { vector: Some(v), .. }) => v[1].atan2(v[0]).to_degrees(),
            Some(PathSpec::Uniform { angle, .. })
            | Some(PathSpec::Accel { angle, .. })
            | Some(PathSpec::Harmonic { angle, .. }) => angle.unwrap_or(0.0),
            _ => 0.0,
        }
    }

    /// The model in the spec language, components separated by spaces (what `--model` or `psf`
    /// takes back, and a plot's title).
    pub fn describe(&self) -> String {
        let mut parts = vec![];
        if let Some(p) = &self.motion {
            parts.push(toml::Value::try_from(p).map(|v| inline(&v)).unwrap_or_default());
        }
        if let Some(s) = &self.shutter {
            parts.push(toml::Value::try_from(s).map(|v| inline(&v)).unwrap_or_default());
        }
        if let Some(d) = &self.disc {
            parts.push(format!("disc:radius={}", tidy(d.radius)));
        }
        if let Some(g) = &self.gauss {
            parts.push(format!("gauss:sigma={}", tidy(g.sigma)));
        }
        if let Some(f) = &self.focal_plane {
            let w = f
                .half_width
                .map_or(String::new(), |w| format!(",half-width={}", tidy(w)));
            parts.push(format!("focal-plane:cutoff={}{w}", tidy(f.cutoff)));
        }
        if parts.is_empty() {
            "still".into()
        } else {
            parts.join(" ")
        }
    }
}

/// `x` rounded to 12 significant digits and written as briefly as that value allows: a fitted
/// 11.999999999999998 reads `12` (the change, ≤ 5·10⁻¹³ relative, is far inside any bound a
/// spec is checked against).
fn tidy(x: f64) -> String {
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    format!("{rounded}")
}

/// Renders a TOML value in the shorthand `kind:key=value,…` form.
fn inline(v: &toml::Value) -> String {
    match v {
        toml::Value::Table(t) => {
            let kind = t.get("kind").and_then(|k| k.as_str()).unwrap_or("?");
            let rest: Vec<String> = t
                .iter()
                .filter(|(k, _)| *k != "kind")
                .map(|(k, v)| match v {
                    toml::Value::Float(f) => format!("{k}={}", tidy(*f)),
                    _ => format!("{k}={v}"),
                })
                .collect();
            if rest.is_empty() {
                kind.to_string()
            } else {
                format!("{kind}:{}", rest.join(","))
            }
        }
        other => other.to_string(),
    }
}

impl Model {
    /// The model split into the factors that `psf::build` rasterises separately and cascades:
    /// motion over the shutter (with the disc when the shutter has blades), disc, Gaussian, focal
    /// plane.
    pub fn components(&self) -> Vec<Model> {
        let blades = matches!(self.shutter, Some(ShutterSpec::BetweenLens { .. }));
        let mut out = vec![];
        if self.motion.is_some() || (blades && self.disc.is_some()) {
            out.push(Model {
                motion: self.motion.clone(),
                shutter: self.shutter.clone(),
                disc: if blades { self.disc.clone() } else { None },
                gauss: None,
                focal_plane: None,
                reference: self.reference,
            });
        }
        if let (Some(d), false) = (&self.disc, blades) {
            out.push(Model {
                disc: Some(d.clone()),
                ..Model::default()
            });
        }
        if let Some(g) = &self.gauss {
            out.push(Model {
                gauss: Some(g.clone()),
                ..Model::default()
            });
        }
        if let Some(f) = &self.focal_plane {
            out.push(Model {
                focal_plane: Some(f.clone()),
                ..Model::default()
            });
        }
        if out.is_empty() {
            out.push(self.clone());
        }
        out
    }
}

/// The spec language's reference, printed by `blurlab specs`.
pub const HELP: &str = r#"Component specs: KIND[:key=value,...] (values are TOML) or a TOML inline table {kind = "...", ...}.
Times are in the exposure's units, lengths in pixels, angles in degrees from +x toward +y (y down).

Motion paths (at most one):
  still
  uniform:length=L[,angle=A]          L px per time unit along A (or vector=[vx,vy])
  accel:length=L[,velocity=V,angle=A] p = dir (V t + L t^2)  (or acceleration=a: p = dir (V t + a t^2/2))
  harmonic:amplitude=A,period=P[,phase=DEG,angle=A]   p = dir A sin(2 pi t/P + phase)
  keyframes:points=[[t,x,y],...]      piecewise linear, t strictly increasing
  spline:points=[[t,x,y],...]         monotone C1 cubic (stop-and-go safe)
  arc:radius=R,sweep=DEG[,start=DEG]  circle, sweep degrees per time unit
  sum:paths=[{kind="uniform",length=5},{kind="harmonic",amplitude=1,period=0.1}]

Shutters (at most one; default box over [0, 1]):
  box[:start=T0,length=T]
  trapezoid:ramp=R[,start=T0,length=T]        or open=Ro,close=Rc
  multi:count=K,period=D,open=TAU[,start=T0]  K openings of TAU every D
  table:points=[[t,s],...]                    piecewise-linear transmittance in [0, 1]
  between-lens:open=Ro,close=Rc[,start=T0,length=T]   blades: s = c(t)^2, disc radius scales with c(t)

Optics (at most one each):
  disc:radius=R                         defocus disc, exact overlap areas
  gauss:sigma=S                         isotropic Gaussian of S px, exact cell integrals (erf), H = exp(-2 pi^2 S^2 |f|^2)
  focal-plane:cutoff=D[,half-width=W]   H(u) = max(0, 1-|u|/D), D in cycles per pixel; PSF D sinc^2(D x) truncated at |x| <= W px (default 256)
  curtain:speed=V[,angle=A]             a slit at the film travelling V px per time unit toward A (default 0): with
                                        uniform motion v the window is stretched in time by 1/(1 - v.u/V) (THEORY §4.3)

Examples:
  blurlab psf uniform:length=20,angle=30 --out psf.npy
  blurlab psf accel:length=40 multi:count=5,period=0.4,open=0.2 --out psf.png
  blurlab mtf harmonic:amplitude=8,period=0.25 --out mtf.png --csv mtf.csv
"#;
