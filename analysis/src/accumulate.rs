//! The compositor's frame-averaging baseline, which users pick instead of a motion-blur method:
//! the mean of `k` instantaneous images at the midpoints of `k` equal shares of the shutter's
//! weight. It exists for the speed-against-error report, so it lives in the lab.

use blurlab::bands::Bands;
use blurlab::error::Result;
use blurlab::render::Renderer;
use blurlab::scene::Scene;

/// The mean of `k` instantaneous images of `scene` (each box filtered over the sub-pixel grid,
/// as [`Renderer::render_at`]) at the midpoints of `k` equal shares of the shutter's weight.
/// Deterministic and unjittered, so its error is structured (`k` sharp copies of a moving edge)
/// where the reference's is noise. Refused, like a reference, past
/// [`blurlab::render::MAX_REFERENCE_RAYS`].
pub fn accumulate(scene: &Scene, k: u32) -> Result<Bands> {
    let renderer = Renderer::new(scene);
    renderer.check_reference(k)?;
    let shutter = scene.exposure()?;
    let mut acc: Option<Bands> = None;
    for t in shutter.stratum_midpoints(k as usize) {
        let image = renderer.render_at(t);
        acc = Some(match acc {
            None => image,
            Some(a) => Bands::new(a.into_iter().zip(image).map(|(a, b)| a + b).collect())?,
        });
    }
    let scale = 1.0 / k.max(1) as f64;
    Ok(acc.expect("at least one instant").map(|a| a * scale))
}
