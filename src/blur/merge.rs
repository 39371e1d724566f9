//! The time-and-depth buffer (THEORY §6.4, the paper's section 4): merges the stationary image with every
//! blurred moving layer, pixel by pixel.
//!
//! Per pixel, with the stationary surface at depth `z_s` and moving layer `i` covering the pixel
//! for the exposure fraction `α_i` at depth `z_i`:
//! 1. a moving layer behind the stationary surface (`z_i > z_s`) contributes nothing (`α_i = 0`);
//! 2. the layers in front reduce the stationary weight to `1 − Σ α_i`;
//! 3. if `Σ α_i > 1` (their times add up past the exposure) they are scaled down together by
//!    `1 / Σ α_i`, and the stationary surface is invisible there.
//!
//! Going past the paper, for reflections, refractions and shadows of moving objects on
//! stationary surfaces: every layer's `gain` (its light seen in still mirrors and glass) is added
//! and its `loss` (the fraction of the stationary light its reflections hide and its shadows
//! remove, times the stationary light where the blurred fraction lands) subtracted,
//! with no depth test (the surface showing them is stationary). The gain is weighted by the
//! stationary share `1 − Σ α_i`: a mirror shows a reflection only while no moving layer hides
//! the mirror (unweighted, an object in front of a mirror showed its own reflection through
//! itself). Losses are not weighted — a shadow lies beside the object casting it, so the times
//! the object covers a pixel and its shadow falls there are exclusive, not independent — but,
//! as with rule 3, losses that add up past the stationary light left at the pixel
//! (`(1 − Σ α_i)` of it) are capped together — two shadows cannot remove the same light twice —
//! so the result is never negative.
//!
//! A blurred layer's depth `z_i` is its coverage-weighted mean depth: the blurred product
//! `coverage · depth` divided by the blurred coverage — the mean depth of the object over the
//! times it covers the pixel (exact for an object at constant depth, an average when its depth
//! changes during the exposure, which is where the paper's method is known to fail: see the
//! `crossing` scene).

use crate::bands::Bands;
use ndarray::Array2;

/// One layer after blurring, over a window of the frame (the layer is empty outside it: no
/// time, no light, infinite depth), so that a small object costs memory for its own pixels only.
#[derive(Debug, Clone, PartialEq)]
pub struct Blurred {
    /// `(column, row)` of the window's top-left pixel in the frame.
    pub origin: (usize, usize),
    /// Premultiplied colour: the time integral of the layer's colour over the exposure, as a
    /// fraction of the exposure.
    pub rgb: Bands,
    /// Fraction of the exposure the layer covers each pixel (the paper's time band over `T`).
    pub time: Array2<f64>,
    /// Coverage-weighted mean depth (+∞ where the layer is empty).
    pub depth: Array2<f64>,
    /// Light added to stationary surfaces (see the module docs).
    pub gain: Bands,
    /// Fraction of the stationary light removed, moved with the layer (see the module docs).
    pub loss: Bands,
}

/// The merged image and its time band.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// Linear RGB.
    pub rgb: Bands,
    /// Total exposure fraction of the visible moving layers after the rules (0 … 1).
    pub time: Array2<f64>,
}

impl Blurred {
    /// The window's `(x0, y0, x1, y1)` in frame coordinates.
    fn span(&self) -> (usize, usize, usize, usize) {
        let (h, w) = self.time.dim();
        (self.origin.0, self.origin.1, self.origin.0 + w, self.origin.1 + h)
    }

    /// The part of the layer inside the frame rectangle `[x0, x0 + w) × [y0, y0 + h)`, with its
    /// origin relative to that rectangle.
    pub fn crop(&self, x0: usize, y0: usize, w: usize, h: usize) -> Blurred {
        let (a0, b0, a1, b1) = self.span();
        // The intersection, kept inside the layer's own window so that a layer wholly outside
        // the rectangle (an object that left the frame) crops to an empty window, not a slice
        // past its end.
        let (cx0, cy0) = (a0.max(x0).min(a1), b0.max(y0).min(b1));
        let (cx1, cy1) = (a1.min(x0 + w).max(cx0), b1.min(y0 + h).max(cy0));
        let cut = |a: &Array2<f64>| a.slice(ndarray::s![cy0 - b0..cy1 - b0, cx0 - a0..cx1 - a0]).to_owned();
        Blurred {
            origin: (cx0.saturating_sub(x0).min(w), cy0.saturating_sub(y0).min(h)),
            rgb: self.rgb.map(cut),
            time: cut(&self.time),
            depth: cut(&self.depth),
            gain: self.gain.map(cut),
            loss: self.loss.map(cut),
        }
    }
}

/// Merges `stationary` (it must cover the whole frame from origin `(0, 0)`; its `time` is
/// ignored: it is always there) with the `moving` layers. FFT round-off can leave time bands a
/// few ulp below 0: they are clamped at 0 first.
pub fn merge(stationary: &Blurred, moving: &[Blurred]) -> Merged {
    let (h, w) = stationary.depth.dim();
    let zeros = || Array2::<f64>::zeros((h, w));
    // Pass 1: each layer's visible time (rule 1: behind the stationary surface, none), summed.
    let mut total = zeros();
    let visible: Vec<Array2<f64>> = moving
        .iter()
        .map(|l| {
            let (x0, y0, _, _) = l.span();
            let mut v = Array2::zeros(l.time.dim());
            for ((y, x), a) in l.time.indexed_iter() {
                let a = a.max(0.0);
                if a > 0.0 && l.depth[[y, x]] <= stationary.depth[[y + y0, x + x0]] {
                    v[[y, x]] = a;
                    total[[y + y0, x + x0]] += a;
                }
            }
            v
        })
        .collect();
    // Rule 3: over-full pixels scale the moving layers down together; rule 2: the stationary
    // surface keeps the rest of the exposure.
    let scale = total.mapv(|t| if t > 1.0 { 1.0 / t } else { 1.0 });
    let keep = total.mapv(|t| (1.0 - t).max(0.0));
    let mut rgb = stationary.rgb.map(|band| band * &keep);
    let mut loss = [zeros(), zeros(), zeros()];
    let mut out: Vec<_> = rgb.bands_mut().collect();
    for (l, v) in moving.iter().zip(&visible) {
        let (x0, y0, _, _) = l.span();
        for ((y, x), a) in v.indexed_iter() {
            let (fy, fx) = (y + y0, x + x0);
            for k in 0..3 {
                if *a > 0.0 {
                    out[k][[fy, fx]] += scale[[fy, fx]] * l.rgb[k][[y, x]];
                }
                // The stationary surface shows the light it gains (and loses) only while no
                // moving layer hides it: for the `keep` share of the exposure.
                out[k][[fy, fx]] += keep[[fy, fx]] * l.gain[k][[y, x]].max(0.0);
                loss[k][[fy, fx]] += l.loss[k][[y, x]].max(0.0) * stationary.rgb[k][[fy, fx]].max(0.0);
            }
        }
    }
    // Losses cannot remove more than the stationary light left.
    for (k, band) in out.iter_mut().enumerate() {
        ndarray::Zip::indexed(band).for_each(|(y, x), v| {
            let kept = (keep[[y, x]] * stationary.rgb[k][[y, x]]).max(0.0);
            *v -= loss[k][[y, x]].min(kept);
        });
    }
    let time = ndarray::Zip::from(&total)
        .and(&scale)
        .map_collect(|t, s| (t * s).min(1.0));
    Merged { rgb, time }
}

/// Layered depth of field (THEORY §6.3), the merge rule for the stationary layer's depth
/// slices: each slice (R, G, B, coverage over the window, sorted near to far), blurred with its
/// own disc, covers the slices behind it by its blurred coverage (front-to-back "over"), added
/// into `acc`'s R, G, B. Where a near slice's blurred edge leaves some of the pixel uncovered, the
/// surface behind it is unknown (the stationary layer has no hidden samples behind stationary
/// objects): that share takes the mean colour of the slices behind the front one (or of the front
/// one itself where nothing is behind it), so a blurred silhouette fades into its own background,
/// not into black.
pub(crate) fn composite_slices(acc: &mut Bands, slices: &[(i64, Bands)]) {
    let (h, w) = acc.dim();
    let mut acc: Vec<_> = acc.bands_mut().collect();
    let mut through = Array2::<f64>::ones((h, w));
    let mut front: Array2<Option<usize>> = Array2::from_elem((h, w), None);
    let mut behind = [0, 1, 2, 3].map(|_| Array2::<f64>::zeros((h, w)));
    let mut first = [0, 1, 2, 3].map(|_| Array2::<f64>::zeros((h, w)));
    for (k, (_, b)) in slices.iter().enumerate() {
        for ((y, x), t) in through.indexed_iter_mut() {
            let a = b[3][[y, x]].clamp(0.0, 1.0);
            if a <= 1e-9 {
                continue;
            }
            for c in 0..3 {
                acc[c][[y, x]] += b[c][[y, x]] * *t;
            }
            match front[[y, x]] {
                None => {
                    front[[y, x]] = Some(k);
                    for c in 0..3 {
                        first[c][[y, x]] = b[c][[y, x]];
                    }
                    first[3][[y, x]] = a;
                }
                Some(_) => {
                    for c in 0..3 {
                        behind[c][[y, x]] += b[c][[y, x]];
                    }
                    behind[3][[y, x]] += a;
                }
            }
            *t *= 1.0 - a;
        }
    }
    for ((y, x), t) in through.indexed_iter() {
        let fill = if behind[3][[y, x]] > 1e-9 { &behind } else { &first };
        if *t > 1e-9 && fill[3][[y, x]] > 1e-9 {
            for c in 0..3 {
                acc[c][[y, x]] += t * fill[c][[y, x]] / fill[3][[y, x]];
            }
        }
    }
}
