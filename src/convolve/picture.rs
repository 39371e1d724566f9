//! A picture blurred as a whole: every colour band, premultiplied by alpha when there is one
//! (so transparent pixels carry no colour into their neighbours), convolved by one engine, and
//! un-premultiplied afterwards.

use super::kernel::Kernel;
use super::planner::{Costs, Plan};
use super::problem::{Boundary, Problem};
use super::registry::EngineKind;
use super::{convolve, plan_for};
use crate::error::Result;
use crate::io::Picture;
use ndarray::Array2;

/// Blurs `picture` with `kernel`: with `engine`, by that engine, else by the one the planner
/// picks for `tolerance` (max error relative to the peak). Returns the blurred picture (same
/// encoding) and the planner's plan for the problem (what it predicted for every engine).
pub fn blur_picture(
    picture: &Picture,
    kernel: &Kernel,
    boundary: Boundary,
    engine: Option<EngineKind>,
    tolerance: f64,
    costs: &Costs,
) -> Result<(Picture, Plan)> {
    let mut bands: Vec<Array2<f64>> = match &picture.alpha {
        Some(a) => picture.bands.iter().map(|b| b * a).collect(),
        None => picture.bands.clone(),
    };
    if let Some(a) = &picture.alpha {
        bands.push(a.clone());
    }
    let problem = Problem::new(&bands, kernel.clone(), boundary, None)?;
    let plan = plan_for(&problem, tolerance, costs);
    let mut out = match engine {
        Some(e) => convolve(&bands, kernel, boundary, None, e)?,
        None => problem.assemble(plan.choice.engine().run(&problem)?),
    };
    let alpha = picture.alpha.as_ref().map(|_| out.pop().expect("alpha band"));
    if let Some(a) = &alpha {
        for b in out.iter_mut() {
            ndarray::Zip::from(b)
                .and(a)
                .for_each(|v, &w| *v = if w > 0.0 { *v / w } else { 0.0 });
        }
    }
    Ok((
        Picture {
            bands: out,
            alpha,
            encoding: picture.encoding,
        },
        plan,
    ))
}
