//! How wide a border stage 1 renders around the frame, so that what moves into the frame
//! during the exposure is in the layers stage 2 blurs.

use super::regions::FAR;
use super::settings::Settings;
use crate::error::Result;
use crate::geometry::{norm, sub};
use crate::render::Projector;
use crate::scene::Scene;

/// The border (pixels) to render around the frame so that what moves into it during the
/// exposure — content revealed by a moving camera, objects entering from outside — is in the
/// layers: the largest image displacement over the exposure of any moving object's reference
/// point, and with a moving camera of the frame's corners and centre (near the look-at distance
/// and at infinity), plus with a thin lens the largest circle of confusion, capped at
/// [`Settings::max_overscan`].
pub fn overscan(scene: &Scene, settings: &Settings) -> Result<usize> {
    let r = Projector::new(scene);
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
        let z_look = norm(sub(c.look_at, c.position));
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
