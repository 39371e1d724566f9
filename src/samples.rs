//! The stage-1/stage-2 interface (NOTES §1): the typed samples of every pixel's shading tree, and
//! the layers built from them (the stationary layer, and one per moving object).
//!
//! Sample kinds: `opaque` (the local shading — ambient, diffuse, specular — of the surface a
//! primary ray sees), `reflected` and `transmitted` (the local shading of surfaces seen through
//! mirror and refraction nodes, already weighted by the reflectances along the tree), `shadow`
//! (the diffuse + specular light a shadow removed, with the id of the object casting it; not part
//! of the pixel's value) and `hidden` (the first stationary surface behind a moving object, so the
//! stationary layer has no holes; not part of the pixel's value; emitted wherever a path — primary,
//! reflected or transmitted — first reaches a moving object). Every sample carries the weight
//! `1/samples²` of its sub-pixel sample, so the opaque, reflected and transmitted samples of a
//! pixel add up to its instantaneous value exactly (tested). Depth is the distance along the
//! optical axis of the tree's primary surface (where the contribution appears in the image).
//!
//! Each sample also names its layer (the first moving object on its path from the eye, the
//! paper's grouping "by the motion path of their object") and whether that object is seen
//! directly. [`layers`] turns them into the stationary layer and one layer per moving object.

use crate::render::SampleKind;
use ndarray::Array2;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One node of a pixel's shading tree.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Node type.
    pub kind: SampleKind,
    /// Pixel column.
    pub x: u32,
    /// Pixel row.
    pub y: u32,
    /// Linear RGB contribution (weighted along the tree and by the sub-pixel weight).
    pub rgb: [f64; 3],
    /// Depth along the optical axis of the primary surface (`f64::INFINITY` for the background).
    pub depth: f64,
    /// Object seen (for a shadow: the object casting it); `None` for the background.
    pub object: Option<usize>,
    /// Product of the reflection/transmission coefficients from the primary ray to this node,
    /// times the sub-pixel weight (the node's share of the pixel's light paths).
    pub weight: f64,
    /// The moving object whose layer the sample belongs to (`None`: stationary); for a hidden
    /// sample, the moving object in front of it.
    pub layer: Option<usize>,
    /// Whether that moving object is the pixel's primary surface (`false`: seen through a
    /// stationary mirror or glass).
    pub direct: bool,
}

/// A layer: R, G, B, coverage and depth (see [`layers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// Object id (`None`: the stationary layer).
    pub object: Option<usize>,
    /// R, G, B (linear).
    pub rgb: [Array2<f64>; 3],
    /// Coverage before blurring (the paper's time band divided by the exposure length): the
    /// fraction of the pixel's sub-pixel samples whose primary surface belongs to the layer.
    pub coverage: Array2<f64>,
    /// Mean depth of the layer's primary samples that hit a surface (infinite where the layer is
    /// empty or sees only the background), so a silhouette pixel has its surface's depth.
    pub depth: Array2<f64>,
    /// Light the object adds to stationary surfaces that show it indirectly (its reflections in
    /// a still mirror, its image through still glass). Blurred with the object's PSF and added
    /// after the merge, with no depth test: the surface showing it is stationary. Zero for the
    /// stationary layer.
    pub gain: [Array2<f64>; 3],
    /// Stationary light the object takes away: what a mirror showed where the object's
    /// reflection now is, and the light its shadows remove. Blurred like `gain` and subtracted
    /// after the merge (see [`crate::composite`]). Zero for the stationary layer.
    pub loss: [Array2<f64>; 3],
}

/// Groups samples into the stationary layer (what the scene without its moving objects shows:
/// stationary samples, hidden samples, and the light moving objects' shadows removed) and one
/// layer per moving object (the samples whose path reaches it first), NOTES §1. Coverage and
/// depth come from primary samples only (an opaque sample, or a direct hidden one for the
/// stationary layer): exactly one per sub-pixel sample, so the stationary layer covers every
/// pixel once. Samples of an object seen indirectly go to its layer's `gain` bands, the stationary
/// light it hides there and its shadows to its `loss` bands.
pub fn layers(samples: &[Sample], moving: &[bool], width: usize, height: usize) -> Vec<Layer> {
    let empty = |object| Layer {
        object,
        rgb: [0, 1, 2].map(|_| Array2::zeros((height, width))),
        coverage: Array2::zeros((height, width)),
        depth: Array2::zeros((height, width)),
        gain: [0, 1, 2].map(|_| Array2::zeros((height, width))),
        loss: [0, 1, 2].map(|_| Array2::zeros((height, width))),
    };
    let mut out = vec![empty(None)];
    let ids: Vec<usize> = (0..moving.len()).filter(|&i| moving[i]).collect();
    out.extend(ids.iter().map(|&i| empty(Some(i))));
    let slot = |object: Option<usize>| {
        object
            .and_then(|o| ids.iter().position(|&i| i == o))
            .map_or(0, |p| p + 1)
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
                    Into::Colour => l.rgb[k][[y, x]] += s.rgb[k],
                    Into::Gain => l.gain[k][[y, x]] += s.rgb[k],
                    Into::Loss => l.loss[k][[y, x]] += s.rgb[k],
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
                add(slot(s.object), Into::Loss, false);
            }
            (SampleKind::Shadow, _) => {}
            (SampleKind::Hidden, layer) => {
                add(0, Into::Colour, s.direct);
                if !s.direct {
                    add(slot(layer), Into::Loss, false);
                }
            }
            (kind, None) => add(0, Into::Colour, kind == SampleKind::Opaque),
            (kind, layer) if s.direct => add(slot(layer), Into::Colour, kind == SampleKind::Opaque),
            (_, layer) => add(slot(layer), Into::Gain, false),
        }
    }
    for (l, dw) in out.iter_mut().zip(&depth_weights) {
        ndarray::Zip::from(&mut l.depth).and(dw).for_each(|d, &w| {
            *d = if w > 0.0 { *d / w } else { f64::INFINITY };
        });
    }
    out
}

/// The documented sample-list file: CSV with a header
/// `kind,x,y,r,g,b,depth,object,weight,layer,direct` (object and layer empty for the background
/// and the stationary layer, depth `inf` for the background, direct 0 or 1).
pub fn to_csv(samples: &[Sample]) -> String {
    let mut s = String::from("kind,x,y,r,g,b,depth,object,weight,layer,direct\n");
    for p in samples {
        let kind = serde_json::to_value(p.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let obj = p.object.map(|o| o.to_string()).unwrap_or_default();
        let layer = p.layer.map(|o| o.to_string()).unwrap_or_default();
        let _ = writeln!(
            s,
            "{kind},{},{},{:e},{:e},{:e},{},{obj},{:e},{layer},{}",
            p.x, p.y, p.rgb[0], p.rgb[1], p.rgb[2], p.depth, p.weight, p.direct as u8
        );
    }
    s
}

/// The layers as one multi-layer OpenEXR file (f32): one EXR layer per [`Layer`], named
/// `stationary` or `object-<id>`, with channels `R`, `G`, `B`, `coverage` and `Z` (depth; +inf
/// where empty). Readable by any OpenEXR tool (e.g. `exrheader`, Nuke, Blender).
pub fn layers_exr(layers: &[Layer]) -> crate::Result<Vec<u8>> {
    let named: Vec<crate::io::NamedLayer> = layers
        .iter()
        .map(|l| {
            let name = l.object.map_or("stationary".to_string(), |o| format!("object-{o}"));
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
