//! A picture blurred as a whole: every colour band, premultiplied by alpha when there is one
//! (so transparent pixels carry no colour into their neighbours), convolved by one engine, and
//! un-premultiplied afterwards.

use super::kernel::Kernel;
use super::planner::{Costs, Plan, Planner};
use super::problem::{Boundary, Problem};
use super::registry::EngineKind;
use crate::bands::Bands;
use crate::error::{Error, Result};
use crate::io::Picture;
use crate::progress::Stages;

/// The convolution problem [`blur_picture`] solves for `picture`: its bands, premultiplied by
/// alpha with the alpha band last where there is one, padded by `boundary` (what `blur
/// --compare` runs every engine on). `stages` gets the premultiply and pad times.
pub fn picture_problem(picture: &Picture, kernel: &Kernel, boundary: Boundary, stages: &mut Stages) -> Result<Problem> {
    // Premultiplied bands and alpha when there is an alpha; otherwise the picture's own bands
    // (a copy of a 4096² RGB picture had cost 0.2 s).
    let premultiplied: Bands;
    let bands = match &picture.alpha {
        Some(a) => {
            premultiplied = Bands::new(picture.bands.iter().map(|b| b * a).chain([a.clone()]).collect())?;
            &premultiplied
        }
        None => &picture.bands,
    };
    stages.lap("premultiply");
    let problem = Problem::new(bands, kernel.clone(), boundary, None)?;
    stages.lap("pad (boundary rule)");
    Ok(problem)
}

/// Blurs `picture` with `kernel`: with `engine`, by that engine, else by the one the planner
/// picks for `relative_error` (the largest error allowed, relative to the peak). Returns the blurred picture (same
/// encoding) and the planner's plan for the problem (what it predicted for every engine).
/// `stages` gets the time of each step: premultiply, pad, plan, convolve, unpremultiply.
pub fn blur_picture(
    picture: &Picture,
    kernel: &Kernel,
    boundary: Boundary,
    engine: Option<EngineKind>,
    relative_error: f64,
    costs: &Costs,
    stages: &mut Stages,
) -> Result<(Picture, Plan)> {
    let problem = picture_problem(picture, kernel, boundary, stages)?;
    let plan = Planner::new(*costs).plan(&problem, relative_error);
    stages.lap("plan");
    // A forced engine runs on the same padded problem (it had been padded a second time).
    // The plan already says which engines can run this kernel: no second analysis of it.
    let chosen = engine.unwrap_or(plan.choice);
    if !plan.estimates.iter().any(|e| e.engine == chosen && e.supported) {
        let (w, h) = kernel.size();
        return Err(Error::Unsupported(format!(
            "engine `{}` cannot handle this kernel ({w}×{h}, {} non-zero)",
            chosen.name(),
            kernel.nonzeros()
        )));
    }
    let windows = chosen.engine().run(&problem)?;
    stages.lap("convolve (engine)");
    let mut out = problem.assemble(windows).into_planes();
    let alpha = picture.alpha.as_ref().map(|_| out.pop().expect("alpha band"));
    if let Some(a) = &alpha {
        for b in out.iter_mut() {
            ndarray::Zip::from(b)
                .and(a)
                .for_each(|v, &w| *v = if w > 0.0 { *v / w } else { 0.0 });
        }
    }
    stages.lap("assemble, unpremultiply");
    Ok((
        Picture {
            bands: Bands::new(out)?,
            alpha,
            encoding: picture.encoding,
        },
        plan,
    ))
}
