//! The stage-1/stage-2 interface (THEORY §5.2, §6.1): the typed samples of every pixel's shading tree, and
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
//! directly. [`super::layers`] turns them into the stationary layer and one layer per moving object.

use super::shade::{Branch, SampleKind};
use super::Renderer;
use crate::bands::Bands;
use crate::error::Result;
use crate::geometry::{add, scale, V3};
use crate::scene::Scene;
use ndarray::Array2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Bytes of one typed sample, for the memory budget.
const SAMPLE_BYTES: f64 = std::mem::size_of::<Sample>() as f64;

/// Most bytes one line of [`to_csv`] takes.
const CSV_LINE_BYTES: usize = 200;

/// Bytes per rendered pixel each layer holds through both stages (see `first_pass`).
const LAYER_BYTES_PER_PIXEL: f64 = 160.0;

/// Bytes per rendered pixel the frame holds once, whatever the layers: the instantaneous image
/// (three f64 planes) and the merge's colour and time band (four).
const FRAME_BYTES_PER_PIXEL: f64 = 56.0;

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
    /// The stationary planar mirror the moving object is seen in, when the path from the eye
    /// reaches it by exactly one reflection off that plane (`None` otherwise): its image there
    /// moves along the object's path reflected in the plane (THEORY §6.6).
    #[serde(default)]
    pub mirror: Option<usize>,
}

/// What stage 1 hands stage 2: every typed sample of the instantaneous image and the image
/// itself, which is the sum of its opaque, reflected and transmitted samples — so the image costs
/// no second render.
#[derive(Debug, Clone)]
pub struct FirstPass {
    /// The typed samples, pixel by pixel.
    pub samples: Vec<Sample>,
    /// The instantaneous image (R, G, B, linear), the frame plus the camera's margins.
    pub instantaneous: Bands,
    /// Pixels around the frame on every side (the camera's margin).
    pub margin: usize,
    /// The samples' memory, held against the budget while they live: the list, and as much
    /// again for the rows they were gathered from (freed, but kept by the allocator).
    _held: std::sync::Arc<crate::budget::Held>,
}

impl<'a> Renderer<'a> {
    /// Every typed sample of the instantaneous image (at the scene's instant), pixel by pixel.
    /// Each sample names its layer: the first moving object on its path (a floor seen through a
    /// moving glass ball belongs to the ball's layer; a moving ball seen in a still mirror is in
    /// the ball's layer with `direct = false`). Wherever a path first reaches a moving object, a
    /// `hidden` sample records what the stationary scene (moving objects removed) shows along
    /// the same ray, with the same weight, so the stationary layer has no holes, in mirrors and
    /// glass as well as directly.
    pub fn samples(&self) -> Result<Vec<Sample>> {
        Ok(self.first_pass()?.samples)
    }

    /// Stage 1 in one pass: the typed samples and the instantaneous image they add up to.
    pub fn first_pass(&self) -> Result<FirstPass> {
        let t = self.camera.instant();
        let poses = self.poses(t);
        let moving = &self.moving;
        let stationary = Scene {
            objects: self.scene.objects.iter().filter(|o| !o.moves()).cloned().collect(),
            ..self.scene.clone()
        };
        let still = Renderer::new(&stationary);
        let still_poses = still.poses(t);
        // The stationary scene's object index back to the full scene's.
        let full_index: Vec<usize> = (0..moving.len()).filter(|&m| !moving[m]).collect();
        let n = self.scene.camera.samples as usize;
        let w = 1.0 / (n * n) as f64;
        let (width, height) = self.size();
        // Memory: every sub-pixel sample leaves at least one typed sample (more where rays
        // split at mirrors and glass, up to 2^max-depth); each layer holds twelve f64 bands over
        // the frame and its margin (colour, gain, loss, coverage, depth and its weights) and
        // stage 2 up to eight more for its blurred copy: 160 bytes a pixel a layer (measured:
        // fig7's 12 layers peak at 152 MiB; with its motion margin the prediction is 229 MiB),
        // and the frame's own planes once (the instantaneous image and the merge: without them a
        // 59 × 572 rolling-shutter render peaked 0.8 % above its prediction).
        // The floor is checked now; the samples as rows finish.
        let layers = moving.iter().filter(|m| **m).count() + 1;
        let pixels = (width * height) as f64;
        let bands = pixels * (layers as f64 * LAYER_BYTES_PER_PIXEL + FRAME_BYTES_PER_PIXEL);
        let what = || {
            format!(
                "{width}×{height} pixels rendered (the frame and a margin of {} for motion), {n}² samples each",
                self.camera.margin()
            )
        };
        crate::budget::check("camera", what(), pixels * (n * n) as f64 * SAMPLE_BYTES + bands)?;
        let held = std::sync::atomic::AtomicU64::new(0);
        let bar = crate::progress::Bar::new(height as u64, "samples");
        let rows: Vec<(Vec<Sample>, Vec<V3>)> = (0..height as u32)
            .into_par_iter()
            .map(|j| -> Result<(Vec<Sample>, Vec<V3>)> {
                crate::progress::check_interrupt()?;
                let mut out = vec![];
                let mut image_row = vec![[0.0; 3]; width];
                for i in 0..width as u32 {
                    let mut pixel = [0.0; 3];
                    for s in 0..n * n {
                        let (x, y) = (
                            i as f64 + ((s % n) as f64 + 0.5) / n as f64,
                            j as f64 + ((s / n) as f64 + 0.5) / n as f64,
                        );
                        let ray = self.camera.camera_ray(x, y);
                        self.walk(&ray, self.scene.max_depth, &poses, Branch::primary(w), &mut |nd| {
                            let sample = |kind, rgb, depth, object| Sample {
                                kind,
                                x: i,
                                y: j,
                                rgb,
                                depth,
                                object,
                                weight: nd.weight,
                                layer: nd.layer,
                                direct: nd.direct,
                                mirror: nd.mirror,
                            };
                            if let Some((r, levels)) = nd.entry {
                                let radiance = still.trace(&r, levels, &still_poses);
                                let behind = still.nearest(&r, &still_poses);
                                let depth = if nd.direct {
                                    behind.map_or(f64::INFINITY, |(_, h)| {
                                        self.camera.depth_of(add(r.origin, scale(r.dir, h.t)))
                                    })
                                } else {
                                    nd.depth
                                };
                                let object = behind.map(|(q, _)| full_index[q]);
                                out.push(sample(SampleKind::Hidden, scale(radiance, nd.weight), depth, object));
                            }
                            if nd.kind != SampleKind::Shadow {
                                pixel = add(pixel, nd.rgb);
                            }
                            out.push(sample(nd.kind, nd.rgb, nd.depth, nd.object));
                        });
                    }
                    image_row[i as usize] = pixel;
                }
                bar.inc(1);
                // The rows' samples held so far, counted twice: they are gathered later into one
                // list reserved once, and the rows' memory stays with the allocator until the
                // process ends (a 143×101 render had peaked at 1.12× its 32 MiB budget when they
                // were counted once). Trimmed first: a row's vector had held up to twice what
                // it filled.
                out.shrink_to_fit();
                let bytes = 2 * out.len() * std::mem::size_of::<Sample>();
                let total = held.fetch_add(bytes as u64, std::sync::atomic::Ordering::Relaxed) + bytes as u64;
                crate::budget::check("camera", what(), total as f64 + bands)?;
                Ok((out, image_row))
            })
            .collect::<Result<_>>()?;
        let instantaneous = Bands::of(
            (0..3)
                .map(|k| Array2::from_shape_fn((height, width), |(j, i)| rows[j].1[i][k]))
                .collect(),
        );
        // Reserved once, so gathering never doubles the list.
        let mut samples = Vec::with_capacity(rows.iter().map(|r| r.0.len()).sum());
        for (row, _) in rows {
            samples.extend(row);
        }
        let held = crate::budget::hold(2.0 * (samples.len() * std::mem::size_of::<Sample>()) as f64);
        Ok(FirstPass {
            samples,
            instantaneous,
            margin: self.camera.margin(),
            _held: std::sync::Arc::new(held),
        })
    }
}

/// The documented sample-list file: CSV with a header
/// `kind,x,y,r,g,b,depth,object,weight,layer,direct,mirror` (object and layer empty for the background
/// and the stationary layer, depth `inf` for the background, direct 0 or 1, mirror empty unless
/// the object is seen by one reflection off a stationary plane).
pub fn to_csv(samples: &[Sample]) -> Result<String> {
    // A line is at most about 200 bytes (kind, two coordinates, five numbers of up to 24
    // characters, two ids; whitted's longest is 131): checked, and reserved once so the text
    // never doubles while it grows.
    crate::budget::check(
        "samples",
        format!("{} typed samples", samples.len()),
        samples.len() as f64 * CSV_LINE_BYTES as f64,
    )?;
    let mut s = String::with_capacity(64 + samples.len() * CSV_LINE_BYTES);
    s.push_str("kind,x,y,r,g,b,depth,object,weight,layer,direct,mirror\n");
    for p in samples {
        let kind = serde_json::to_value(p.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let obj = p.object.map(|o| o.to_string()).unwrap_or_default();
        let layer = p.layer.map(|o| o.to_string()).unwrap_or_default();
        let mirror = p.mirror.map(|o| o.to_string()).unwrap_or_default();
        let _ = writeln!(
            s,
            "{kind},{},{},{:e},{:e},{:e},{},{obj},{:e},{layer},{},{mirror}",
            p.x, p.y, p.rgb[0], p.rgb[1], p.rgb[2], p.depth, p.weight, p.direct as u8
        );
    }
    Ok(s)
}
