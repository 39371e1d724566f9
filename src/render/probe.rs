//! Probes of the exposure (THEORY §6.7): a few pinhole rays per pixel at fixed instants spread
//! over the exposure, each compared with what the paper's method assumes the pixel shows at that
//! instant. Stage 2 convolves each layer with a pixel-integrated PSF, which is the same as moving
//! the layer's nearest-neighbour reconstruction along the object's image path and integrating
//! over time; so at instant `t` the model shows, at pixel `p`, each moving layer's pixel under
//! `p − Δ(t)` (the body point the probe sees, projected at the instant, for the object the probe
//! hits; the object's reference-point displacement for the others; for a layer stage 2 split into
//! regions, each region's own path, so that seams where the paths part show), composited front
//! to back over the stationary layer, plus the gains and minus the losses moved the same way. A probe's
//! difference from that model value is the model's own error at that instant: zero where the
//! method is exact, and nonzero where a surface turns or its shading changes, where stage 1's
//! point samples miss part of a silhouette, where a shadow or a reflection does not follow the
//! object's path, or where the stationary layer lacks what the motion reveals. Stage 2 turns the
//! probes into a predicted error map (`blur::predict`); no reference is involved.

use super::intersect::Ray;
use super::layers::Layer;
use super::shade::{Branch, SampleKind};
use super::{Frame, Renderer};
use crate::error::Result;
use crate::geometry::{add, rms, scale, sub, Rigid, V3};
use rayon::prelude::*;

/// Why the paper's method may err at a pixel beyond what its model shows (bit flags).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Causes(pub u8);

impl Causes {
    /// A moving object seen indirectly: reflected in, or refracted through, a stationary surface.
    pub(crate) const INDIRECT: u8 = 1;
    /// A shadow cast by a moving object.
    pub(crate) const SHADOW: u8 = 2;
    /// Two or more moving objects as the primary surface over the exposure (their depth order
    /// may change, which the time-and-depth merge cannot follow).
    pub(crate) const OVERLAP: u8 = 8;

    /// Whether cause `bit` is set.
    pub fn has(self, bit: u8) -> bool {
        self.0 & bit != 0
    }
}

/// What the probes of one pixel saw.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PixelProbe {
    /// Mean radiance (linear RGB) over the probes: a K-sample estimate of the pixel's exposure.
    pub mean: V3,
    /// `Σ_k |I(t_{k+1}) − I(t_k)|` (RMS over R, G, B): a lower estimate of the total variation of
    /// the pixel's radiance over the exposure, which bounds stratified sampling's error (THEORY §6.7).
    pub variation: f64,
    /// `√(Σ_k |I(t_{k+1}) − I(t_k)|²)` (RMS over R, G, B): the jumps' root-sum-square, which
    /// bounds stratified sampling's RMS error over its jitter (THEORY §6.7).
    pub jumps: f64,
    /// Mean over the probes of `I(t_k) − M(t_k)`, the probe against the paper's model at the same
    /// instant (see the module docs): an estimate of the paper's error at the pixel.
    pub model: V3,
    /// `Σ_k |d_{k+1} − d_k|` (RMS over R, G, B) over consecutive probes with a model value, `d_k =
    /// I(t_k) − M(t_k)`: a lower estimate of the total variation of the model's error over the
    /// exposure, so `model` is within about `model_variation / probes` of its time mean.
    pub model_variation: f64,
    /// What the probes saw that the model may not follow.
    pub causes: Causes,
    /// Probes taken: `mean` is within `V/probes` of the pixel centre's exposure, `V` the
    /// radiance's total variation (each probe sits at its share's midpoint; THEORY §6.7).
    pub probes: usize,
}

/// Stage 1's layers over the frame, as the paper's model moves them (see the module docs).
pub struct LayerModel<'l> {
    /// The stationary layer first, then one per moving object (as `render::layers` makes them),
    /// cropped to the frame.
    pub layers: &'l [Layer],
    /// Per layer (missing or empty: not split), the regions stage 2 blurred it in, each along its
    /// own path: the model moves each region's pixels along that path, as stage 2 did.
    pub regions: Vec<&'l [RegionPath]>,
}

/// A rectangle of a layer that stage 2 blurred along its own path (a region of THEORY §6.2).
#[derive(Debug, Clone, PartialEq)]
pub struct RegionPath {
    /// `[x0, y0, x1, y1]` in frame pixels: the region holds the layer's pixels whose centres lie
    /// in `x0 ≤ x < x1`, `y0 ≤ y < y1`.
    pub bounds: [f64; 4],
    /// Image path `[t, x, y]` of the region's content in frame pixels, piecewise linear in `t`
    /// (increasing), as stage 2's PSF follows it.
    pub path: Vec<[f64; 3]>,
}

impl RegionPath {
    /// The path's position at `t` (its end positions outside its times).
    pub fn at(&self, t: f64) -> [f64; 2] {
        let p = &self.path;
        let Some(last) = p.last() else {
            return [0.0, 0.0];
        };
        if t <= p[0][0] {
            return [p[0][1], p[0][2]];
        }
        if t >= last[0] {
            return [last[1], last[2]];
        }
        let k = p.partition_point(|q| q[0] <= t).clamp(1, p.len() - 1);
        let (a, b) = (p[k - 1], p[k]);
        let f = (t - a[0]) / (b[0] - a[0]);
        [a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])]
    }

    fn holds(&self, [x, y]: [f64; 2]) -> bool {
        let [x0, y0, x1, y1] = self.bounds;
        x >= x0 && x < x1 && y >= y0 && y < y1
    }
}

/// Where each layer has moved since the instant, at one probe time.
struct Moved {
    /// Per layer: its reference point's displacement (`None` for the stationary layer and where
    /// there is none, see [`Renderer::displacement`]).
    layers: Vec<Option<[f64; 2]>>,
    /// Per layer, per region of [`LayerModel::regions`]: the region's displacement.
    regions: Vec<Vec<[f64; 2]>>,
}

/// Where a layer's content at a pixel came from at the instant: one cell of the cropped layers,
/// the cells a split layer's regions bring here (none: a seam's crack; several: regions whose
/// paths converge, which stage 2's sum of regions adds up), or `Outside` the frame then, when the
/// probe says nothing about the model.
#[derive(Clone, PartialEq)]
enum Source {
    One((usize, usize)),
    Regions(Vec<(usize, usize)>),
    Outside,
}

impl Source {
    fn cells(&self) -> &[(usize, usize)] {
        match self {
            Source::One(q) => std::slice::from_ref(q),
            Source::Regions(c) => c,
            Source::Outside => &[],
        }
    }
}

impl<'a> Renderer<'a> {
    /// Probes the listed `(column, row)` pixels at `k` instants, the midpoints of `k` equal
    /// shares of the shutter's weight (each delayed by the travelling curtain at the pixel's
    /// centre), with pinhole rays through the pixel centres, against the model of `model`.
    /// Deterministic; pixels in parallel.
    pub fn probe_pixels(&self, pixels: &[(usize, usize)], k: usize, model: &LayerModel) -> Result<Vec<PixelProbe>> {
        let shutter = self.scene.exposure()?;
        let timing = self.scene.camera.timing(self.camera.margin());
        let shares = shutter.stratum_midpoints(k);
        let instant = self.camera.instant();
        let at_instant = (self.poses(instant), self.camera.frame(instant));
        // Each layer's displacement at each probe time, shared by every pixel unless a curtain
        // gives each pixel its own times.
        let shared = timing
            .is_none()
            .then(|| self.displacements(model, &shares, &at_instant));
        Ok(pixels
            .par_iter()
            .map(|&(i, j)| {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                let delay = timing.map_or(0.0, |c| c.delay(x, y, None));
                let times: Vec<f64> = shares.iter().map(|t| t + delay).collect();
                let own;
                let moves = match &shared {
                    Some(d) => d,
                    None => {
                        own = self.displacements(model, &times, &at_instant);
                        &own
                    }
                };
                self.probe_pixel((i, j), &times, moves, &at_instant, model)
            })
            .collect())
    }

    /// Per time: each layer's displacement since the instant, and each of its regions'.
    fn displacements(&self, model: &LayerModel, times: &[f64], (poses, frame): &(Vec<Rigid>, Frame)) -> Vec<Moved> {
        let instant = self.camera.instant();
        times
            .iter()
            .map(|&t| Moved {
                layers: model
                    .layers
                    .iter()
                    .map(|l| {
                        l.object
                            .and_then(|o| self.displacement(o, l.mirror, t, &poses[o], frame))
                    })
                    .collect(),
                regions: model
                    .regions
                    .iter()
                    .map(|rs| {
                        rs.iter()
                            .map(|r| {
                                let (a, b) = (r.at(instant), r.at(t));
                                [b[0] - a[0], b[1] - a[1]]
                            })
                            .collect()
                    })
                    .collect(),
            })
            .collect()
    }

    /// One pixel's probes at `times`.
    fn probe_pixel(
        &self,
        (i, j): (usize, usize),
        times: &[f64],
        moves: &[Moved],
        at_instant: &(Vec<Rigid>, Frame),
        model: &LayerModel,
    ) -> PixelProbe {
        let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
        let mut out = PixelProbe::default();
        let mut previous: Option<V3> = None;
        let mut previous_d: Option<V3> = None;
        let mut primaries: Vec<usize> = vec![];
        for (&t, moved) in times.iter().zip(moves) {
            let poses = self.poses(t);
            let ray = self.camera.ray_from(&self.camera.frame(t), x, y, None);
            let (rgb, causes, primary) = self.walk_causes(&ray, &poses);
            out.causes.0 |= causes.0;
            out.mean = add(out.mean, rgb);
            if let Some(p) = previous {
                let jump = rms(sub(rgb, p));
                out.variation += jump;
                out.jumps += jump * jump;
            }
            previous = Some(rgb);
            let hit = primary.map(|(o, point)| {
                if self.moving[o] && !primaries.contains(&o) {
                    primaries.push(o);
                }
                (o, self.at_instant(o, point, &poses[o], at_instant))
            });
            // Content that was outside the frame at the instant is outside the cropped layers:
            // such a probe says nothing about the model.
            let d = self.model_at(model, (x, y), moved, hit).map(|m| sub(rgb, m));
            if let Some(d) = d {
                out.model = add(out.model, d);
                if let Some(e) = previous_d {
                    out.model_variation += rms(sub(d, e));
                }
            }
            previous_d = d;
        }
        if primaries.len() > 1 {
            out.causes.0 |= Causes::OVERLAP;
        }
        out.probes = times.len();
        let k = times.len().max(1) as f64;
        out.jumps = out.jumps.sqrt();
        out.mean = scale(out.mean, 1.0 / k);
        out.model = scale(out.model, 1.0 / k);
        out
    }

    /// The model's value at pixel centre `(x, y)` at a probe's time: `moved` holds each layer's
    /// and each region's displacement since the instant then, `hit` the object the probe sees and
    /// where that surface point was in the instant's image. `None` when that point, or the
    /// stationary surface behind the pixel, was outside the frame at the instant.
    fn model_at(
        &self,
        model: &LayerModel,
        (x, y): (f64, f64),
        moved: &Moved,
        hit: Option<(usize, Option<[f64; 2]>)>,
    ) -> Option<V3> {
        let layers = model.layers;
        let (h, w) = layers[0].coverage.dim();
        let cell = |p: [f64; 2]| {
            let (cx, cy) = (p[0].floor(), p[1].floor());
            (cx >= 0.0 && cy >= 0.0 && (cx as usize) < w && (cy as usize) < h).then_some((cy as usize, cx as usize))
        };
        let one = |p: [f64; 2]| cell(p).map_or(Source::Outside, Source::One);
        // A split layer's content comes from every region whose own path brings it here.
        let split = |n: usize| -> Option<Source> {
            let regions = model.regions.get(n).filter(|r| !r.is_empty())?;
            let cells = regions
                .iter()
                .zip(&moved.regions[n])
                .map(|(r, d)| (r, [x - d[0], y - d[1]]))
                .filter(|(r, q)| r.holds(*q))
                .filter_map(|(_, q)| cell(q))
                .collect();
            Some(Source::Regions(cells))
        };
        // Where each layer's content at this pixel sat at the instant.
        let source = |n: usize| -> Source {
            let l = &layers[n];
            match (l.object, hit) {
                (o, Some((seen, Some(then))))
                    if l.mirror.is_none() && (o == Some(seen) || (o.is_none() && !self.moving[seen])) =>
                {
                    split(n).unwrap_or_else(|| one(then))
                }
                (Some(_), _) => match moved.layers[n] {
                    Some(d) => split(n).unwrap_or_else(|| one([x - d[0], y - d[1]])),
                    None => Source::Outside,
                },
                (None, _) => one([x, y]),
            }
        };
        let stationary = &layers[0];
        let found: Vec<Source> = (0..layers.len()).map(source).collect();
        let s = *found[0].cells().first()?;
        if let Some((seen, _)) = hit {
            let own = (1..layers.len()).find(|&n| layers[n].object == Some(seen) && layers[n].mirror.is_none());
            if own.is_some_and(|n| found[n] == Source::Outside) {
                return None;
            }
        }
        let cells = |n: usize| found[n].cells();
        let sum = |n: usize, f: &dyn Fn((usize, usize)) -> f64| cells(n).iter().map(|&q| f(q)).sum::<f64>();
        // Moving layers visible in front of the stationary surface, front to back: (depth,
        // coverage, premultiplied colour), summed over the regions that land here.
        let mut front: Vec<(f64, f64, V3)> = (1..layers.len())
            .filter_map(|n| {
                let l = &layers[n];
                let q = *cells(n).first()?;
                let c = sum(n, &|q| l.coverage[q]);
                Some((l.depth[q], c, [0, 1, 2].map(|k| sum(n, &|q| l.rgb[k][q]))))
            })
            .filter(|(d, c, _)| *c > 0.0 && *d <= stationary.depth[s])
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (mut acc, mut covered) = ([0.0; 3], 0.0f64);
        for (_, c, rgb) in &front {
            acc = add(acc, scale(*rgb, 1.0 - covered));
            covered += (1.0 - covered) * c.min(1.0);
        }
        // Losses are fractions of the stationary light where they land (`render::Layer::loss`).
        let mut rest = [0, 1, 2].map(|k| stationary.rgb[k][s]);
        for (n, l) in layers.iter().enumerate().skip(1) {
            rest = [0, 1, 2].map(|k| rest[k] + sum(n, &|q| l.gain[k][q] - l.loss[k][q] * stationary.rgb[k][s]));
        }
        Some(add(acc, scale(rest.map(|v| v.max(0.0)), 1.0 - covered)))
    }

    /// The image displacement of object `o`'s reference point (reflected in the planar mirror
    /// `mirror`, if any) from the instant (where the object is in pose `then`, seen from `frame`)
    /// to time `t`, in pixels: the motion the paper's PSF gives the whole object or its mirror
    /// image. `None` for unbounded shapes, points behind the camera, or a mirror that is no plane.
    pub fn displacement(
        &self,
        o: usize,
        mirror: Option<usize>,
        t: f64,
        then: &Rigid,
        frame: &Frame,
    ) -> Option<[f64; 2]> {
        let reference = self.scene.objects[o].shape.reference_point()?;
        let image = |p: V3| -> Option<V3> {
            match mirror.map(|m| &self.scene.objects[m]) {
                None => Some(p),
                Some(m) => match m.shape {
                    crate::scene::Shape::Plane { point, normal } => {
                        let pose = m.pose(t);
                        Some(super::camera::mirror_point(p, pose.apply(point), pose.rotate(normal)))
                    }
                    _ => None,
                },
            }
        };
        let now = self.camera.project_from(
            &self.camera.frame(t),
            image(self.scene.objects[o].pose(t).apply(reference))?,
        )?;
        let before = self.camera.project_from(frame, image(then.apply(reference))?)?;
        Some([now[0] - before[0], now[1] - before[1]])
    }

    /// Object `o` at the instant, seen in detail: for each listed `(column, row)` pixel, an
    /// `m × m` grid of pinhole rays through sub-pixel centres (row by row), each `Some(radiance)`
    /// where the ray's primary surface is object `o` and `None` where it is not. What stage 1's
    /// coarser samples of a silhouette miss (`blur::aliasing`).
    pub(crate) fn object_detail(&self, o: usize, pixels: &[(usize, usize)], m: usize) -> Vec<Vec<Option<V3>>> {
        let instant = self.camera.instant();
        let (poses, frame) = (self.poses(instant), self.camera.frame(instant));
        pixels
            .par_iter()
            .map(|&(i, j)| {
                (0..m * m)
                    .map(|s| {
                        let x = i as f64 + ((s % m) as f64 + 0.5) / m as f64;
                        let y = j as f64 + ((s / m) as f64 + 0.5) / m as f64;
                        let ray = self.camera.ray_from(&frame, x, y, None);
                        match self.nearest(&ray, &poses) {
                            Some((seen, _)) if seen == o => Some(self.trace(&ray, self.scene.max_depth, &poses)),
                            _ => None,
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// A probe's radiance; whether its shading tree shows a moving object indirectly or a moving
    /// shadow; and its primary surface (object and the point hit), if any.
    fn walk_causes(&self, ray: &Ray, poses: &[Rigid]) -> (V3, Causes, Option<(usize, V3)>) {
        let (mut rgb, mut causes, mut primary) = ([0.0; 3], Causes::default(), None);
        self.walk(ray, self.scene.max_depth, poses, Branch::primary(1.0), &mut |node| {
            if node.kind == SampleKind::Shadow {
                if node.object.is_some_and(|o| self.moving[o]) {
                    causes.0 |= Causes::SHADOW;
                }
                return;
            }
            rgb = add(rgb, node.rgb);
            if node.layer.is_some() && !node.direct {
                causes.0 |= Causes::INDIRECT;
            }
            if node.kind == SampleKind::Opaque {
                primary = node.object.zip(node.point);
            }
        });
        (rgb, causes, primary)
    }

    /// Where object `o`'s surface point `point` (the object in pose `pose`) was in the instant's
    /// image, in pixels (`None` behind the camera).
    fn at_instant(&self, o: usize, point: V3, pose: &Rigid, (poses, frame): &(Vec<Rigid>, Frame)) -> Option<[f64; 2]> {
        let body = pose.to_local(point);
        self.camera.project_from(frame, poses[o].apply(body))
    }
}
