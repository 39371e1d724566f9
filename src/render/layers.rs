//! The layers stage 2 blurs, built from stage 1's typed samples (THEORY §6.1): the stationary
//! layer (what the scene without its moving objects shows) and one layer per moving object,
//! each with R, G, B, coverage, depth and the gain and loss bands of its indirect appearances;
//! and one more per moving object and stationary planar mirror it is seen in, holding only the
//! gain and loss of that mirror image (it moves along the object's path reflected in the plane).

use super::samples::Sample;
use super::shade::SampleKind;
use crate::bands::Bands;
use ndarray::Array2;

/// A layer: R, G, B, coverage and depth (see [`layers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// Object id (`None`: the stationary layer).
    pub object: Option<usize>,
    /// For a mirror-image layer, the stationary planar mirror the object is seen in: the layer
    /// holds only gain and loss bands, blurred along the object's path reflected in the plane
    /// (THEORY §6.6). `None` for the object's own layer.
    pub mirror: Option<usize>,
    /// R, G, B (linear).
    pub rgb: Bands,
    /// Coverage before blurring (the paper's time band divided by the exposure length): the
    /// fraction of the pixel's sub-pixel samples whose primary surface belongs to the layer.
    pub coverage: Array2<f64>,
    /// Mean depth of the layer's primary samples that hit a surface (infinite where the layer is
    /// empty or sees only the background), so a silhouette pixel has its surface's depth.
    pub depth: Array2<f64>,
    /// Light the object adds to stationary surfaces that show it indirectly (its reflections in
    /// a still mirror, its image through still glass). Blurred with the object's PSF and added
    /// after the merge, with no depth test (the surface showing it is stationary), weighted by
    /// the share of the exposure that surface is not hidden (`blur::merge`). Zero for the
    /// stationary layer.
    pub gain: Bands,
    /// The fraction (per channel, 0 … 1) of the stationary layer's light the object takes away
    /// at each pixel: what a mirror showed where the object's reflection now is, and the light
    /// its shadows remove. A fraction, not the light itself, because what moves is the shadow
    /// or the reflection, not the surface under it: blurred like `gain`, it is multiplied by
    /// the stationary light where it lands and subtracted after the merge (see `blur::merge`),
    /// so a shadow crossing a checkerboard darkens each square by its own colour. Zero for the
    /// stationary layer.
    pub loss: Bands,
}

/// Groups samples into the stationary layer (what the scene without its moving objects shows:
/// stationary samples, hidden samples, and the light moving objects' shadows removed) and one
/// layer per moving object (the samples whose path reaches it first), THEORY §6.1. Coverage and
/// depth come from primary samples only (an opaque sample, or a direct hidden one for the
/// stationary layer): exactly one per sub-pixel sample, so the stationary layer covers every
/// pixel once. Samples of an object seen indirectly go to its layer's `gain` bands, the stationary
/// light it hides there and its shadows to its `loss` bands; those seen by exactly one reflection
/// off a stationary plane go to the mirror-image layer of that object and plane instead.
pub fn layers(samples: &[Sample], moving: &[bool], width: usize, height: usize) -> crate::error::Result<Vec<Layer>> {
    let empty = |(object, mirror)| Layer {
        object,
        mirror,
        rgb: Bands::zeros(3, (height, width)),
        coverage: Array2::zeros((height, width)),
        depth: Array2::zeros((height, width)),
        gain: Bands::zeros(3, (height, width)),
        loss: Bands::zeros(3, (height, width)),
    };
    // Slots: the stationary layer, each moving object's own layer, then one per (object,
    // mirror) pair the samples show, in object then mirror order.
    let mut keys: Vec<(Option<usize>, Option<usize>)> = vec![(None, None)];
    keys.extend((0..moving.len()).filter(|&i| moving[i]).map(|i| (Some(i), None)));
    let mut mirrored: Vec<(Option<usize>, Option<usize>)> = samples
        .iter()
        .filter(|s| s.layer.is_some() && !s.direct && s.mirror.is_some())
        .map(|s| (s.layer, s.mirror))
        .collect();
    mirrored.sort_unstable();
    mirrored.dedup();
    keys.extend(mirrored);
    // Eleven planes a layer and its depth weights, checked before any is made.
    crate::budget::check(
        "layers",
        format!("{} layers of {width}×{height}", keys.len()),
        (keys.len() * 12 * width * height) as f64 * 8.0,
    )?;
    let mut out: Vec<Layer> = keys.iter().map(|&k| empty(k)).collect();
    let slot = |object: Option<usize>, mirror: Option<usize>| {
        object
            .and_then(|o| keys.iter().position(|&k| k == (Some(o), mirror)))
            .unwrap_or(0)
    };
    // Per sample: (layer slot, colour target, counts towards coverage and depth).
    enum Into {
        Colour,
        Gain,
        Loss,
    }
    // Depth is averaged over the primary samples that hit a surface (the background has none).
    let mut depth_weights = vec![Array2::<f64>::zeros((height, width)); out.len()];
    for s in samples {
        let (x, y) = (s.x as usize, s.y as usize);
        let moving_caster = s.object.is_some_and(|o| moving.get(o).copied().unwrap_or(false));
        let mut add = |slot: usize, into: Into, counts: bool| {
            let l = &mut out[slot];
            let depth_weight = &mut depth_weights[slot];
            for k in 0..3 {
                match into {
                    Into::Colour => l.rgb.band_mut(k)[[y, x]] += s.rgb[k],
                    Into::Gain => l.gain.band_mut(k)[[y, x]] += s.rgb[k],
                    Into::Loss => l.loss.band_mut(k)[[y, x]] += s.rgb[k],
                }
            }
            if counts {
                l.coverage[[y, x]] += s.weight;
                if s.depth.is_finite() {
                    l.depth[[y, x]] += s.weight * s.depth;
                    depth_weight[[y, x]] += s.weight;
                }
            }
        };
        match (s.kind, s.layer) {
            // A moving object's shadow on a stationary surface: the stationary layer gets the
            // light back (it shows the scene without moving objects), the caster's layer takes
            // it away again, blurred along the caster's path.
            (SampleKind::Shadow, None) if moving_caster => {
                add(0, Into::Colour, false);
                add(slot(s.object, None), Into::Loss, false);
            }
            (SampleKind::Shadow, _) => {}
            (SampleKind::Hidden, layer) => {
                add(0, Into::Colour, s.direct);
                if !s.direct {
                    add(slot(layer, s.mirror), Into::Loss, false);
                }
            }
            (kind, None) => add(0, Into::Colour, kind == SampleKind::Opaque),
            (kind, layer) if s.direct => add(slot(layer, None), Into::Colour, kind == SampleKind::Opaque),
            (_, layer) => add(slot(layer, s.mirror), Into::Gain, false),
        }
    }
    for (l, dw) in out.iter_mut().zip(&depth_weights) {
        ndarray::Zip::from(&mut l.depth).and(dw).for_each(|d, &w| {
            *d = if w > 0.0 { *d / w } else { f64::INFINITY };
        });
    }
    losses_as_fractions(&mut out);
    Ok(out)
}

/// Each moving layer's loss divided by the stationary light at its pixel. The stationary layer
/// holds every light a loss was taken from (a moving shadow's light is given back to it, a
/// hidden sample is its own), so the fraction lies in `[0, 1]` up to rounding.
fn losses_as_fractions(layers: &mut [Layer]) {
    let Some((stationary, moving)) = layers.split_first_mut() else {
        return;
    };
    for l in moving {
        for k in 0..3 {
            ndarray::Zip::from(l.loss.band_mut(k))
                .and(&stationary.rgb[k])
                // Zeros are left unwritten: most of a layer's frame is empty, and writing its
                // pages would fault every one of them in.
                .for_each(|f, &s| {
                    if *f != 0.0 {
                        *f = if s > 0.0 { (*f / s).min(1.0) } else { 0.0 };
                    }
                });
        }
    }
}

/// The layers as one multi-layer OpenEXR file (f32): one EXR layer per [`Layer`], named
/// `stationary`, `object-<id>` or `object-<id>-in-<mirror id>`, with channels `R`, `G`, `B`, `coverage` and `Z` (depth; +inf
/// where empty). Readable by any OpenEXR tool (e.g. `exrheader`, Nuke, Blender).
pub fn layers_exr(layers: &[Layer]) -> crate::error::Result<Vec<u8>> {
    let named: Vec<crate::io::NamedLayer> = layers
        .iter()
        .map(|l| {
            let name = match (l.object, l.mirror) {
                (None, _) => "stationary".to_string(),
                (Some(o), None) => format!("object-{o}"),
                (Some(o), Some(m)) => format!("object-{o}-in-{m}"),
            };
            let channels = vec![
                ("R", &l.rgb[0]),
                ("G", &l.rgb[1]),
                ("B", &l.rgb[2]),
                ("coverage", &l.coverage),
                ("Z", &l.depth),
            ];
            (name, channels)
        })
        .collect();
    crate::io::multilayer_exr(&named)
}
