//! One convolution problem as every engine receives it: the bands, the kernel, the boundary
//! rule, the region of interest, and the padded source window built once, so boundary handling
//! and regions of interest cannot differ between engines.

use super::kernel::{stride, Kernel, Stride};
use crate::bands::Bands;
use crate::error::{Error, Result};
use crate::spectrum::Norms;
use ndarray::{s, Array2};
use serde::{Deserialize, Serialize};

impl std::str::FromStr for Boundary {
    type Err = Error;

    /// A rule by its [`Boundary::name`].
    fn from_str(s: &str) -> Result<Boundary> {
        Boundary::ALL.into_iter().find(|b| b.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Boundary::ALL.iter().map(|b| b.name()).collect();
            Error::invalid("boundary", s, names.join(", "))
        })
    }
}

/// What lies past the image's edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// Zeros (the default): energy that leaves the image is lost, nothing comes in. Right for
    /// the paper's per-object layers, which are zero outside the object.
    #[default]
    Zero,
    /// The nearest edge pixel repeated.
    Clamp,
    /// Mirror about the edge, edge pixel repeated (`… b a | a b c … x y | y x …`, SciPy's
    /// `reflect`, half-sample symmetric).
    Reflect,
    /// Periodic.
    Wrap,
}

impl Boundary {
    /// Every rule, in the order the command line lists them.
    pub const ALL: [Boundary; 4] = [Boundary::Zero, Boundary::Clamp, Boundary::Reflect, Boundary::Wrap];

    /// The rule's name on the command line and in files (`zero`, `clamp`, `reflect`, `wrap`).
    pub fn name(self) -> &'static str {
        match self {
            Boundary::Zero => "zero",
            Boundary::Clamp => "clamp",
            Boundary::Reflect => "reflect",
            Boundary::Wrap => "wrap",
        }
    }

    /// Maps index `i` (any integer) into `0..n`, or `None` for zero padding.
    pub fn map(self, i: i64, n: usize) -> Option<usize> {
        let n = n as i64;
        if (0..n).contains(&i) {
            return Some(i as usize);
        }
        match self {
            Boundary::Zero => None,
            Boundary::Clamp => Some(i.clamp(0, n - 1) as usize),
            Boundary::Wrap => Some(i.rem_euclid(n) as usize),
            Boundary::Reflect => {
                let p = i.rem_euclid(2 * n);
                Some(if p < n { p } else { 2 * n - 1 - p } as usize)
            }
        }
    }
}

/// A rectangle of pixels `[x0, x0 + w) × [y0, y0 + h)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x0: usize,
    /// Top row.
    pub y0: usize,
    /// Width.
    pub w: usize,
    /// Height.
    pub h: usize,
}

/// One convolution problem: bands, kernel, boundary, output window, and the padded source.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The kernel.
    pub kernel: Kernel,
    /// Output window in image coordinates.
    pub out: Rect,
    /// Image size `(width, height)`.
    pub image: (usize, usize),
    /// Per band, the source window `(out.h + kh − 1) × (out.w + kw − 1)`: the output window grown
    /// by the kernel, filled by the boundary rule and the region of interest.
    pub padded: Bands,
    /// The padded source's norms (largest over the bands): its peak `max |x|` scales every
    /// engine's relative error, its L1 and L2 norms enter the FFT error bound.
    pub norms: Norms,
    /// The kernel's non-zero cells and its step, found once on first use: an engine run again
    /// on the same problem (a benchmark, the planner's timing) does not search the kernel
    /// again.
    structure: Structure,
}

/// What [`Problem`] finds in its kernel on first use.
#[derive(Debug, Clone, Default)]
struct Structure {
    nonzeros: std::sync::OnceLock<Vec<(usize, usize, f64)>>,
    stride: std::sync::OnceLock<Option<Stride>>,
}

impl Problem {
    /// Sets up a problem. `roi`: only this part of the input is blurred (zero elsewhere); with
    /// zero boundaries the output window shrinks to the ROI grown by the kernel's support.
    pub fn new(bands: &Bands, kernel: Kernel, boundary: Boundary, roi: Option<Rect>) -> Result<Problem> {
        Problem::clipped(bands, kernel, boundary, roi, None)
    }

    /// [`Problem::new`] whose output window is also cut to `clip` (image coordinates): only
    /// those pixels are computed, the rest of the assembled image is zero. Stage 2 asks this of a
    /// curtain's band, which keeps a few lines of a job's output (it had computed the job's whole
    /// window per band and discarded all but its lines).
    pub(crate) fn clipped(
        bands: &Bands,
        kernel: Kernel,
        boundary: Boundary,
        roi: Option<Rect>,
        clip: Option<Rect>,
    ) -> Result<Problem> {
        let (h, w) = bands.dim();
        if h == 0 || w == 0 {
            return Err(Error::invalid("image", format!("{w}×{h}"), "a non-empty image"));
        }
        for (b, band) in bands.iter().enumerate() {
            if let Some(v) = band.iter().find(|v| !v.is_finite()) {
                return Err(Error::invalid(format!("band[{b}]"), v, "finite pixel values"));
            }
        }
        let (kw, kh) = kernel.size();
        let (ax, ay) = (kernel.anchor.0 as i64, kernel.anchor.1 as i64);
        let roi = roi.unwrap_or(Rect { x0: 0, y0: 0, w, h });
        if roi.w == 0 || roi.h == 0 || roi.x0 + roi.w > w || roi.y0 + roi.h > h {
            return Err(Error::invalid(
                "roi",
                format!("{roi:?}"),
                format!("a non-empty rectangle inside the {w}×{h} image"),
            ));
        }
        let full = roi == Rect { x0: 0, y0: 0, w, h };
        let out = output_window(roi, &kernel, boundary, (w, h), clip);
        let (pw, ph) = (out.w + kw - 1, out.h + kh - 1);
        // Every band's window is held at once: checked before any is made.
        crate::budget::check(
            "kernel",
            format!("{kw}×{kh} cells over {} bands of {w}×{h}", bands.len()),
            (bands.len() * pw * ph) as f64 * 8.0,
        )?;
        // pad(py, px) = src(out.y0 + py − (kh − 1 − ay), out.x0 + px − (kw − 1 − ax)).
        let (oy, ox) = (
            out.y0 as i64 - (kh as i64 - 1 - ay),
            out.x0 as i64 - (kw as i64 - 1 - ax),
        );
        let xs: Vec<Option<usize>> = (0..pw).map(|px| boundary.map(ox + px as i64, w)).collect();
        let inside =
            |y: usize, x: usize| full || (x >= roi.x0 && x < roi.x0 + roi.w && y >= roi.y0 && y < roi.y0 + roi.h);
        // The source's norms (largest over the bands), gathered while the window is filled:
        // per row in parallel, combined in row order (so they do not depend on the threads).
        let mut norms = Norms {
            peak: 0.0,
            l1: 0.0,
            l2: 0.0,
        };
        let padded = bands.map(|band| {
            use rayon::prelude::*;
            let mut p = Array2::zeros((ph, pw));
            let sums: Vec<(f64, f64, f64)> = p
                .axis_iter_mut(ndarray::Axis(0))
                .into_par_iter()
                .enumerate()
                .map(|(py, mut row)| {
                    let (mut peak, mut l1, mut l2) = (0.0f64, 0.0f64, 0.0f64);
                    let Some(y) = boundary.map(oy + py as i64, h) else {
                        return (peak, l1, l2);
                    };
                    let src = band.row(y);
                    for (dst, x) in row.iter_mut().zip(&xs) {
                        if let Some(x) = *x {
                            if inside(y, x) {
                                let v = src[x];
                                *dst = v;
                                peak = peak.max(v.abs());
                                l1 += v.abs();
                                l2 += v * v;
                            }
                        }
                    }
                    (peak, l1, l2)
                })
                .collect();
            let (peak, l1, l2) = sums
                .iter()
                .fold((0.0f64, 0.0, 0.0), |a, r| (a.0.max(r.0), a.1 + r.1, a.2 + r.2));
            norms.peak = norms.peak.max(peak);
            norms.l1 = norms.l1.max(l1);
            norms.l2 = norms.l2.max(l2.sqrt());
            p
        });
        Ok(Problem {
            kernel,
            out,
            image: (w, h),
            padded,
            norms,
            structure: Structure::default(),
        })
    }

    /// The kernel's non-zero cells ([`Kernel::nonzero_cells`]), found once.
    pub fn nonzero_cells(&self) -> &[(usize, usize, f64)] {
        self.structure.nonzeros.get_or_init(|| self.kernel.nonzero_cells())
    }

    /// The kernel's step ([`stride`]), found once.
    pub fn stride(&self) -> Option<&Stride> {
        self.structure.stride.get_or_init(|| stride(&self.kernel)).as_ref()
    }

    /// Places per-band window results into full-size images (zero outside the window).
    pub fn assemble(&self, windows: Bands) -> Bands {
        let (w, h) = self.image;
        if windows.dim() == (h, w) {
            return windows; // the window is the image: nothing to place
        }
        windows.map(|win| {
            let mut full = Array2::zeros((h, w));
            full.slice_mut(s![
                self.out.y0..self.out.y0 + self.out.h,
                self.out.x0..self.out.x0 + self.out.w
            ])
            .assign(win);
            full
        })
    }
}

/// Where a problem's output is computed, in image coordinates: with zero boundaries only where
/// the ROI's content lands (the ROI grown by the kernel's support, `ROI + [−a, k−1−a]`), else
/// the whole image; cut to `clip` if given (at least one pixel, at the clip's corner, when
/// nothing of the output lies in it).
fn output_window(roi: Rect, kernel: &Kernel, boundary: Boundary, (w, h): (usize, usize), clip: Option<Rect>) -> Rect {
    let (kw, kh) = kernel.size();
    let (ax, ay) = (kernel.anchor.0 as i64, kernel.anchor.1 as i64);
    let out = if boundary == Boundary::Zero {
        let x0 = (roi.x0 as i64 - ax).max(0) as usize;
        let y0 = (roi.y0 as i64 - ay).max(0) as usize;
        let x1 = ((roi.x0 + roi.w) as i64 + kw as i64 - 1 - ax).clamp(0, w as i64) as usize;
        let y1 = ((roi.y0 + roi.h) as i64 + kh as i64 - 1 - ay).clamp(0, h as i64) as usize;
        Rect {
            x0,
            y0,
            w: x1.saturating_sub(x0).max(1),
            h: y1.saturating_sub(y0).max(1),
        }
    } else {
        Rect { x0: 0, y0: 0, w, h }
    };
    let Some(c) = clip else {
        return out;
    };
    let (x0, y0) = (out.x0.max(c.x0), out.y0.max(c.y0));
    let x1 = (out.x0 + out.w).min(c.x0 + c.w).max(x0 + 1).min(w);
    let y1 = (out.y0 + out.h).min(c.y0 + c.h).max(y0 + 1).min(h);
    let (x0, y0) = (x0.min(x1 - 1), y0.min(y1 - 1));
    Rect {
        x0,
        y0,
        w: x1 - x0,
        h: y1 - y0,
    }
}
