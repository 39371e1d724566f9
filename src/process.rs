//! Stage 2, the motion-blur processor (NOTES §1, paper figure 6): the instantaneous image's
//! samples grouped into layers, each moving layer blurred with its own PSF, and the layers merged
//! by the time-and-depth buffer ([`crate::composite`]).
//!
//! Per moving object the PSF is the motion PSF of its image path `r'(t)` (its reference point
//! projected through the moving camera at [`Settings::path_steps`] times, joined piecewise
//! linearly; the PSF engine integrates time into pixels exactly on that path) under the scene's
//! shutter, cascaded with the thin lens's defocus disc at the object's depth and the optional
//! focal-plane shutter. R, G, B, the time band, the depth band and the gain and loss bands are
//! convolved together through the planner ([`crate::convolve::convolve_auto`]) on the layer's
//! region of interest only. A moving camera or a thin lens blurs the stationary layer too, by
//! regions of [`Settings::region`] pixels, each with the path and circle of confusion of its own
//! mean surface point (parallax and depth make the stationary layer space-variant).
//!
//! An object whose space-variance figure exceeds [`Settings::max_variance`] pixels (rotation,
//! perspective) is split into square regions of [`Settings::region`] pixels, each blurred with the
//! PSF of the path of its own coverage-weighted mean surface point (piecewise space-invariant);
//! the report says so.

use crate::composite::{merge, Blurred, Merged};
use crate::convolve::{planner, Boundary, Kernel, Rect};
use crate::error::Result;
use crate::motion::PathSpec;
use crate::render::Renderer;
use crate::samples::Layer;
use crate::scene::Scene;
use crate::spec::Model;
use ndarray::Array2;

/// Processor settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Convolution error tolerance relative to each band's peak (the planner's budget).
    pub tolerance: f64,
    /// Largest space-variance figure (pixels) for which one PSF serves the whole object.
    pub max_variance: f64,
    /// Side of a region (pixels) when an object is split.
    pub region: usize,
    /// Time steps of the image paths.
    pub path_steps: usize,
    /// Focal-plane shutter cut-off `d` (cycles per pixel), if any.
    pub focal_plane: Option<f64>,
    /// Largest border rendered around the frame for content moving into it, pixels.
    pub max_overscan: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tolerance: 5e-6,
            max_variance: 0.5,
            region: 24,
            path_steps: 256,
            focal_plane: None,
            max_overscan: 128,
        }
    }
}

/// How one layer was blurred.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerReport {
    /// Object index (`None`: the stationary layer).
    pub object: Option<usize>,
    /// Object name.
    pub name: String,
    /// Space-variance figure, pixels.
    pub variance: f64,
    /// Regions blurred (1: one PSF for the object).
    pub regions: usize,
    /// Largest PSF `(width, height)` used.
    pub psf_size: (usize, usize),
    /// Engines the planner chose (distinct, in order of first use).
    pub engines: Vec<String>,
    /// Path length of the reference point, pixels.
    pub travel: f64,
}

/// Everything stage 2 produced.
#[derive(Debug, Clone)]
pub struct Processed {
    /// The instantaneous image (R, G, B).
    pub instantaneous: Vec<Array2<f64>>,
    /// The layers before blurring.
    pub layers: Vec<Layer>,
    /// The layers after blurring (stationary first).
    pub blurred: Vec<Blurred>,
    /// The merged, blurred image.
    pub merged: Merged,
    /// Per layer, how it was blurred.
    pub reports: Vec<LayerReport>,
    /// Pixels rendered around the frame (see [`overscan`]).
    pub margin: usize,
}

/// Runs stage 1's sample pass and stage 2 on a scene.
pub fn process(scene: &Scene, settings: &Settings) -> Result<Processed> {
    crate::error::positive("tolerance", settings.tolerance)?;
    crate::error::positive("max-variance", settings.max_variance)?;
    let margin = overscan(scene, settings)?;
    let renderer = Renderer::with_margin(scene, margin);
    let samples = renderer.samples()?;
    let moving: Vec<bool> = scene.objects.iter().map(|o| o.moves()).collect();
    let (w, h) = renderer.size();
    let layers = crate::samples::layers(&samples, &moving, w, h);
    let costs = planner::Costs::load_or_default();
    let mut reports = vec![];
    let mut blurred = vec![];
    for layer in &layers {
        let (b, report) = blur_layer(&renderer, scene, layer, settings, &costs)?;
        blurred.push(b);
        reports.push(report);
    }
    let merged = merge(&blurred[0], &blurred[1..]);
    // Back to the frame asked for.
    let (fw, fh) = (scene.camera.width as usize, scene.camera.height as usize);
    let crop = |a: &Array2<f64>| {
        a.slice(ndarray::s![margin..margin + fh, margin..margin + fw])
            .to_owned()
    };
    let crop3 = |a: &[Array2<f64>; 3]| [crop(&a[0]), crop(&a[1]), crop(&a[2])];
    let instantaneous = Renderer::new(scene).render();
    Ok(Processed {
        instantaneous,
        layers: layers
            .iter()
            .map(|l| Layer {
                object: l.object,
                rgb: crop3(&l.rgb),
                coverage: crop(&l.coverage),
                depth: crop(&l.depth),
                gain: crop3(&l.gain),
                loss: crop3(&l.loss),
            })
            .collect(),
        blurred: blurred.iter().map(|b| b.crop(margin, margin, fw, fh)).collect(),
        merged: Merged {
            rgb: crop3(&merged.rgb),
            time: crop(&merged.time),
        },
        reports,
        margin,
    })
}

/// The border (pixels) to render around the frame so that what moves into it during the
/// exposure — content revealed by a moving camera, objects entering from outside — is in the
/// layers: the largest image displacement over the exposure of any moving object's reference
/// point, and with a moving camera of the frame's corners and centre (near the look-at distance
/// and at infinity), plus with a thin lens the largest circle of confusion, capped at
/// [`Settings::max_overscan`].
pub fn overscan(scene: &Scene, settings: &Settings) -> Result<usize> {
    let r = Renderer::new(scene);
    let steps = 32;
    let mut far = 0.0f64;
    let mut widen = |path: &[[f64; 3]]| {
        if let Some(p0) = path.iter().find(|p| p[0] >= r.instant()).or(path.first()) {
            for p in path {
                far = far.max((p[1] - p0[1]).abs()).max((p[2] - p0[2]).abs());
            }
        }
    };
    for (i, o) in scene.objects.iter().enumerate() {
        if o.moves() {
            if let Some((path, _)) = r.image_path(i, steps)? {
                widen(&path);
            }
        }
    }
    if scene.camera.motion.is_some() {
        let c = &scene.camera;
        let z_look = crate::scene::norm(crate::scene::sub(c.look_at, c.position));
        let (w, h) = (c.width as f64, c.height as f64);
        for px in [[0.0, 0.0], [w, 0.0], [0.0, h], [w, h], [w / 2.0, h / 2.0]] {
            for z in [z_look, FAR] {
                if let Some(path) = r.surface_path(None, px, z, steps) {
                    widen(&path);
                }
            }
        }
    }
    // A lens spreads every point over its circle of confusion: the border must hold the
    // largest one in the scene (objects' reference points, and the background at infinity).
    if let Some(l) = &scene.camera.lens {
        let c = &scene.camera;
        let coc = |z: f64| {
            if z > 0.0 {
                l.coc_radius_px(z, c.fov, c.height)
            } else {
                0.0
            }
        };
        let mut widest = coc(FAR);
        for o in &scene.objects {
            if let Some(p) = o.shape.reference_point() {
                widest = widest.max(coc(r.depth_of(o.pose(r.instant()).apply(p))));
            }
        }
        far += widest;
    }
    Ok(if far > 0.0 {
        ((far.ceil() as usize) + 1).min(settings.max_overscan)
    } else {
        0
    })
}

/// A layer's bands inside `win`, in the order they are convolved: R, G, B, coverage,
/// coverage·depth, gain R, G, B, loss R, G, B.
fn bands_in(layer: &Layer, win: Rect) -> Vec<Array2<f64>> {
    let cut = |a: &Array2<f64>| {
        a.slice(ndarray::s![win.y0..win.y0 + win.h, win.x0..win.x0 + win.w])
            .to_owned()
    };
    let cov = cut(&layer.coverage);
    let zc = ndarray::Zip::from(&cov)
        .and(
            layer
                .depth
                .slice(ndarray::s![win.y0..win.y0 + win.h, win.x0..win.x0 + win.w]),
        )
        .map_collect(|c, z| if *c > 0.0 && z.is_finite() { c * z } else { 0.0 });
    let mut v: Vec<Array2<f64>> = layer.rgb.iter().map(cut).collect();
    v.push(cov);
    v.push(zc);
    v.extend(layer.gain.iter().map(cut));
    v.extend(layer.loss.iter().map(cut));
    v
}

/// The blurred layer from its convolved bands over window `win` (for the stationary layer its
/// own unblurred depth, `stationary_depth` over the same window).
fn blurred_of(bands: Vec<Array2<f64>>, win: Rect, stationary_depth: Option<Array2<f64>>) -> Blurred {
    let depth = stationary_depth.unwrap_or_else(|| {
        ndarray::Zip::from(&bands[3]).and(&bands[4]).map_collect(|c, zc| {
            // Below 1e-9 coverage the ratio is round-off: treat the layer as absent.
            if *c > 1e-9 {
                zc / c
            } else {
                f64::INFINITY
            }
        })
    });
    let mut b = bands.into_iter();
    let mut next = || b.next().expect("eleven bands");
    Blurred {
        origin: (win.x0, win.y0),
        rgb: [next(), next(), next()],
        time: next(),
        depth: {
            next();
            depth
        },
        gain: [next(), next(), next()],
        loss: [next(), next(), next()],
    }
}

/// The smallest rectangle holding every non-zero value of the layer's bands (`None` if all
/// are zero).
fn support(layer: &Layer) -> Option<Rect> {
    let (h, w) = layer.coverage.dim();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    let bands = layer
        .rgb
        .iter()
        .chain([&layer.coverage])
        .chain(&layer.gain)
        .chain(&layer.loss);
    for b in bands {
        for ((y, x), v) in b.indexed_iter() {
            if *v != 0.0 {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x + 1);
                y1 = y1.max(y + 1);
            }
        }
    }
    (x1 > x0).then_some(Rect {
        x0,
        y0,
        w: x1 - x0,
        h: y1 - y0,
    })
}

/// The PSF of an image path `[(t, x, y)]` under the scene's shutter, with a defocus disc of
/// `coc` pixels radius and the settings' focal-plane shutter.
fn path_psf(scene: &Scene, path: &[[f64; 3]], t_ref: f64, coc: f64, settings: &Settings) -> Result<crate::psf::Psf> {
    let model = Model {
        motion: Some(PathSpec::Keyframes { points: path.to_vec() }),
        shutter: Some(scene.shutter.clone()),
        disc: (coc > 0.0).then_some(crate::psf::DiscSpec { radius: coc }),
        focal_plane: settings.focal_plane.map(|cutoff| crate::psf::FocalPlaneSpec {
            cutoff,
            half_width: None,
        }),
        reference: Some(t_ref),
    };
    crate::psf::build(&model, &crate::psf::Options::default())
}

fn travel(path: &[[f64; 3]]) -> f64 {
    path.windows(2)
        .map(|p| (p[1][1] - p[0][1]).hypot(p[1][2] - p[0][2]))
        .sum()
}

/// Blurs one layer (the stationary one only when the camera moves or has a lens).
fn blur_layer(
    r: &Renderer,
    scene: &Scene,
    layer: &Layer,
    settings: &Settings,
    costs: &planner::Costs,
) -> Result<(Blurred, LayerReport)> {
    let name = layer
        .object
        .map_or("stationary".to_string(), |i| scene.objects[i].name.clone());
    let mut report = LayerReport {
        object: layer.object,
        name,
        variance: 0.0,
        regions: 0,
        psf_size: (1, 1),
        engines: vec![],
        travel: 0.0,
    };
    let t_ref = r.instant();
    let (fh, fw) = layer.coverage.dim();
    let frame = Rect {
        x0: 0,
        y0: 0,
        w: fw,
        h: fh,
    };
    // A layer left as it is: its bands over the whole frame (the stationary one) or nothing.
    let unblurred = |win: Rect| {
        let depth = layer.object.is_none().then(|| {
            layer
                .depth
                .slice(ndarray::s![win.y0..win.y0 + win.h, win.x0..win.x0 + win.w])
                .to_owned()
        });
        blurred_of(bands_in(layer, win), win, depth)
    };
    let Some(roi) = support(layer) else {
        let win = if layer.object.is_none() {
            frame
        } else {
            Rect {
                x0: 0,
                y0: 0,
                w: 0,
                h: 0,
            }
        };
        return Ok((unblurred(win), report));
    };
    let steps = settings.path_steps.max(2);
    let coc_at = |z: f64| {
        scene.camera.lens.map_or(0.0, |l| {
            if z.is_finite() {
                l.coc_radius_px(z, scene.camera.fov, scene.camera.height)
            } else {
                0.0
            }
        })
    };
    // Regions and the path of each one's representative point.
    let mut jobs: Vec<Job> = vec![];
    match layer.object {
        None => {
            // The stationary layer moves only with the camera and is defocused only by a lens;
            // both vary over the image (parallax, depth), so it is always blurred by regions,
            // each with the path and circle of confusion of its own mean surface point.
            if scene.camera.motion.is_none() && scene.camera.lens.is_none() {
                return Ok((unblurred(frame), report));
            }
            let (w0, w1) = scene.exposure()?.window();
            let s = settings.region.max(4);
            // At most ~8 circle-of-confusion bins on either side of the focus plane.
            let widest = layer
                .depth
                .iter()
                .map(|z| coc_at(if z.is_finite() { *z } else { FAR }))
                .fold(0.0, f64::max);
            let coc_step = COC_STEP.max(widest / 8.0);
            // The space-variance figure: how far each region's path strays from the first one's.
            let mut first_path: Option<Vec<[f64; 3]>> = None;
            for tile in tiles(roi, s) {
                let (px, py) = (
                    tile.x0 as f64 + tile.w as f64 / 2.0,
                    tile.y0 as f64 + tile.h as f64 / 2.0,
                );
                let depths: Vec<f64> = layer
                    .depth
                    .slice(ndarray::s![tile.y0..tile.y0 + tile.h, tile.x0..tile.x0 + tile.w])
                    .iter()
                    .copied()
                    .collect();
                let finite: Vec<f64> = depths.iter().copied().filter(|z| z.is_finite()).collect();
                // Mostly background: a point "at infinity" (far enough not to move with a
                // translating camera, and in focus as far as a lens focused nearer allows).
                let z = if 2 * finite.len() >= depths.len() {
                    finite.iter().sum::<f64>() / finite.len() as f64
                } else {
                    FAR
                };
                let path = if scene.camera.motion.is_some() {
                    match r.surface_path(None, [px, py], z, steps) {
                        Some(p) => p,
                        None => continue,
                    }
                } else {
                    vec![[w0, px, py], [w1, px, py]]
                };
                let c = first_path.get_or_insert_with(|| path.clone());
                let (a, b) = (c[0], path[0]);
                for (q, p) in c.iter().zip(&path) {
                    let d = ((p[1] - b[1]) - (q[1] - a[1])).hypot((p[2] - b[2]) - (q[2] - a[2]));
                    report.variance = report.variance.max(d);
                }
                match scene.camera.lens {
                    // Depth of field: the tile's pixels split by circle of confusion into
                    // bins of `COC_STEP` px, each bin blurred with its own disc.
                    Some(lens) => {
                        let mut bins: Vec<(i64, Vec<bool>)> = vec![];
                        for y in tile.y0..tile.y0 + tile.h {
                            for x in tile.x0..tile.x0 + tile.w {
                                let z = layer.depth[[y, x]];
                                let z = if z.is_finite() { z } else { FAR };
                                // Signed bin: negative in front of the focus plane, so the
                                // bins sort near to far.
                                let b = (coc_at(z) / coc_step).round() as i64;
                                let b = if z < lens.focus_distance { -b } else { b };
                                let k = match bins.iter().position(|e| e.0 == b) {
                                    Some(k) => k,
                                    None => {
                                        bins.push((b, vec![false; tile.w * tile.h]));
                                        bins.len() - 1
                                    }
                                };
                                bins[k].1[(y - tile.y0) * tile.w + (x - tile.x0)] = true;
                            }
                        }
                        for (b, mask) in bins {
                            jobs.push(Job {
                                rect: tile,
                                path: path.clone(),
                                coc: b.unsigned_abs() as f64 * coc_step,
                                mask: Some(mask),
                                slice: Some(b),
                            });
                        }
                    }
                    None => jobs.push(Job {
                        rect: tile,
                        path,
                        coc: 0.0,
                        mask: None,
                        slice: None,
                    }),
                }
            }
        }
        Some(i) => {
            let (path, variance) = r.image_path(i, steps)?.unwrap_or((vec![], f64::INFINITY));
            report.variance = variance;
            let z_ref = mean_depth(layer, roi);
            if variance <= settings.max_variance && !path.is_empty() {
                jobs.push(Job {
                    rect: roi,
                    path,
                    coc: coc_at(z_ref),
                    mask: None,
                    slice: None,
                });
            } else {
                let s = settings.region.max(4);
                for tile in tiles(roi, s) {
                    // Coverage-weighted mean pixel and depth of the tile.
                    let (mut cw, mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0, 0.0);
                    for y in tile.y0..tile.y0 + tile.h {
                        for x in tile.x0..tile.x0 + tile.w {
                            let c = layer.coverage[[y, x]];
                            if c > 0.0 && layer.depth[[y, x]].is_finite() {
                                cw += c;
                                sx += c * (x as f64 + 0.5);
                                sy += c * (y as f64 + 0.5);
                                sz += c * layer.depth[[y, x]];
                            }
                        }
                    }
                    let has_adjust = layer.gain.iter().chain(&layer.loss).any(|b| {
                        b.slice(ndarray::s![tile.y0..tile.y0 + tile.h, tile.x0..tile.x0 + tile.w])
                            .iter()
                            .any(|v| *v != 0.0)
                    });
                    let path = if cw > 0.0 {
                        r.surface_path(Some(i), [sx / cw, sy / cw], sz / cw, steps)
                    } else if has_adjust {
                        Some(path.clone()) // only reflections here: the object's own path
                    } else {
                        continue;
                    };
                    let Some(p) = path.filter(|p| !p.is_empty()) else {
                        continue;
                    };
                    let z = if cw > 0.0 { sz / cw } else { z_ref };
                    jobs.push(Job {
                        rect: tile,
                        path: p,
                        coc: coc_at(z),
                        mask: None,
                        slice: None,
                    });
                }
            }
        }
    }
    report.regions = jobs.len();
    // Every job's kernel, and the window all their outputs fall in: each job's rectangle grown by
    // where its content can land (`rect + [−anchor, size − 1 − anchor]`), clipped to the frame.
    let mut kernels = Vec::with_capacity(jobs.len());
    let mut win: Option<(usize, usize, usize, usize)> = None;
    for job in &jobs {
        report.travel = report.travel.max(travel(&job.path));
        let kernel = Kernel::from_psf(&path_psf(scene, &job.path, t_ref, job.coc, settings)?)?;
        let ((kw, kh), (ax, ay), t) = (kernel.size(), kernel.anchor, job.rect);
        let c = (
            t.x0.saturating_sub(ax),
            t.y0.saturating_sub(ay),
            (t.x0 + t.w + kw - 1 - ax).min(fw),
            (t.y0 + t.h + kh - 1 - ay).min(fh),
        );
        win = Some(win.map_or(c, |u| (u.0.min(c.0), u.1.min(c.1), u.2.max(c.2), u.3.max(c.3))));
        kernels.push(kernel);
    }
    let Some((wx0, wy0, wx1, wy1)) = win else {
        return Ok((unblurred(frame), report));
    };
    let win = Rect {
        x0: wx0,
        y0: wy0,
        w: wx1 - wx0,
        h: wy1 - wy0,
    };
    let bands = bands_in(layer, win);
    let (h, w) = (win.h, win.w);
    let mut acc: Vec<Array2<f64>> = (0..bands.len()).map(|_| Array2::zeros((h, w))).collect();
    // Depth slices (stationary layer under a lens): R, G, B and coverage per slice, composited
    // front to back below.
    let mut slices: Vec<(i64, Vec<Array2<f64>>)> = vec![];
    for (job, kernel) in jobs.iter().zip(&kernels) {
        let (kw, kh) = kernel.size();
        let (ax, ay) = kernel.anchor;
        report.psf_size = (report.psf_size.0.max(kw), report.psf_size.1.max(kh));
        // Convolve on the job's own crop (window coordinates), so no full-size band is made.
        let t = Rect {
            x0: job.rect.x0 - win.x0,
            y0: job.rect.y0 - win.y0,
            ..job.rect
        };
        let (cx0, cy0) = (t.x0.saturating_sub(ax), t.y0.saturating_sub(ay));
        let cx1 = (t.x0 + t.w + kw - 1 - ax).min(w);
        let cy1 = (t.y0 + t.h + kh - 1 - ay).min(h);
        let local: Vec<Array2<f64>> = bands
            .iter()
            .map(|b| {
                let mut l = Array2::zeros((cy1 - cy0, cx1 - cx0));
                for y in t.y0..t.y0 + t.h {
                    for x in t.x0..t.x0 + t.w {
                        if job.mask.as_ref().is_none_or(|m| m[(y - t.y0) * t.w + (x - t.x0)]) {
                            l[[y - cy0, x - cx0]] = b[[y, x]];
                        }
                    }
                }
                l
            })
            .collect();
        let roi = Rect {
            x0: t.x0 - cx0,
            y0: t.y0 - cy0,
            w: t.w,
            h: t.h,
        };
        let (out, plan) =
            crate::convolve::convolve_auto(&local, kernel, Boundary::Zero, Some(roi), settings.tolerance, costs)?;
        let engine = plan.choice.name().to_string();
        if !report.engines.contains(&engine) {
            report.engines.push(engine);
        }
        let target = match job.slice {
            None => &mut acc,
            Some(key) => {
                let k = match slices.iter().position(|e| e.0 == key) {
                    Some(k) => k,
                    None => {
                        slices.push((key, (0..4).map(|_| Array2::zeros((h, w))).collect()));
                        slices.len() - 1
                    }
                };
                &mut slices[k].1
            }
        };
        for (a, o) in target.iter_mut().zip(out) {
            let mut window = a.slice_mut(ndarray::s![cy0..cy1, cx0..cx1]);
            window += &o;
        }
    }
    if !slices.is_empty() {
        // Layered depth of field: each slice, blurred with its own disc, covers the slices behind
        // it by its blurred coverage (front-to-back "over"). Where a near slice's blurred edge
        // leaves some of the pixel uncovered, the surface behind it is unknown (the stationary
        // layer has no hidden samples behind stationary objects): that share takes the mean
        // colour of the slices behind the front one (or of the front one itself where nothing
        // is behind it), so a blurred silhouette fades into its own background, not into black.
        slices.sort_by_key(|e| e.0);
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
    let stationary_depth = layer.object.is_none().then(|| {
        layer
            .depth
            .slice(ndarray::s![win.y0..win.y0 + win.h, win.x0..win.x0 + win.w])
            .to_owned()
    });
    Ok((blurred_of(acc, win, stationary_depth), report))
}

/// One convolution of a layer: a rectangle (optionally only the pixels of `mask` in it, row-major
/// over the rectangle), the image path its content follows, and its circle of confusion.
struct Job {
    rect: Rect,
    path: Vec<[f64; 3]>,
    coc: f64,
    mask: Option<Vec<bool>>,
    /// Depth slice (signed circle-of-confusion bin) for layered depth of field.
    slice: Option<i64>,
}

/// Narrowest circle-of-confusion bin the stationary layer is split into, pixels.
const COC_STEP: f64 = 0.25;

/// `roi` cut into squares of side `s` (the last row and column narrower).
fn tiles(roi: Rect, s: usize) -> Vec<Rect> {
    let mut out = vec![];
    for y0 in (roi.y0..roi.y0 + roi.h).step_by(s) {
        for x0 in (roi.x0..roi.x0 + roi.w).step_by(s) {
            out.push(Rect {
                x0,
                y0,
                w: s.min(roi.x0 + roi.w - x0),
                h: s.min(roi.y0 + roi.h - y0),
            });
        }
    }
    out
}

/// Depth standing for "at infinity" (background pixels), scene units.
const FAR: f64 = 1e9;

fn mean_depth(layer: &Layer, roi: Rect) -> f64 {
    let (mut cw, mut sz) = (0.0, 0.0);
    for y in roi.y0..roi.y0 + roi.h {
        for x in roi.x0..roi.x0 + roi.w {
            let c = layer.coverage[[y, x]];
            if c > 0.0 && layer.depth[[y, x]].is_finite() {
                cw += c;
                sz += c * layer.depth[[y, x]];
            }
        }
    }
    if cw > 0.0 {
        sz / cw
    } else {
        f64::INFINITY
    }
}
