//! Under a travelling curtain (THEORY §4.3) each film line sees its own window, so a layer's
//! content lands where its path is at that line's time: a space-variant PSF. Each job's output
//! is cut into bands of lines across the travel, each blurred with the path under its own
//! delayed window; a band is as wide as keeps the displacement error of timing it at its centre within
//! [`Settings::band_displacement`] pixels, so a rolling shutter's lines under slow enough motion share
//! one band and fast motion gets a band per line (exact for `lines`).

use super::regions::{Job, Lines};
use super::settings::Settings;
use crate::convolve::Rect;
use crate::scene::Timing;

/// The exposure's window, the instant stage 1's image shows, and the images' size (margins
/// included): what cutting a job into bands needs besides the curtain.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    /// The scene's shutter window `(start, end)`.
    pub window: (f64, f64),
    /// The instant of the instantaneous image.
    pub instant: f64,
    /// `(width, height)` of the images, margins included.
    pub size: (usize, usize),
}

/// `jobs` cut into bands across `timing`'s travel, each with its delay and the part of its path
/// its own window needs.
pub(crate) fn curtain_bands(jobs: Vec<Job>, timing: &Timing, settings: &Settings, frame: Frame) -> Vec<Job> {
    jobs.into_iter()
        .flat_map(|job| split(job, timing, settings, frame))
        .collect()
}

/// The keyframes of `path` a band timed `delay` later needs: those in its window (widened by
/// the aperture's `spread`) and one beyond each end, and the two around `instant` (PSFs measure
/// displacement from there). The PSF never looks between those runs, so the cut is exact, and a
/// band holds its own few hundred keyframes instead of the whole widened window's.
fn cut_path(path: &[[f64; 3]], window: (f64, f64), delay: f64, spread: f64, instant: f64) -> Vec<[f64; 3]> {
    let (a, b) = (window.0 + delay - spread, window.1 + delay + spread);
    let first = path.partition_point(|p| p[0] < a).saturating_sub(1);
    let last = path.partition_point(|p| p[0] <= b).min(path.len() - 1);
    let at = path.partition_point(|p| p[0] < instant);
    let mut keep: Vec<usize> = (first..=last).collect();
    keep.extend([at.saturating_sub(1), at.min(path.len() - 1)]);
    keep.sort_unstable();
    keep.dedup();
    keep.into_iter().map(|k| path[k]).collect()
}

/// Fastest image speed along `path` `[(t, x, y)]`, pixels per unit time.
fn speed(path: &[[f64; 3]]) -> f64 {
    path.windows(2)
        .filter(|p| p[1][0] > p[0][0])
        .map(|p| (p[1][1] - p[0][1]).hypot(p[1][2] - p[0][2]) / (p[1][0] - p[0][0]))
        .fold(0.0, f64::max)
}

/// Lines per band: timing a band of `b` lines at its centre is off by at most half its delay
/// spread (`b` lines of a continuous slit, `b − 1` between a rolling shutter's line centres),
/// which moves content by `speed` times that.
pub fn band_lines(speed: f64, timing: &Timing, settings: &Settings) -> usize {
    let per_line = speed * timing.per_pixel();
    if per_line <= 0.0 {
        return usize::MAX;
    }
    let lines = (2.0 * settings.band_displacement / per_line).floor();
    let lines = if timing.curtain.lines { lines + 1.0 } else { lines };
    lines.clamp(1.0, 1e9) as usize
}

/// How far along the travel axis `path`'s content moves from where it is at `instant`: the
/// least and greatest displacement, pixels.
fn reach(path: &[[f64; 3]], vertical: bool, instant: f64) -> (f64, f64) {
    let k = usize::from(vertical) + 1;
    let at = path
        .iter()
        .min_by(|a, b| (a[0] - instant).abs().total_cmp(&(b[0] - instant).abs()))
        .map_or(0.0, |p| p[k]);
    path.iter()
        .map(|p| p[k] - at)
        .fold((0.0f64, 0.0f64), |(lo, hi), d| (lo.min(d), hi.max(d)))
}

/// One job's bands. A band is a range of *output* lines `[k b, (k + 1) b)` of the image (every
/// film point's window is its own, so the delay belongs to where content lands, not where it
/// was): each band convolves the source lines that can land in it and keeps only its own
/// lines, so neighbouring bands meet without a seam.
fn split(job: Job, timing: &Timing, settings: &Settings, frame: Frame) -> Vec<Job> {
    let (instant, size) = (frame.instant, frame.size);
    let vertical = timing.vertical();
    let b = band_lines(speed(&job.path), timing, settings);
    let (lo, len) = if vertical {
        (job.rect.y0, job.rect.h)
    } else {
        (job.rect.x0, job.rect.w)
    };
    let extent = if vertical { size.1 } else { size.0 };
    // The lines content can land on: its displacement's range, widened by the defocus disc and
    // a pixel of rasterisation either way.
    let (back, ahead) = reach(&job.path, vertical, instant);
    let pad = job.coc.ceil() + 2.0;
    let (first, last) = (
        (lo as f64 + back - pad).floor().max(0.0) as usize,
        ((lo + len) as f64 + ahead + pad).ceil().clamp(0.0, extent as f64) as usize,
    );
    if b == usize::MAX || first >= last {
        return vec![job];
    }
    let mut out = vec![];
    let mut start = first;
    while start < last {
        let end = ((start / b + 1) * b).min(last);
        // Source lines that can reach [start, end).
        let (s0, s1) = (
            ((start as f64 - ahead - pad).floor().max(lo as f64) as usize).min(lo + len),
            ((end as f64 - back + pad).ceil().min((lo + len) as f64).max(lo as f64)) as usize,
        );
        if s1 > s0 {
            let rect = if vertical {
                Rect {
                    y0: s0,
                    h: s1 - s0,
                    ..job.rect
                }
            } else {
                Rect {
                    x0: s0,
                    w: s1 - s0,
                    ..job.rect
                }
            };
            let mask = job.mask.as_ref().map(|m| sub_mask(m, job.rect, rect));
            if mask.as_ref().is_none_or(|m| m.iter().any(|v| *v)) {
                let delay = timing.band_delay(0.5 * (start + end) as f64);
                out.push(Job {
                    rect,
                    mask,
                    path: cut_path(&job.path, frame.window, delay, timing.spread_time(), instant),
                    delay,
                    lines: Some(Lines {
                        lo: start,
                        hi: end,
                        vertical,
                    }),
                    ..job.clone()
                });
            }
        }
        start = end;
    }
    out
}

/// The part of `mask` (row-major over `outer`) over `inner`, a rectangle inside it.
fn sub_mask(mask: &[bool], outer: Rect, inner: Rect) -> Vec<bool> {
    let mut out = Vec::with_capacity(inner.w * inner.h);
    for y in inner.y0..inner.y0 + inner.h {
        for x in inner.x0..inner.x0 + inner.w {
            out.push(mask[(y - outer.y0) * outer.w + (x - outer.x0)]);
        }
    }
    out
}
