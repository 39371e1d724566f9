//! A focal-plane shutter that travels (THEORY §4.3): a slit crossing the film, at the film or a
//! distance in front of it, and its zero-distance, line-by-line form, the rolling shutter. Each
//! film point is exposed through the scene's shutter delayed by when the slit reaches it; in
//! front of the film, each point of the lens's aperture sees the slit at its own time, so the
//! delay also depends on the aperture point the light comes through.

use crate::error::{finite, positive, Error, Result};
use crate::numeric::disc_share_below;
use serde::{Deserialize, Serialize};

/// Default wavelength for the diffraction cut-off of the paper's (3-16): green light, 550 nm,
/// with scene units in metres.
pub const DEFAULT_WAVELENGTH: f64 = 5.5e-7;

/// Which way the slit (or the rolling shutter's readout) crosses the picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Travel {
    /// From column 0 to the last column.
    Right,
    /// From the last column to column 0.
    Left,
    /// From row 0 (the top) to the last row.
    Down,
    /// From the last row to row 0.
    Up,
}

/// The camera's travelling curtain (`[camera.curtain]`). The scene's `shutter` is the window
/// each film point sees; the curtain delays it across the film.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Curtain {
    /// Which way the slit travels.
    pub direction: Travel,
    /// Time the slit takes to cross the frame from its first to its last pixel edge (a rolling
    /// shutter's readout time), in the exposure's units (> 0).
    pub travel: f64,
    /// Distance of the slit in front of the film, scene units (default 0: at the film). Above
    /// 0 it needs a thin lens (whose converging cone it cuts) and must be less than the lens's
    /// image distance.
    #[serde(default)]
    pub distance: f64,
    /// Whether each pixel row (`down`, `up`) or column (`right`, `left`) is exposed in one
    /// window, timed at its centre, as a CMOS sensor's rolling shutter reads lines (default
    /// false: the window moves continuously across the film). Only at distance 0.
    #[serde(default)]
    pub lines: bool,
    /// Wavelength in scene units, for the paper's diffraction cut-off `d` (default
    /// [`DEFAULT_WAVELENGTH`], metres).
    pub wavelength: Option<f64>,
}

impl Curtain {
    /// Checks every field, given the thin lens's image distance (`None`: a pinhole): finite,
    /// positive, a lens for a distance, the slit between lens and film, lines only at the film.
    pub fn validate(&self, image_distance: Option<f64>) -> Result<()> {
        positive("camera.curtain.travel", self.travel)?;
        finite("camera.curtain.distance", self.distance)?;
        if self.distance < 0.0 {
            return Err(Error::invalid(
                "camera.curtain.distance",
                self.distance,
                "a distance ≥ 0 in front of the film",
            ));
        }
        if let Some(l) = self.wavelength {
            positive("camera.curtain.wavelength", l)?;
        }
        if self.distance > 0.0 {
            if self.lines {
                return Err(Error::invalid(
                    "camera.curtain.lines",
                    "true with a distance",
                    "lines only at distance 0 (a sensor's rows are read on the film itself)",
                ));
            }
            let Some(v) = image_distance else {
                return Err(Error::invalid(
                    "camera.curtain.distance",
                    self.distance,
                    "0 for a pinhole camera (a slit in front of the film cuts a lens's cone; add camera.lens)",
                ));
            };
            if self.distance >= v {
                return Err(Error::invalid(
                    "camera.curtain.distance",
                    self.distance,
                    format!("a distance less than the lens's image distance {v} (the slit lies between lens and film)"),
                ));
            }
        }
        Ok(())
    }
}

/// The thin lens's image distance `v = F z_f / (z_f − F)`: where the film sits.
pub(crate) fn image_distance(focal_length: f64, focus_distance: f64) -> f64 {
    focal_length * focus_distance / (focus_distance - focal_length)
}

/// A curtain resolved against its camera, in pixels: when the window of each image point opens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// The curtain as written.
    pub curtain: Curtain,
    /// Pixels along the travel (the frame's width or height).
    pub extent: f64,
    /// Pixels rendered around the frame on every side (image coordinates include them).
    pub margin: f64,
    /// Pixels along the travel axis by which an aperture point at the unit disc's rim moves
    /// where its ray meets the slit, relative to the chief ray (`R δ / ((v − δ) p)` with `R`
    /// the aperture radius, `v` the image distance and `p` the pixel pitch; 0 at the film).
    pub spread_px: f64,
    /// Pixel pitch on the film, scene units (`None` for a pinhole: no image distance).
    pub pitch: Option<f64>,
}

impl Timing {
    /// Whether the travel runs along rows (`down`, `up`) rather than columns.
    pub fn vertical(&self) -> bool {
        matches!(self.curtain.direction, Travel::Down | Travel::Up)
    }

    /// Time the slit takes to move one pixel.
    pub(crate) fn per_pixel(&self) -> f64 {
        self.curtain.travel / self.extent
    }

    /// The delay of the window at image position `(x, y)` (pixels, margins included) for light
    /// through aperture point `pupil` (on the unit disc, right and up; `None`: the chief ray).
    /// With `lines`, the whole row or column is timed at its centre.
    pub fn delay(&self, x: f64, y: f64, pupil: Option<[f64; 2]>) -> f64 {
        let mut along = if self.vertical() { y } else { x } - self.margin;
        if self.curtain.lines {
            along = along.floor() + 0.5;
        }
        // Image y runs down while the aperture's v runs up; the slit meets the ray from
        // aperture offset P at the chief position minus P·δ/(v − δ).
        if let Some([u, v]) = pupil {
            along -= self.spread_px * if self.vertical() { -v } else { u };
        }
        self.when(along)
    }

    /// When the slit reaches frame coordinate `along` (pixels along the travel's axis).
    fn when(&self, along: f64) -> f64 {
        let fraction = match self.curtain.direction {
            Travel::Right | Travel::Down => along / self.extent,
            Travel::Left | Travel::Up => 1.0 - along / self.extent,
        };
        fraction * self.curtain.travel
    }

    /// The mean chief-ray delay over lines around `centre` (image pixels along the travel,
    /// margins included) symmetric about it: the continuous slit's delay at `centre` (a rolling
    /// shutter's line centres average to it too).
    pub fn band_delay(&self, centre: f64) -> f64 {
        self.when(centre - self.margin)
    }

    /// The delays an image of `size` pixels (margins included) can see: the slit's times at its
    /// outer edges, widened by the aperture's spread.
    pub fn span(&self, size: (usize, usize)) -> (f64, f64) {
        let n = if self.vertical() { size.1 } else { size.0 } as f64;
        let (a, b) = (self.delay(0.0, 0.0, None), self.delay(n, n, None));
        let spread = self.spread_time();
        (a.min(b) - spread, a.max(b) + spread)
    }

    /// Half-width in time of the aperture's spread of a window: `spread_px · travel / extent`.
    pub fn spread_time(&self) -> f64 {
        self.spread_px * self.per_pixel()
    }

    /// The slit's width on the film, pixels: how far it travels in the window's length `window`.
    pub fn slit_width_px(&self, window: f64) -> f64 {
        window / self.per_pixel()
    }

    /// The paper's (3-16) cut-off `d` in cycles per pixel for a window of length `window`: the
    /// diffraction-limited transfer function of the aperture strip the slit leaves open, `w / (λ δ)`
    /// per scene unit on the film times the pitch (THEORY §4.3). `None` at the film (no strip:
    /// `d` is infinite) or for a pinhole.
    pub fn cutoff(&self, window: f64) -> Option<f64> {
        let p = self.pitch?;
        (self.curtain.distance > 0.0).then(|| {
            let w = self.slit_width_px(window) * p;
            let lambda = self.curtain.wavelength.unwrap_or(DEFAULT_WAVELENGTH);
            w / (lambda * self.curtain.distance) * p
        })
    }

    /// The fraction of the cone of light converging on a film point that passes the slit at
    /// time `t`, for a box window `[open, open + length]` at the chief ray's delay `chief`: the
    /// area of a strip crossing a disc (THEORY §4.3), `C((t − chief − open)/ρ) −
    /// C((t − chief − open − length)/ρ)` with `C` the share of a unit disc left of a chord
    /// and `ρ` [`Timing::spread_time`]; a box at the film.
    pub fn box_transmittance(&self, t: f64, chief: f64, open: f64, length: f64) -> f64 {
        let rho = self.spread_time();
        let (a, b) = (t - chief - open, t - chief - open - length);
        if rho == 0.0 {
            return f64::from(a >= 0.0 && b <= 0.0);
        }
        disc_share_below(a / rho) - disc_share_below(b / rho)
    }
}
