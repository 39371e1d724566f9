//! The distribution-ray-traced reference (THEORY §5.3): every pixel integrated over the
//! exposure's stratified, shutter-weighted times (each point's own window under a travelling
//! curtain, THEORY §4.3) and the thin lens's aperture, seeded and
//! deterministic for any thread count — the ground truth stage 2 is measured against.

use super::camera::concentric_disc;
use super::intersect::Ray;
use super::Renderer;
use crate::bands::Bands;
use crate::geometry::{add, scale, Rigid, V3};
use ndarray::Array2;

impl<'a> Renderer<'a> {
    /// The distribution-ray-traced reference over the exposure: for every one of the `samples²`
    /// sub-pixel positions, `time_samples` stratified times (`(k + ξ)/N` of the cumulative
    /// exposure, mapped through the shutter's inverse CDF, so times are shutter-weighted), with
    /// jitter `ξ` from a hash of `(seed, pixel, sub-pixel, k)`: deterministic for a seed, any
    /// thread count. The camera is placed at each sample's time; with a thin lens each sample
    /// also takes its own aperture point (two more hashes, concentric disc map).
    pub fn render_reference(&self, time_samples: u32, seed: u64) -> crate::error::Result<Bands> {
        self.integrate(time_samples, seed, "reference", |ray, poses| {
            self.trace(ray, self.scene.max_depth, poses)
        })
    }

    /// Refuses a reference of `time_samples` that would trace more than [`MAX_REFERENCE_RAYS`]
    /// primary rays, before any is traced.
    pub fn check_reference(&self, time_samples: u32) -> crate::error::Result<()> {
        let n = self.scene.camera.samples as f64;
        let (w, h) = self.size();
        let rays = (w * h) as f64 * n * n * time_samples.max(1) as f64;
        if rays > MAX_REFERENCE_RAYS {
            return Err(crate::Error::invalid(
                "reference",
                time_samples,
                format!(
                    "at most {MAX_REFERENCE_RAYS:.1e} primary rays: {w}×{h} pixels × {n}² sub-pixel samples × {time_samples} times is {rays:.2e}"
                ),
            ));
        }
        Ok(())
    }

    /// The true time band: per pixel, the fraction of the exposure (and of the pixel) in which
    /// the primary surface is a moving object, estimated with the same time samples as
    /// [`Renderer::render_reference`]. The yardstick for the paper's time band, and how the
    /// speed-against-error report tells covered from revealed background.
    pub fn moving_coverage(&self, time_samples: u32, seed: u64) -> crate::error::Result<Array2<f64>> {
        let bands = self.integrate(time_samples, seed, "coverage", |ray, poses| {
            let hit = self.nearest(ray, poses).is_some_and(|(i, _)| self.moving[i]);
            [if hit { 1.0 } else { 0.0 }, 0.0, 0.0]
        })?;
        Ok(bands.into_iter().next().expect("three bands"))
    }

    /// Averages `f(primary ray, poses)` over every pixel's sub-pixel positions and stratified,
    /// shutter-weighted, seeded time samples (and lens points), as documented on
    /// [`Renderer::render_reference`].
    fn integrate(
        &self,
        time_samples: u32,
        seed: u64,
        label: &str,
        f: impl Fn(&Ray, &[Rigid]) -> V3 + Sync,
    ) -> crate::error::Result<Bands> {
        let plan = self.time_plan(time_samples, seed)?;
        self.check_reference(time_samples)?;
        let bands = self.per_pixel(label, |i, j| self.integrate_pixel(&plan, i, j, &f));
        crate::progress::check_interrupt()?;
        Ok(bands)
    }

    /// The reference (as [`Renderer::render_reference`], the same seed giving the same values)
    /// at the listed `(column, row)` pixels only, each with its own number of time samples:
    /// the hybrid renderer's re-render of the pixels the paper's method gets wrong. Refuses more
    /// than [`MAX_REFERENCE_RAYS`] primary rays in all before tracing any.
    pub fn render_reference_pixels(&self, pixels: &[(usize, usize, u32)], seed: u64) -> crate::error::Result<Vec<V3>> {
        use rayon::prelude::*;
        let n = self.scene.camera.samples as f64;
        let rays: f64 = pixels.iter().map(|p| n * n * p.2.max(1) as f64).sum();
        if rays > MAX_REFERENCE_RAYS {
            return Err(crate::Error::invalid(
                "re-rendered pixels",
                pixels.len(),
                format!("at most {MAX_REFERENCE_RAYS:.1e} primary rays, these need {rays:.2e}"),
            ));
        }
        let plans: Vec<(u32, TimePlan)> = {
            let mut counts: Vec<u32> = pixels.iter().map(|p| p.2.max(1)).collect();
            counts.sort_unstable();
            counts.dedup();
            counts
                .into_iter()
                .map(|c| self.time_plan(c, seed).map(|p| (c, p)))
                .collect::<crate::error::Result<_>>()?
        };
        let trace = |ray: &Ray, poses: &[Rigid]| self.trace(ray, self.scene.max_depth, poses);
        let values = pixels
            .par_iter()
            .map(|&(i, j, c)| {
                if crate::progress::interrupted() {
                    return [0.0; 3];
                }
                let plan = &plans.iter().find(|p| p.0 == c.max(1)).expect("a plan per count").1;
                self.integrate_pixel(plan, i, j, &trace)
            })
            .collect();
        crate::progress::check_interrupt()?;
        Ok(values)
    }

    /// What every pixel of a reference shares: the shutter, the curtain, the sub-pixel grid,
    /// the number of time samples and the seed.
    fn time_plan(&self, time_samples: u32, seed: u64) -> crate::error::Result<TimePlan> {
        Ok(TimePlan {
            shutter: self.scene.exposure()?,
            timing: self.scene.camera.timing(self.camera.margin()),
            n: self.scene.camera.samples as usize,
            nt: time_samples.max(1) as usize,
            seed,
            width: self.size().0 as u64,
        })
    }

    /// One pixel's average of `f` over its sub-pixel positions, stratified times and lens points.
    fn integrate_pixel(&self, plan: &TimePlan, i: usize, j: usize, f: &impl Fn(&Ray, &[Rigid]) -> V3) -> V3 {
        let TimePlan {
            shutter,
            timing,
            n,
            nt,
            seed,
            width,
        } = plan;
        let (n, nt, seed) = (*n, *nt, *seed);
        let mut acc = [0.0; 3];
        for s in 0..n * n {
            let (x, y) = (
                i as f64 + ((s % n) as f64 + 0.5) / n as f64,
                j as f64 + ((s / n) as f64 + 0.5) / n as f64,
            );
            let key = (j as u64 * width + i as u64) * (n * n) as u64 + s as u64;
            for k in 0..nt {
                let xi = unit_hash(seed, key, k as u64);
                let lens = self.scene.camera.lens.map(|_| {
                    let salt = 0xA5A5_5A5A_DEAD_BEEF ^ seed;
                    [
                        unit_hash(salt, key, 2 * k as u64),
                        unit_hash(salt, key, 2 * k as u64 + 1),
                    ]
                });
                // The curtain delays this point's window, for light through this aperture point.
                let delay = timing.map_or(0.0, |c| c.delay(x, y, lens.map(|[a, b]| concentric_disc(a, b))));
                let t = shutter.time_at_fraction((k as f64 + xi) / nt as f64) + delay;
                let ray = self.camera.ray_from(&self.camera.frame(t), x, y, lens);
                acc = add(acc, f(&ray, &self.poses(t)));
            }
        }
        scale(acc, 1.0 / (n * n * nt) as f64)
    }
}

/// The shared part of a reference's sampling (see [`Renderer::render_reference`]).
struct TimePlan {
    shutter: crate::psf::shutter::Shutter,
    timing: Option<crate::scene::Timing>,
    n: usize,
    nt: usize,
    seed: u64,
    width: u64,
}

/// Most primary rays a reference render may trace (minutes of work on a few cores), checked
/// before it starts.
pub const MAX_REFERENCE_RAYS: f64 = 4.0e9;

/// A uniform number in `[0, 1)` from `(seed, a, b)` (SplitMix64 finaliser over a mixed key).
fn unit_hash(seed: u64, a: u64, b: u64) -> f64 {
    let mut z = seed ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}
