//! One layer blurred: its jobs' kernels, the window of the frame all their outputs land in, each
//! job convolved on its own crop through the planner, and the results summed (or, for depth
//! slices, merged front to back by [`super::merge::composite_slices`]).

use super::merge::{composite_slices, Blurred};
use super::regions::{object_jobs, stationary_jobs, Job};
use super::settings::{LayerReport, Settings};
use crate::bands::Bands;
use crate::convolve::planner::Planner;
use crate::convolve::{Boundary, Kernel, Problem, Rect};
use crate::error::Result;
use crate::psf::{build, DiscSpec, FocalPlaneSpec, Model, Options, PathSpec, Psf, ShutterSpec};
use crate::render::{Layer, Projector};
use crate::scene::Scene;
use ndarray::Array2;

/// Blurs one layer (the stationary one only when the camera moves or has a lens).
pub fn blur_layer(
    camera: &Projector,
    scene: &Scene,
    layer: &Layer,
    settings: &Settings,
) -> Result<(Blurred, LayerReport)> {
    let name = match (layer.object, layer.mirror) {
        (None, _) => "stationary".to_string(),
        (Some(i), None) => scene.objects[i].name.clone(),
        (Some(i), Some(m)) => format!("{} in {}", scene.objects[i].name, scene.objects[m].name),
    };
    let mut report = LayerReport {
        object: layer.object,
        name,
        variance: 0.0,
        regions: 0,
        psf_size: (1, 1),
        engines: vec![],
        travel: 0.0,
        multiply_adds: 0.0,
        paths: vec![],
    };
    let (fh, fw) = layer.coverage.dim();
    let frame = Rect {
        x0: 0,
        y0: 0,
        w: fw,
        h: fh,
    };
    let Some(roi) = support(layer) else {
        // Nothing to blur: the stationary layer as it is over the frame, a moving one empty.
        let win = if layer.object.is_none() {
            frame
        } else {
            Rect { w: 0, h: 0, ..frame }
        };
        return Ok((unblurred(layer, win), report));
    };
    let jobs = match layer.object {
        None if scene.camera.motion.is_none() && scene.camera.lens.is_none() => {
            return Ok((unblurred(layer, frame), report));
        }
        None => stationary_jobs(camera, scene, layer, roi, settings, &mut report)?,
        Some(i) => object_jobs(camera, scene, layer, i, roi, settings, &mut report)?,
    };
    let jobs = match camera.timing() {
        Some(t) => {
            let frame = super::bands::Frame {
                window: scene.exposure()?.window(),
                instant: camera.instant(),
                size: camera.size(),
            };
            super::bands::curtain_bands(jobs, &t, settings, frame)
        }
        None => jobs,
    };
    check_kernel_memory(scene, layer, &jobs)?;
    let mut kernels = Vec::with_capacity(jobs.len());
    let mut win: Option<Rect> = None;
    let mut kept = Vec::with_capacity(jobs.len());
    let undelayed = window_of(scene, camera)?;
    for job in jobs {
        report.travel = report.travel.max(travel(&job.path));
        let window = undelayed.delayed(job.delay);
        let psf = path_psf(window, &job.path, camera.instant(), job.coc, settings)?;
        // Under a curtain a late band's content may have left the images altogether.
        if !lands_in(job.rect, &psf, (fw, fh)) {
            continue;
        }
        let mut kernel = Kernel::from_psf(&psf)?;
        if let Some(lines) = job.lines {
            only_reaching(&mut kernel, job.rect, lines);
        }
        let landed = landing(job.rect, &kernel, (fw, fh));
        win = Some(win.map_or(landed, |u| union(u, landed)));
        kernels.push(kernel);
        kept.push(job);
    }
    let jobs = kept;
    report.regions = jobs.len();
    report.paths = region_paths(camera, layer, &jobs);
    let Some(win) = win else {
        return Ok((unblurred(layer, frame), report));
    };
    // The kernels live through the convolutions: held, so each convolution's own check counts
    // them (a 28 × 17 frame under six 1877² defocus kernels had peaked at 1.31× its largest
    // prediction).
    let kernel_bytes: usize = kernels.iter().map(|k| k.size().0 * k.size().1 * 8).sum();
    let _kernels_held = crate::budget::hold(kernel_bytes as f64);
    let acc = convolve_jobs(layer, &jobs, &kernels, win, settings, &mut report)?;
    let stationary_depth = layer.object.is_none().then(|| cut(&layer.depth, win));
    Ok((blurred_of(acc, win, stationary_depth), report))
}

/// Whether any content of `rect` lands inside `bounds` through `psf` (whose displacement zero
/// may lie off its support).
fn lands_in(rect: Rect, psf: &Psf, bounds: (usize, usize)) -> bool {
    let o = psf.origin();
    let (w, h) = (psf.weights().ncols() as f64, psf.weights().nrows() as f64);
    let fits = |start: usize, len: usize, origin: f64, size: f64, bound: usize| {
        let lo = start as f64 - origin.floor();
        let hi = (start + len) as f64 - 1.0 + (size - 1.0 - origin.floor());
        hi >= 0.0 && lo < bound as f64
    };
    fits(rect.x0, rect.w, o[0], w, bounds.0) && fits(rect.y0, rect.h, o[1], h, bounds.1)
}

/// Where the content of `rect` can land through `kernel` (`rect + [−anchor, size − 1 − anchor]`),
/// clipped to `(0, 0)`–`bounds`.
fn landing(rect: Rect, kernel: &Kernel, bounds: (usize, usize)) -> Rect {
    let ((kw, kh), (ax, ay)) = (kernel.size(), kernel.anchor);
    let x0 = rect.x0.saturating_sub(ax);
    let y0 = rect.y0.saturating_sub(ay);
    let x1 = (rect.x0 + rect.w + kw - 1 - ax).min(bounds.0);
    let y1 = (rect.y0 + rect.h + kh - 1 - ay).min(bounds.1);
    Rect {
        x0,
        y0,
        w: x1 - x0,
        h: y1 - y0,
    }
}

/// The smallest rectangle holding both.
fn union(a: Rect, b: Rect) -> Rect {
    let (x0, y0) = (a.x0.min(b.x0), a.y0.min(b.y0));
    let (x1, y1) = ((a.x0 + a.w).max(b.x0 + b.w), (a.y0 + a.h).max(b.y0 + b.h));
    Rect {
        x0,
        y0,
        w: x1 - x0,
        h: y1 - y0,
    }
}

/// `a` inside `win`.
fn cut(a: &Array2<f64>, win: Rect) -> Array2<f64> {
    a.slice(ndarray::s![win.y0..win.y0 + win.h, win.x0..win.x0 + win.w])
        .to_owned()
}

/// Refuses, before any kernel is made, a layer whose kernels would pass the memory budget or
/// [`MAX_LAYER_KERNEL_CELLS`]: they
/// are all held until the layer is convolved, each about its job's path box grown by its defocus
/// disc (8 bytes a cell), and the largest one's PSF beside it while it is made. An object almost
/// at the lens had rasterised discs of 3000 px, one per region, for minutes past the budget.
fn check_kernel_memory(scene: &Scene, layer: &Layer, jobs: &[Job]) -> Result<()> {
    let cells = |j: &Job| {
        let (lo, hi) = j
            .path
            .iter()
            .fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
                ([lo[0].min(p[1]), lo[1].min(p[2])], [hi[0].max(p[1]), hi[1].max(p[2])])
            });
        let span = |k: usize| if hi[k] >= lo[k] { hi[k] - lo[k] } else { 0.0 };
        (span(0) + 2.0 * j.coc + 3.0) * (span(1) + 2.0 * j.coc + 3.0)
    };
    let total: f64 = jobs.iter().map(cells).sum();
    let largest = jobs.iter().map(cells).fold(0.0, f64::max);
    let whose = match layer.object {
        None => "the stationary layer's (camera motion and lens)".to_string(),
        Some(i) => format!("object `{}`'s", scene.objects[i].name),
    };
    let what = format!(
        "{} kernels for {whose} regions, the largest about {:.0}×{:.0} cells",
        jobs.len(),
        largest.sqrt(),
        largest.sqrt()
    );
    if total > MAX_LAYER_KERNEL_CELLS {
        return Err(crate::error::Error::invalid(
            "kernels",
            what,
            format!(
                "kernels of at most {MAX_LAYER_KERNEL_CELLS:.0e} cells in all for one layer ({total:.2e} here: a smaller aperture, a lens focused nearer the objects, objects farther from the lens, or slower motion)"
            ),
        ));
    }
    crate::budget::check("kernels", what, (total + largest) * 8.0)
}

/// The most kernel cells one layer may rasterise and convolve with (see [`check_kernel_memory`]):
/// far above any scene whose blur is a few percent of its frame (640×480 under discs of 50 px in
/// a hundred regions is 10⁶), far below the 1.4·10⁹ of an object 0.01 units from the lens.
pub const MAX_LAYER_KERNEL_CELLS: f64 = 2e8;

/// A layer left as it is over `win`: the stationary layer keeps its own depth.
fn unblurred(layer: &Layer, win: Rect) -> Blurred {
    let depth = layer.object.is_none().then(|| cut(&layer.depth, win));
    blurred_of(bands_in(layer, win), win, depth)
}

/// Every job convolved on its own crop (window coordinates, so no full-size band is made) and
/// summed into the window; depth slices go to their own accumulators and are merged front to
/// back.
fn convolve_jobs(
    layer: &Layer,
    jobs: &[Job],
    kernels: &[Kernel],
    win: Rect,
    settings: &Settings,
    report: &mut LayerReport,
) -> Result<Bands> {
    let bands = bands_in(layer, win);
    let (h, w) = (win.h, win.w);
    let mut acc = Bands::zeros(bands.len(), (h, w));
    // Depth slices (stationary layer under a lens): R, G, B and coverage per slice.
    let mut slices: Vec<(i64, Bands)> = vec![];
    for (job, kernel) in jobs.iter().zip(kernels) {
        let (kw, kh) = kernel.size();
        report.psf_size = (report.psf_size.0.max(kw), report.psf_size.1.max(kh));
        let local_rect = Rect {
            x0: job.rect.x0 - win.x0,
            y0: job.rect.y0 - win.y0,
            ..job.rect
        };
        let crop = landing(local_rect, kernel, (w, h));
        // Only the bands with content in the job's rectangle are convolved (an object's own
        // layer rarely has gain, a mirror image never has colour): a zero band's result is zero.
        let live = live_bands(&bands, job, local_rect);
        if live.is_empty() {
            continue;
        }
        report.multiply_adds += (local_rect.w * local_rect.h) as f64 * kernel.nonzeros() as f64 * live.len() as f64;
        let local = crop_bands(&bands, &live, job, local_rect, crop);
        let roi = Rect {
            x0: local_rect.x0 - crop.x0,
            y0: local_rect.y0 - crop.y0,
            w: local_rect.w,
            h: local_rect.h,
        };
        // A curtain's band keeps only its lines: the rest of its output is not computed.
        let at = [win.x0 + crop.x0, win.y0 + crop.y0];
        let clip = job.lines.map(|l| band_clip(l, at, (crop.w, crop.h)));
        let problem = Problem::clipped(&local, kernel.clone(), Boundary::Zero, Some(roi), clip)?;
        let plan = plan_as_all_bands(&problem, bands.len(), settings);
        let mut out = problem.assemble(plan.run(&problem)?);
        if let Some(l) = job.lines {
            keep_lines(&mut out, l, at);
        }
        if !report.engines.contains(&plan.choice) {
            report.engines.push(plan.choice);
        }
        let target = match job.slice {
            None => &mut acc,
            Some(key) => {
                let k = match slices.iter().position(|e| e.0 == key) {
                    Some(k) => k,
                    None => {
                        slices.push((key, Bands::zeros(4, (h, w))));
                        slices.len() - 1
                    }
                };
                &mut slices[k].1
            }
        };
        let mut target: Vec<_> = target.bands_mut().collect();
        for (&k, o) in live.iter().zip(&out) {
            // A depth slice keeps R, G, B and coverage only.
            if let Some(a) = target.get_mut(k) {
                let mut window = a.slice_mut(ndarray::s![crop.y0..crop.y0 + crop.h, crop.x0..crop.x0 + crop.w]);
                window += o;
            }
        }
    }
    if !slices.is_empty() {
        slices.sort_by_key(|e| e.0);
        composite_slices(&mut acc, &slices);
    }
    Ok(acc)
}

/// Zeroes the weights of `kernel` that carry no source line of `rect` into the output lines a
/// curtain's band keeps (a displacement outside `[lo − last, hi − 1 − first]` along the travel):
/// they could only write pixels the band discards, so the result is unchanged and a band of a
/// long path costs its own lines' share of the kernel (the sparse engine skips zeros).
fn only_reaching(kernel: &mut Kernel, rect: Rect, lines: super::regions::Lines) {
    let (first, last) = if lines.vertical {
        (rect.y0, rect.y0 + rect.h - 1)
    } else {
        (rect.x0, rect.x0 + rect.w - 1)
    };
    let (lo, hi) = (lines.lo as i64 - last as i64, lines.hi as i64 - 1 - first as i64);
    let anchor = if lines.vertical {
        kernel.anchor.1
    } else {
        kernel.anchor.0
    } as i64;
    for ((y, x), w) in kernel.weights.indexed_iter_mut() {
        let d = if lines.vertical { y } else { x } as i64 - anchor;
        if d < lo || d > hi {
            *w = 0.0;
        }
    }
}

/// The part of a `size` window whose pixel `(0, 0)` is image pixel `at` that holds `lines`
/// (window coordinates; the whole window across the travel).
fn band_clip(lines: super::regions::Lines, at: [usize; 2], size: (usize, usize)) -> Rect {
    let (first, extent) = if lines.vertical {
        (at[1], size.1)
    } else {
        (at[0], size.0)
    };
    let lo = lines.lo.saturating_sub(first).min(extent);
    let hi = lines.hi.saturating_sub(first).min(extent).max(lo);
    match lines.vertical {
        true => Rect {
            x0: 0,
            y0: lo,
            w: size.0,
            h: hi - lo,
        },
        false => Rect {
            x0: lo,
            y0: 0,
            w: hi - lo,
            h: size.1,
        },
    }
}

/// Zeroes every pixel of `out` (bands whose pixel `(0, 0)` is image pixel `at`) outside the
/// output lines a curtain's band keeps.
fn keep_lines(out: &mut Bands, lines: super::regions::Lines, at: [usize; 2]) {
    for mut band in out.bands_mut() {
        for ((y, x), v) in band.indexed_iter_mut() {
            let line = if lines.vertical { at[1] + y } else { at[0] + x };
            if line < lines.lo || line >= lines.hi {
                *v = 0.0;
            }
        }
    }
}

/// The bands (indices) with a non-zero pixel of the job in `rect`.
fn live_bands(bands: &Bands, job: &Job, rect: Rect) -> Vec<usize> {
    let inside = |x: usize, y: usize| {
        job.mask
            .as_ref()
            .is_none_or(|m| m[(y - rect.y0) * rect.w + (x - rect.x0)])
    };
    (0..bands.len())
        .filter(|&k| {
            let b = &bands[k];
            (rect.y0..rect.y0 + rect.h).any(|y| (rect.x0..rect.x0 + rect.w).any(|x| b[[y, x]] != 0.0 && inside(x, y)))
        })
        .collect()
}

/// The plan the planner makes for `problem` as if it had `bands` bands: the layer's plan does
/// not depend on which of its bands are zero in a job, so neither do its results' bits (each
/// band is convolved on its own, and the source norms are maxima over the bands, which zero
/// bands do not change).
fn plan_as_all_bands(problem: &Problem, bands: usize, settings: &Settings) -> crate::convolve::planner::Plan {
    let shape = crate::convolve::planner::Shape {
        out: (problem.out.w, problem.out.h),
        bands,
        source: problem.norms,
    };
    let facts = crate::convolve::planner::KernelFacts::with_stride(&problem.kernel, problem.stride().cloned());
    Planner::new(settings.costs).plan_shape(shape, &facts, settings.relative_error)
}

/// The job's pixels of the `live` bands (its mask's, if any) in `crop`-sized arrays, at
/// `rect`'s place.
fn crop_bands(bands: &Bands, live: &[usize], job: &Job, rect: Rect, crop: Rect) -> Bands {
    Bands::of(
        live.iter()
            .map(|&k| &bands[k])
            .map(|b| {
                let mut l = Array2::zeros((crop.h, crop.w));
                for y in rect.y0..rect.y0 + rect.h {
                    for x in rect.x0..rect.x0 + rect.w {
                        if job
                            .mask
                            .as_ref()
                            .is_none_or(|m| m[(y - rect.y0) * rect.w + (x - rect.x0)])
                        {
                            l[[y - crop.y0, x - crop.x0]] = b[[y, x]];
                        }
                    }
                }
                l
            })
            .collect(),
    )
}

/// A layer's bands inside `win`, in the order they are convolved: R, G, B, coverage,
/// coverage·depth, gain R, G, B, loss R, G, B.
fn bands_in(layer: &Layer, win: Rect) -> Bands {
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
    Bands::of(v)
}

/// The blurred layer from its convolved bands over window `win` (for the stationary layer its
/// own unblurred depth, `stationary_depth` over the same window).
fn blurred_of(bands: Bands, win: Rect, stationary_depth: Option<Array2<f64>>) -> Blurred {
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
    // R, G, B | coverage | coverage·depth (its ratio to coverage is `depth`) | gain | loss.
    let mut planes = bands.into_planes();
    assert_eq!(planes.len(), 11, "a layer convolves eleven bands");
    let loss = Bands::of(planes.split_off(8));
    let gain = Bands::of(planes.split_off(5));
    planes.truncate(4);
    let time = planes.pop().expect("the coverage band");
    Blurred {
        origin: (win.x0, win.y0),
        rgb: Bands::of(planes),
        time,
        depth,
        gain,
        loss,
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

/// The window a layer's content is seen through before a curtain's delay: the scene's shutter,
/// spread by the aperture's chords when the slit stands in front of the film (THEORY §4.3;
/// tabulated at [`SPREAD_KNOTS`] points, once per layer). Each job delays it by its own band's
/// delay.
fn window_of(scene: &Scene, camera: &Projector) -> Result<ShutterSpec> {
    match camera.timing() {
        Some(t) if t.spread_time() > 0.0 => scene.shutter.spread(0.0, t.spread_time(), SPREAD_KNOTS),
        _ => Ok(scene.shutter.clone()),
    }
}

/// Knots of a window spread by the aperture (see [`ShutterSpec::spread`]).
pub(crate) const SPREAD_KNOTS: usize = 257;

/// The PSF of an image path `[(t, x, y)]` under `window`, with a defocus disc of `coc` pixels
/// radius and the settings' focal-plane shutter.
fn path_psf(window: ShutterSpec, path: &[[f64; 3]], t_ref: f64, coc: f64, settings: &Settings) -> Result<Psf> {
    let model = Model {
        motion: Some(PathSpec::Keyframes { points: path.to_vec() }),
        shutter: Some(window),
        disc: (coc > 0.0).then_some(DiscSpec { radius: coc }),
        gauss: None,
        focal_plane: settings.focal_plane.map(|cutoff| FocalPlaneSpec {
            cutoff,
            half_width: None,
        }),
        reference: Some(t_ref),
    };
    build(&model, &Options::default())
}

/// A moving layer's regions and their paths in frame pixels, when it was split into plain regions
/// (no depth slices, masks or curtain bands, whose timing the probes' model does not follow).
fn region_paths(camera: &Projector, layer: &Layer, jobs: &[Job]) -> Vec<crate::render::RegionPath> {
    let plain = |j: &Job| j.mask.is_none() && j.slice.is_none() && j.lines.is_none() && j.delay == 0.0;
    if layer.object.is_none() || jobs.len() < 2 || camera.timing().is_some() || !jobs.iter().all(plain) {
        return vec![];
    }
    let m = camera.margin() as f64;
    jobs.iter()
        .map(|j| {
            let r = j.rect;
            crate::render::RegionPath {
                bounds: [
                    r.x0 as f64 - m,
                    r.y0 as f64 - m,
                    (r.x0 + r.w) as f64 - m,
                    (r.y0 + r.h) as f64 - m,
                ],
                path: j.path.iter().map(|p| [p[0], p[1] - m, p[2] - m]).collect(),
            }
        })
        .collect()
}

fn travel(path: &[[f64; 3]]) -> f64 {
    path.windows(2)
        .map(|p| (p[1][1] - p[0][1]).hypot(p[1][2] - p[0][2]))
        .sum()
}
