//! Where the paper's method errs, predicted without a reference (THEORY §6.7), on the pixels
//! something moving can reach.
//!
//! Two estimates, and the larger counts. The probes (`render::Renderer::probe_pixels`) compare
//! what the camera sees at a few instants with what the paper's own model asserts then (its
//! layers moved along their paths, a split layer's regions each along its own), so they catch
//! turning faces, changing shading, refractions, seams between regions whose paths part,
//! shadows and reflections that do not follow the object, and background the instant never saw,
//! without the noise a moving edge would add. The silhouette sweep (`aliasing`) measures what
//! stage 1's point samples miss at silhouettes, an error too brief for the probes. Where two
//! moving layers meet, the merge's own error lies outside the model, so there the estimate is at
//! least the probes' mean against the paper's value, `|Ī_K − I_paper|`; where a layer was split,
//! at least the part of that disagreement the probes' own sampling error cannot explain.

use super::{Blurred, Processed};
use crate::error::{Error, Result};
use crate::geometry::rms;
use crate::render::{Causes, LayerModel, PixelProbe, Renderer};
use crate::scene::Scene;
use ndarray::Array2;

/// Probes per pixel unless told otherwise: enough that a moving edge's probes are a few pixels
/// apart on the paths of the built-in scenes, few enough to cost a small share of a reference.
pub const DEFAULT_PROBES: usize = 8;

/// How many times more probes a pixel gets when its first probes see a moving shadow, a moving
/// object indirectly, or two moving objects.
pub(crate) const REFINE: usize = 4;

/// Most probes per pixel a prediction may take.
pub const MAX_PROBES: usize = 256;

/// A predicted error map of the paper's method, and what it was made from.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// Predicted `|I_paper − I_true|` per pixel (RMS over R, G, B, linear light); zero where
    /// nothing moving touches the pixel.
    pub error: Array2<f64>,
    /// Each probed pixel's radiance variation over the probes (see [`PixelProbe::variation`]);
    /// zero elsewhere.
    pub variation: Array2<f64>,
    /// Each probed pixel's jumps' root-sum-square (see [`PixelProbe::jumps`]); zero elsewhere.
    pub jumps: Array2<f64>,
    /// Each pixel's causes (see [`Causes`]).
    pub causes: Array2<u8>,
    /// Pixels probed.
    pub probed: usize,
    /// Probes per probed pixel (`REFINE` times as many where a moving shadow, a moving object
    /// seen indirectly or two moving objects show).
    pub probes: usize,
}

impl Prediction {
    /// Pixels (in frame order) whose predicted error exceeds `tolerance`.
    pub fn above(&self, tolerance: f64) -> Vec<(usize, usize)> {
        self.error
            .indexed_iter()
            .filter(|(_, &e)| e > tolerance)
            .map(|((y, x), _)| (x, y))
            .collect()
    }
}

/// Predicts the error of the paper's result `processed` on `scene` with `probes` probes per
/// pixel (1 … [`MAX_PROBES`]) on every pixel something moving touches. Pixels whose probes see a
/// moving shadow, a moving object indirectly or two moving objects get `REFINE` times as many,
/// unless their first estimate already exceeds `decided` (the hybrid's tolerance: more probes
/// would not change its choice).
pub fn predict(scene: &Scene, processed: &Processed, probes: usize, decided: Option<f64>) -> Result<Prediction> {
    if probes == 0 || probes > MAX_PROBES {
        return Err(Error::invalid("probes", probes, format!("1 … {MAX_PROBES}")));
    }
    let (h, w) = processed.merged.time.dim();
    let (touched, overlap) = touched(scene, processed, (h, w));
    let split = split_support(processed, (h, w));
    let pixels: Vec<(usize, usize)> = touched
        .indexed_iter()
        .filter(|(_, &t)| t)
        .map(|((y, x), _)| (x, y))
        .collect();
    // The probes' rays, refinement included, are refused past a reference's ray budget before any
    // is traced.
    let rays = pixels.len() as f64 * probes as f64 * (1 + REFINE) as f64;
    if rays > crate::render::MAX_REFERENCE_RAYS {
        return Err(Error::invalid(
            "probes",
            probes,
            format!(
                "at most {:.1e} probe rays: {} pixels × {probes} probes (× {} where refined) is {rays:.2e}",
                crate::render::MAX_REFERENCE_RAYS,
                pixels.len(),
                1 + REFINE
            ),
        ));
    }
    let model = LayerModel {
        layers: &processed.layers,
        regions: processed.reports.iter().map(|r| r.paths.as_slice()).collect(),
    };
    let paper = &processed.merged.rgb;
    let value = |(x, y): (usize, usize)| [paper[0][[y, x]], paper[1][[y, x]], paper[2][[y, x]]];
    let found = probe_and_refine(scene, &model, &pixels, probes, |n, probe| {
        let (x, y) = pixels[n];
        decided.is_none_or(|e| estimate(probe, probe.causes, value((x, y)), split[[y, x]]) <= e)
    })?;
    let mut out = Prediction {
        error: Array2::zeros((h, w)),
        variation: Array2::zeros((h, w)),
        jumps: Array2::zeros((h, w)),
        causes: Array2::zeros((h, w)),
        probed: pixels.len(),
        probes,
    };
    let silhouettes = super::aliasing::silhouette_error(scene, processed, &pixels)?;
    for ((&(x, y), probe), silhouette) in pixels.iter().zip(&found).zip(&silhouettes) {
        let mut causes = probe.causes;
        if overlap[[y, x]] {
            causes.0 |= Causes::OVERLAP;
        }
        out.error[[y, x]] = estimate(probe, causes, value((x, y)), split[[y, x]]).max(rms(*silhouette));
        out.variation[[y, x]] = probe.variation;
        out.jumps[[y, x]] = probe.jumps;
        out.causes[[y, x]] = causes.0;
    }
    Ok(out)
}

/// `probes` probes of every listed pixel, then `REFINE` times as many at those whose first
/// probes saw a moving shadow, a moving object indirectly or two moving objects (the model's
/// error there comes and goes within the exposure) and for which `undecided(index, probe)` holds.
fn probe_and_refine(
    scene: &Scene,
    model: &LayerModel,
    pixels: &[(usize, usize)],
    probes: usize,
    undecided: impl Fn(usize, &PixelProbe) -> bool,
) -> Result<Vec<PixelProbe>> {
    let renderer = Renderer::new(scene);
    let mut found = renderer.probe_pixels(pixels, probes, model)?;
    let busy: Vec<usize> = (0..pixels.len())
        .filter(|&n| found[n].causes.0 != 0 && undecided(n, &found[n]))
        .collect();
    let again: Vec<(usize, usize)> = busy.iter().map(|&n| pixels[n]).collect();
    let refined = renderer.probe_pixels(&again, (probes * REFINE).min(MAX_PROBES), model)?;
    for (&n, probe) in busy.iter().zip(refined) {
        found[n] = probe;
    }
    Ok(found)
}

/// One pixel's estimate from its probes (see the module docs): the model's error, as an upper
/// estimate `ē + V̂_d/K` (the probes' mean of `d_k = I(t_k) − M(t_k)` is within `V_d/K` of the
/// time mean of `d`, its total variation `V_d` estimated from below by the probes' own), and,
/// where stage 2 did what the model does not follow, the probes' disagreement with the paper's
/// value, `|Ī_K − I_paper|`. Where two moving layers meet (`causes` has [`Causes::OVERLAP`]) the
/// merge's rules are outside the model and the whole disagreement counts. Where a layer was
/// blurred in regions (`split`), the part the probes' own sampling error cannot explain counts,
/// `|Ī_K − I_paper| − V̂/K`: midpoint probes are within `V/K` of the pixel centre's exposure.
fn estimate(probe: &PixelProbe, causes: Causes, paper: [f64; 3], split: bool) -> f64 {
    let probes = probe.probes.max(1) as f64;
    let model = rms(probe.model) + probe.model_variation / probes;
    let disagreement = rms([0, 1, 2].map(|c| probe.mean[c] - paper[c]));
    if causes.has(Causes::OVERLAP) {
        model.max(disagreement)
    } else if split {
        model.max(disagreement - probe.variation / probes)
    } else {
        model
    }
}

/// The pixels a layer blurred in regions reaches: its blurred time, gain or loss (the shadows and
/// reflections it carries) or its instantaneous coverage, grown by one pixel (a seam's crack can
/// be empty of all of them).
fn split_support(p: &Processed, (h, w): (usize, usize)) -> Array2<bool> {
    let mut split = Array2::from_elem((h, w), false);
    for ((b, l), r) in p.blurred.iter().zip(&p.layers).zip(&p.reports).skip(1) {
        if r.regions <= 1 {
            continue;
        }
        let (x0, y0) = b.origin;
        for ((y, x), &t) in b.time.indexed_iter() {
            if t > 0.0 || carries_light(b, (y, x)) {
                split[[y + y0, x + x0]] = true;
            }
        }
        ndarray::Zip::from(&mut split)
            .and(&l.coverage)
            .for_each(|s, &c| *s |= c > 0.0);
    }
    grown(&split)
}

/// The pixels something moving touches: where stage 2 put a moving layer's blurred time, gain or
/// loss, or its instantaneous coverage, and where [`reach`] says the objects, their mirror images
/// and their shadows on planes go (which stage 2's paths need not follow: an object coming
/// towards the camera grows), grown by one pixel for the probes' pinhole centres; every pixel when
/// the camera moves. And the pixels two or more moving layers share.
fn touched(scene: &Scene, p: &Processed, (h, w): (usize, usize)) -> (Array2<bool>, Array2<bool>) {
    if scene.camera.motion.is_some() {
        return (Array2::from_elem((h, w), true), layers_sharing(p, (h, w)));
    }
    let mut seen = reach(scene, (h, w));
    for b in &p.blurred[1..] {
        let (x0, y0) = b.origin;
        for ((y, x), &t) in b.time.indexed_iter() {
            if t > 0.0 || carries_light(b, (y, x)) {
                seen[[y + y0, x + x0]] = true;
            }
        }
    }
    for l in &p.layers[1..] {
        ndarray::Zip::from(&mut seen)
            .and(&l.coverage)
            .for_each(|s, &c| *s |= c > 0.0);
    }
    (grown(&seen), layers_sharing(p, (h, w)))
}

/// Whether blurred layer `b` adds or takes light at its pixel `(y, x)` (a shadow or reflection).
fn carries_light(b: &Blurred, (y, x): (usize, usize)) -> bool {
    (0..3).any(|k| b.gain[k][[y, x]] != 0.0 || b.loss[k][[y, x]] != 0.0)
}

/// Pixels where two or more moving layers have blurred time.
fn layers_sharing(p: &Processed, (h, w): (usize, usize)) -> Array2<bool> {
    let mut count = Array2::<u8>::zeros((h, w));
    for b in &p.blurred[1..] {
        let (x0, y0) = b.origin;
        for ((y, x), &t) in b.time.indexed_iter() {
            if t > 0.0 {
                count[[y + y0, x + x0]] = count[[y + y0, x + x0]].saturating_add(1);
            }
        }
    }
    count.mapv(|c| c > 1)
}

/// `mask` grown by one pixel (8-neighbourhood).
pub fn grown(mask: &Array2<bool>) -> Array2<bool> {
    let (h, w) = mask.dim();
    Array2::from_shape_fn((h, w), |(y, x)| {
        (y.saturating_sub(1)..(y + 2).min(h)).any(|yy| (x.saturating_sub(1)..(x + 2).min(w)).any(|xx| mask[[yy, xx]]))
    })
}

/// Times at which [`reach`] places the objects: enough that consecutive boxes overlap for the
/// built-in scenes' speeds, and a small cost (corners × planes per time).
const REACH_TIMES: usize = 64;

/// Pixels a moving object may cover during the exposure, directly, in a stationary planar mirror,
/// or as a shadow on a stationary plane: at 65 times over the shutter's window (`REACH_TIMES` + 1),
/// the image bounding box of the object's bounding corners (a sphere's circumscribed cube, else
/// its outline points; the projection of the convex hull is the hull of the projections), of
/// their reflections in each stationary reflecting plane, and of their shadows from each light on
/// each stationary plane, each box grown by two pixels.
pub fn reach(scene: &Scene, (h, w): (usize, usize)) -> Array2<bool> {
    use crate::geometry::{add, dot, scale, sub};
    use crate::scene::Shape;
    let mut out = Array2::from_elem((h, w), false);
    let Ok(shutter) = scene.exposure() else {
        return out;
    };
    let camera = crate::render::Projector::new(scene);
    let (w0, w1) = shutter.window();
    let planes: Vec<([f64; 3], [f64; 3], bool)> = scene
        .objects
        .iter()
        .filter(|o| !o.moves())
        .filter_map(|o| match o.shape {
            Shape::Plane { point, normal } => {
                let pose = o.pose(w0);
                Some((pose.apply(point), pose.rotate(normal), o.material.reflection > 0.0))
            }
            _ => None,
        })
        .collect();
    let mut fill = |pts: &[[f64; 2]]| {
        if pts.is_empty() {
            return;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in pts {
            (x0, y0, x1, y1) = (x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1]));
        }
        let clamp = |v: f64, n: usize| v.clamp(0.0, n as f64) as usize;
        let (a0, a1) = (clamp(x0 - 2.0, w), clamp(x1 + 3.0, w));
        let (b0, b1) = (clamp(y0 - 2.0, h), clamp(y1 + 3.0, h));
        out.slice_mut(ndarray::s![b0..b1, a0..a1]).fill(true);
    };
    for o in scene.objects.iter().filter(|o| o.moves()) {
        let corners: Vec<[f64; 3]> = match o.shape {
            Shape::Sphere { centre, radius } => (0..8)
                .map(|c| [0, 1, 2].map(|k| centre[k] + if c >> k & 1 == 1 { radius } else { -radius }))
                .collect(),
            _ => o.shape.outline_points(),
        };
        for step in 0..=REACH_TIMES {
            let t = w0 + (w1 - w0) * step as f64 / REACH_TIMES as f64;
            let (pose, frame) = (o.pose(t), camera.frame(t));
            let world: Vec<[f64; 3]> = corners.iter().map(|c| pose.apply(*c)).collect();
            let seen = |pts: &[[f64; 3]]| -> Vec<[f64; 2]> {
                pts.iter().filter_map(|p| camera.project_from(&frame, *p)).collect()
            };
            fill(&seen(&world));
            for (q, n, mirror) in &planes {
                let nn = scale(*n, 1.0 / dot(*n, *n).sqrt());
                if *mirror {
                    let images: Vec<[f64; 3]> = world
                        .iter()
                        .map(|p| sub(*p, scale(nn, 2.0 * dot(sub(*p, *q), nn))))
                        .collect();
                    fill(&seen(&images));
                }
                for light in &scene.lights {
                    let shadows: Vec<[f64; 3]> = world
                        .iter()
                        .filter_map(|p| {
                            let d = sub(*p, light.position);
                            let denom = dot(d, nn);
                            let s = dot(sub(*q, light.position), nn) / denom;
                            (denom.abs() > 1e-12 && s >= 1.0).then(|| add(light.position, scale(d, s)))
                        })
                        .collect();
                    fill(&seen(&shadows));
                }
            }
        }
    }
    out
}
