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
//! region of interest only. A moving camera blurs the stationary layer too, with the image path
//! of the point seen at the image centre.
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
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tolerance: 5e-6,
            max_variance: 0.5,
            region: 24,
            path_steps: 256,
            focal_plane: None,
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
}

/// Runs stage 1's sample pass and stage 2 on a scene.
pub fn process(scene: &Scene, settings: &Settings) -> Result<Processed> {
    crate::error::positive("tolerance", settings.tolerance)?;
    crate::error::positive("max-variance", settings.max_variance)?;
    let renderer = Renderer::new(scene);
    let instantaneous = renderer.render();
    let samples = renderer.samples()?;
    let moving: Vec<bool> = scene.objects.iter().map(|o| o.moves()).collect();
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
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
    Ok(Processed {
        instantaneous,
        layers,
        blurred,
        merged,
        reports,
    })
}

/// A layer's bands in the order they are convolved: R, G, B, coverage, coverage·depth, gain
/// R, G, B, loss R, G, B.
fn bands_of(layer: &Layer) -> Vec<Array2<f64>> {
    let zc = ndarray::Zip::from(&layer.coverage)
        .and(&layer.depth)
        .map_collect(|c, z| if *c > 0.0 && z.is_finite() { c * z } else { 0.0 });
    let mut v: Vec<Array2<f64>> = layer.rgb.to_vec();
    v.push(layer.coverage.clone());
    v.push(zc);
    v.extend(layer.gain.iter().cloned());
    v.extend(layer.loss.iter().cloned());
    v
}

fn blurred_of(bands: &[Array2<f64>], stationary_depth: Option<&Array2<f64>>) -> Blurred {
    let depth = ndarray::Zip::from(&bands[3]).and(&bands[4]).map_collect(|c, zc| {
        // Below 1e-9 coverage the ratio is round-off: treat the layer as absent.
        if *c > 1e-9 {
            zc / c
        } else {
            f64::INFINITY
        }
    });
    Blurred {
        rgb: [bands[0].clone(), bands[1].clone(), bands[2].clone()],
        time: bands[3].clone(),
        depth: match stationary_depth {
            Some(d) => d.clone(),
            None => depth,
        },
        gain: [bands[5].clone(), bands[6].clone(), bands[7].clone()],
        loss: [bands[8].clone(), bands[9].clone(), bands[10].clone()],
    }
}

/// The smallest rectangle holding every non-zero value of `bands` (`None` if all are zero).
fn support(bands: &[Array2<f64>]) -> Option<Rect> {
    let (h, w) = bands[0].dim();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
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
        focal_plane: settings
            .focal_plane
            .map(|cutoff| crate::psf::FocalPlaneSpec {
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
    let bands = bands_of(layer);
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
    let Some(roi) = support(&bands) else {
        return Ok((blurred_of(&bands, layer.object.is_none().then_some(&layer.depth)), report));
    };
    let steps = settings.path_steps.max(2);
    let coc_at = |z: f64| {
        scene
            .camera
            .lens
            .map_or(0.0, |l| if z.is_finite() { l.coc_radius_px(z, scene.camera.fov, scene.camera.height) } else { 0.0 })
    };
    // Regions and the path of each one's representative point.
    let mut jobs: Vec<(Rect, Vec<[f64; 3]>, f64)> = vec![];
    match layer.object {
        None => {
            // The stationary layer moves only with the camera; its defocus varies with depth,
            // so a lens alone is left to the reference (documented in the report).
            if scene.camera.motion.is_none() {
                return Ok((blurred_of(&bands, Some(&layer.depth)), report));
            }
            let (cx, cy) = (roi.x0 + roi.w / 2, roi.y0 + roi.h / 2);
            let z = layer.depth[[cy, cx]];
            let z = if z.is_finite() { z } else { 1e6 };
            let path = r.surface_path(None, [cx as f64 + 0.5, cy as f64 + 0.5], z, steps);
            jobs.push((roi, path.unwrap_or_default(), 0.0));
        }
        Some(i) => {
            let (path, variance) = r.image_path(i, steps)?.unwrap_or((vec![], f64::INFINITY));
            report.variance = variance;
            let z_ref = mean_depth(layer, roi);
            if variance <= settings.max_variance && !path.is_empty() {
                jobs.push((roi, path, coc_at(z_ref)));
            } else {
                let s = settings.region.max(4);
                for y0 in (roi.y0..roi.y0 + roi.h).step_by(s) {
                    for x0 in (roi.x0..roi.x0 + roi.w).step_by(s) {
                        let tile = Rect {
                            x0,
                            y0,
                            w: s.min(roi.x0 + roi.w - x0),
                            h: s.min(roi.y0 + roi.h - y0),
                        };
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
                        let Some(p) = path.filter(|p| !p.is_empty()) else { continue };
                        let z = if cw > 0.0 { sz / cw } else { z_ref };
                        jobs.push((tile, p, coc_at(z)));
                    }
                }
            }
        }
    }
    report.regions = jobs.len();
    let (h, w) = bands[0].dim();
    let mut acc: Vec<Array2<f64>> = (0..bands.len()).map(|_| Array2::zeros((h, w))).collect();
    for (tile, path, coc) in &jobs {
        report.travel = report.travel.max(travel(path));
        let psf = path_psf(scene, path, t_ref, *coc, settings)?;
        let kernel = Kernel::from_psf(&psf)?;
        report.psf_size = (
            report.psf_size.0.max(kernel.size().0),
            report.psf_size.1.max(kernel.size().1),
        );
        let (out, plan) = crate::convolve::convolve_auto(&bands, &kernel, Boundary::Zero, Some(*tile), settings.tolerance, costs)?;
        let engine = plan.choice.name().to_string();
        if !report.engines.contains(&engine) {
            report.engines.push(engine);
        }
        for (a, o) in acc.iter_mut().zip(out) {
            *a += &o;
        }
    }
    let stationary_depth = layer.object.is_none().then_some(&layer.depth);
    Ok((blurred_of(&acc, stationary_depth), report))
}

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
