//! The stage-1/stage-2 interface (NOTES §1): the typed samples of every pixel's shading tree, and
//! the layers built from them (the stationary layer, and one per moving object).
//!
//! Sample kinds: `opaque` (the local shading — ambient, diffuse, specular — of the surface a
//! primary ray sees), `reflected` and `transmitted` (the local shading of surfaces seen through
//! mirror and refraction nodes, already weighted by the reflectances along the tree), `shadow`
//! (the diffuse + specular light a shadow removed, with the id of the object casting it; not part
//! of the pixel's value) and `hidden` (the first stationary surface behind a moving object, so the
//! stationary layer has no holes; not part of the pixel's value). Every sample carries the weight
//! `1/samples²` of its sub-pixel sample, so the opaque, reflected and transmitted samples of a
//! pixel add up to its instantaneous value exactly (tested). Depth is the distance along the
//! optical axis of the tree's primary surface (where the contribution appears in the image).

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
    /// Mean depth of the layer's primary samples (infinite where the layer is empty or sees the
    /// background).
    pub depth: Array2<f64>,
}

/// Groups samples into the stationary layer (stationary objects, the background, and hidden
/// samples where a moving object is in front) and one layer per moving object (its opaque,
/// reflected and transmitted samples), NOTES §1.
pub fn layers(samples: &[Sample], moving: &[bool], width: usize, height: usize) -> Vec<Layer> {
    let empty = |object| Layer {
        object,
        rgb: [0, 1, 2].map(|_| Array2::zeros((height, width))),
        coverage: Array2::zeros((height, width)),
        depth: Array2::zeros((height, width)),
    };
    let mut out = vec![empty(None)];
    let ids: Vec<usize> = (0..moving.len()).filter(|&i| moving[i]).collect();
    out.extend(ids.iter().map(|&i| empty(Some(i))));
    let slot = |object: Option<usize>| {
        object
            .and_then(|o| ids.iter().position(|&i| i == o))
            .map_or(0, |p| p + 1)
    };
    for s in samples {
        // Coverage and depth come from primary samples only (an opaque sample, or a hidden one
        // for the stationary layer): exactly one per sub-pixel sample, so the stationary layer
        // covers every pixel once and a moving layer's coverage is the fraction of the pixel
        // the object is seen in directly. Reflected and transmitted samples add their colour to
        // the layer of the object they see but no coverage (how stage 2 times them is issue 5's).
        let (layer, counts) = match (s.kind, slot(s.object)) {
            (SampleKind::Shadow, _) => continue,
            (SampleKind::Hidden, _) => (0, true),
            (kind, k) => (k, kind == SampleKind::Opaque),
        };
        let (x, y) = (s.x as usize, s.y as usize);
        let l = &mut out[layer];
        for k in 0..3 {
            l.rgb[k][[y, x]] += s.rgb[k];
        }
        if counts {
            l.coverage[[y, x]] += s.weight;
            l.depth[[y, x]] += s.weight * s.depth;
        }
    }
    for l in out.iter_mut() {
        // Background samples have infinite depth; 0 · ∞ is avoided by the guard.
        ndarray::Zip::from(&mut l.depth).and(&l.coverage).for_each(|d, &c| {
            *d = if c > 0.0 && d.is_finite() {
                *d / c
            } else {
                f64::INFINITY
            }
        });
    }
    out
}

/// The documented sample-list file: CSV with a header
/// `kind,x,y,r,g,b,depth,object,weight` (object empty for the background, depth `inf`).
pub fn to_csv(samples: &[Sample]) -> String {
    let mut s = String::from("kind,x,y,r,g,b,depth,object,weight\n");
    for p in samples {
        let kind = serde_json::to_value(p.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let obj = p.object.map(|o| o.to_string()).unwrap_or_default();
        let _ = writeln!(
            s,
            "{kind},{},{},{:e},{:e},{:e},{},{obj},{:e}",
            p.x, p.y, p.rgb[0], p.rgb[1], p.rgb[2], p.depth, p.weight
        );
    }
    s
}

/// The layers as one multi-layer OpenEXR file (f32): one EXR layer per [`Layer`], named
/// `stationary` or `object-<id>`, with channels `R`, `G`, `B`, `coverage` and `Z` (depth; +inf
/// where empty). Readable by any OpenEXR tool (e.g. `exrheader`, Nuke, Blender).
pub fn layers_exr(layers: &[Layer]) -> crate::Result<Vec<u8>> {
    use exr::prelude::*;
    let (h, w) = layers
        .first()
        .map(|l| l.coverage.dim())
        .ok_or_else(|| crate::Error::invalid("layers", "[]", "at least one layer"))?;
    let flat = |a: &Array2<f64>| FlatSamples::F32(a.iter().map(|v| *v as f32).collect());
    let exr_layers: Vec<exr::image::Layer<AnyChannels<FlatSamples>>> = layers
        .iter()
        .map(|l| {
            let name = l.object.map_or("stationary".to_string(), |o| format!("object-{o}"));
            let mut channels = SmallVec::new();
            for (label, data) in [
                ("R", &l.rgb[0]),
                ("G", &l.rgb[1]),
                ("B", &l.rgb[2]),
                ("coverage", &l.coverage),
                ("Z", &l.depth),
            ] {
                channels.push(AnyChannel::new(label, flat(data)));
            }
            exr::image::Layer::new(
                (w, h),
                LayerAttributes::named(name.as_str()),
                Encoding::FAST_LOSSLESS,
                AnyChannels::sort(channels),
            )
        })
        .collect();
    let image = Image::from_layers(ImageAttributes::new(IntegerBounds::from_dimensions((w, h))), exr_layers);
    let mut buf = std::io::Cursor::new(vec![]);
    image
        .write()
        .to_buffered(&mut buf)
        .map_err(|e| crate::Error::Unsupported(format!("EXR encoding: {e}")))?;
    Ok(buf.into_inner())
}
