//! Speed against error where shading costs what it costs in production: the built-in `heavy` and
//! `heavy-pan` scenes at full size, and a sweep of the `heavy` scene's shading cost — lights,
//! triangles and recursion depth, one at a time about the scene as built — measuring the paper's
//! method (stage 1 and stage 2 apart), distribution ray tracing, the compositor's accumulation
//! and a velocity-buffer blur against a high-sample reference, and each method's time at the
//! paper's RMSE. Writes `reports/shading-cost.md`.
//!
//! The ratios come with 95 % intervals from repeated runs: the paper's method is run
//! [`Plan::repeats`] times, and so are DRT and accumulation at the two N (or K) that bracket the
//! paper's RMSE, so each repeat gives one ratio.
//!
//! What sets the ratios is derived in THEORY §6.8: the paper's error (through the samples DRT
//! needs to match it) against stage 1's cost in instants and stage 2's time.
//!
//! Run with `cargo run --release -p blurlab-lab --bin shading-cost [-- OUT_DIR]`.

use super::speed_measure::{time_at_error, Point};
use super::stats::MeanInterval;
use blurlab::bands::Bands;
use blurlab::blur::Settings;
use blurlab::error::Result;
use blurlab::metrics::rmse;
use blurlab::pipeline::stages_timed;
use blurlab::render::Renderer;
use blurlab::scene::{Light, Scene, Shape};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// What one run measures: image width, the reference's time samples, the most N (and K) of the
/// DRT and accumulation curves, and how many times the timed methods repeat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Image width (the height keeps the scene's aspect).
    pub width: u32,
    /// Time samples of the reference.
    pub high: u32,
    /// Largest N of DRT and K of accumulation (powers of two from 1).
    pub most: u32,
    /// Runs of each timed method for the intervals.
    pub repeats: usize,
}

/// The full-size comparison: the heavy scenes at 640 × 480.
pub const FULL: Plan = Plan {
    width: 640,
    high: 32,
    most: 16,
    repeats: 3,
};

/// The sweep's size (a quarter of the pixels of a 320 px frame, so the whole sweep fits in
/// minutes; every figure is a ratio, which the size changes little).
pub const SWEEP: Plan = Plan {
    width: 160,
    high: 64,
    most: 32,
    repeats: 3,
};

/// One point of the sweep: the heavy scene with this many lights, this rock subdivision level
/// (the still rock one level less) and this recursion depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shading {
    /// Point lights (on two rings, total intensity fixed).
    pub lights: usize,
    /// The moving rock's subdivision level.
    pub subdivisions: u32,
    /// `max-depth`.
    pub depth: u32,
}

/// The heavy scene as built: 32 lights, subdivision 7, depth 4.
pub const BASE: Shading = Shading {
    lights: 32,
    subdivisions: 7,
    depth: 4,
};

/// The sweep: each axis varied alone about [`BASE`] (which is measured once).
pub fn sweep() -> Vec<(&'static str, Shading)> {
    let mut v = vec![("base", BASE)];
    v.extend([1, 4, 16, 64].map(|lights| ("lights", Shading { lights, ..BASE })));
    v.extend([2, 4, 6, 8].map(|subdivisions| ("triangles", Shading { subdivisions, ..BASE })));
    v.extend([1, 2, 6].map(|depth| ("depth", Shading { depth, ..BASE })));
    v
}

/// The `heavy` scene at `width`, with the shading of `s`.
pub fn heavy_scene(s: Shading, width: u32) -> Result<Scene> {
    let mut scene = super::speed_measure::sized("heavy", width)?;
    scene.lights = ring_lights(s.lights);
    scene.max_depth = s.depth;
    for o in &mut scene.objects {
        if let Shape::DisplacedSphere { subdivisions, .. } = &mut o.shape {
            *subdivisions = if o.name == "rock" {
                s.subdivisions
            } else {
                s.subdivisions.saturating_sub(1)
            };
        }
    }
    scene.validate()?;
    scene.load_assets(None)?;
    Ok(scene)
}

/// `n` lights alternating between the heavy scene's two rings, their total intensity that of
/// its 32 (so the picture's exposure does not change with the count).
fn ring_lights(n: usize) -> Vec<Light> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let (r, y) = if i % 2 == 0 { (7.0, 7.5) } else { (4.5, 5.0) };
            let c = 0.055 * 32.0 / n as f64;
            Light {
                position: [r * a.cos(), y, 2.0 + r * a.sin()],
                colour: [c, 0.97 * c, 0.93 * c],
            }
        })
        .collect()
}

/// Triangles in a scene's meshes.
pub fn triangles(scene: &Scene) -> usize {
    scene
        .objects
        .iter()
        .filter_map(|o| o.shape.mesh())
        .map(|m| m.triangles.len())
        .sum()
}

/// A method's time at the paper's RMSE, with its interval over the repeats.
#[derive(Debug, Clone)]
pub struct AtError {
    /// The curve: N (or K), median-free single-run time, RMSE.
    pub curve: Vec<Point>,
    /// The interpolated N (or K) at the paper's RMSE (`None`: not reached by the curve's end).
    pub n: Option<f64>,
    /// The method's time at the paper's RMSE over the paper's time, one per repeat.
    pub ratios: Vec<f64>,
}

/// One scene measured.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Image size.
    pub size: (u32, u32),
    /// Triangles.
    pub triangles: usize,
    /// Lights and depth.
    pub shading: (usize, u32),
    /// Seconds of one instantaneous image (one shading pass), over the repeats.
    pub instant: Vec<f64>,
    /// Stage 1 and stage 2 seconds of the paper's method, over the repeats.
    pub stages: Vec<(f64, f64)>,
    /// The paper's RMSE against the reference.
    pub e_paper: f64,
    /// DRT.
    pub drt: AtError,
    /// Accumulation.
    pub accumulation: AtError,
    /// The velocity-buffer blur: seconds and RMSE.
    pub vector: (f64, f64),
    /// Stage 2's arithmetic floor: the multiply-adds its convolutions need at least.
    pub multiply_adds: f64,
}

impl Measured {
    /// The paper's total seconds per repeat.
    fn paper(&self) -> Vec<f64> {
        self.stages.iter().map(|(a, b)| a + b).collect()
    }

    /// The median seconds of stage 1 and of stage 2 over the repeats.
    fn stage_medians(&self) -> (f64, f64) {
        let s1: Vec<f64> = self.stages.iter().map(|s| s.0).collect();
        let s2: Vec<f64> = self.stages.iter().map(|s| s.1).collect();
        (median(&s1), median(&s2))
    }
}

fn seconds<T>(f: impl FnOnce() -> Result<T>) -> Result<(f64, T)> {
    let start = Instant::now();
    let out = f()?;
    Ok((start.elapsed().as_secs_f64(), out))
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Measures `scene` under `plan`.
pub fn measure(scene: &Scene, plan: Plan) -> Result<Measured> {
    let r = Renderer::new(scene);
    let truth = r.render_reference(plan.high, 1_000_003)?;
    let settings = Settings::default();
    let (mut instant, mut stages) = (vec![], vec![]);
    let (mut e_paper, mut multiply_adds) = (f64::NAN, 0.0);
    for _ in 0..plan.repeats {
        instant.push(seconds(|| Ok(r.render()))?.0);
        let (p, split) = stages_timed(scene, &settings)?;
        stages.push((split.stage1, split.stage2));
        e_paper = rmse(&p.merged.rgb, &truth);
        multiply_adds = p.reports.iter().map(|l| l.multiply_adds).sum();
    }
    let paper: Vec<f64> = stages.iter().map(|(a, b)| a + b).collect();
    let drt = at_error(plan, &truth, e_paper, &paper, |n| r.render_reference(n, 7))?;
    let accumulation = at_error(plan, &truth, e_paper, &paper, |k| {
        crate::accumulate::accumulate(scene, k)
    })?;
    let (t_vector, image) = seconds(|| Ok(crate::vector_blur::vector_blur(&r.velocity_buffer()?)))?;
    Ok(Measured {
        size: (scene.camera.width, scene.camera.height),
        triangles: triangles(scene),
        shading: (scene.lights.len(), scene.max_depth),
        instant,
        stages,
        e_paper,
        drt,
        accumulation,
        vector: (t_vector, rmse(&image, &truth)),
        multiply_adds,
    })
}

/// A method's curve at N = 1, 2, 4, … `plan.most`, then its time at `target` (the paper's RMSE)
/// over the paper's time, once per repeat: the bracketing N are run again so that each repeat
/// has its own times.
fn at_error(
    plan: Plan,
    truth: &Bands,
    target: f64,
    paper: &[f64],
    f: impl Fn(u32) -> Result<Bands>,
) -> Result<AtError> {
    let mut curve = vec![];
    let mut n = 1;
    while n <= plan.most {
        let (t, img) = seconds(|| f(n))?;
        curve.push(Point {
            n,
            seconds: t,
            rmse: rmse(&img, truth),
        });
        n *= 2;
    }
    let Some((_, at)) = time_at_error(&curve, target) else {
        return Ok(AtError {
            curve,
            n: None,
            ratios: vec![],
        });
    };
    // The two curve points around `at` (or the first, where the paper's RMSE is already met).
    let i = curve.iter().rposition(|p| p.n as f64 <= at + 1e-9).unwrap_or(0);
    let j = (i + 1).min(curve.len() - 1);
    let mut ratios = vec![];
    for (k, t_paper) in paper.iter().enumerate() {
        let (ta, tb) = if k == 0 {
            (curve[i].seconds, curve[j].seconds)
        } else {
            (seconds(|| f(curve[i].n))?.0, seconds(|| f(curve[j].n))?.0)
        };
        let pair = [
            Point {
                seconds: ta,
                ..curve[i]
            },
            Point {
                seconds: tb,
                ..curve[j]
            },
        ];
        let t = time_at_error(&pair, target).map_or(ta, |(t, _)| t);
        ratios.push(t / t_paper);
    }
    Ok(AtError {
        curve,
        n: Some(at),
        ratios,
    })
}

/// `mean ± half-width` of `v` at 95 %, or the one value.
fn interval(v: &[f64]) -> String {
    match MeanInterval::of(v, 0.95) {
        Ok(m) => format!("{:.2} ± {:.2}", m.mean, m.half_width),
        Err(_) => v.first().map_or("—".into(), |x| format!("{x:.2}")),
    }
}

/// The ratio cell; where the curve never reached the paper's RMSE, the ratio its last point
/// already had (a lower bound).
fn ratio_cell(a: &AtError, paper: f64) -> String {
    match a.n {
        Some(_) => interval(&a.ratios),
        None => format!(
            "> {:.2} (not reached by {})",
            a.curve.last().map_or(0.0, |p| p.seconds) / paper,
            a.curve.last().map_or(0, |p| p.n)
        ),
    }
}

/// Writes `shading-cost.md` into `out`: the heavy scenes at `full`, the sweep at `sweep`.
pub fn run(out: &Path, full: Plan, sweep_plan: Plan) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| blurlab::Error::Io {
        path: out.to_path_buf(),
        message: e.to_string(),
    })?;
    let peaks = crate::roofline::peaks();
    // Multiply-adds per second on every thread at the measured peak (two operations each).
    let rate = peaks.f64_mul_add * 1e9 / 2.0 * rayon::current_num_threads() as f64;
    let mut md = intro(full, sweep_plan);
    let _ = writeln!(
        md,
        "*Stage 2 ÷ floor*: stage 2's time over its arithmetic floor, the multiply-adds its convolutions need at least \
         (each job's input cells × its kernel's non-zeros × the bands with content) at this machine's measured f64 \
         multiply-add peak, {:.2} GFLOP/s a thread ({}) on {} threads (`reports/roofline.md`); the rest of stage 2 \
         (building the layers, cropping, the merge) has no floor of its own here.\n",
        peaks.f64_mul_add,
        peaks.isa,
        rayon::current_num_threads()
    );
    md += "## The heavy scenes\n\n";
    md += HEAVY_HEADER;
    let mut verdicts = String::new();
    for name in ["heavy", "heavy-pan"] {
        blurlab::errln!("{name} at {} px…", full.width);
        let scene = super::speed_measure::sized(name, full.width)?;
        let m = measure(&scene, full)?;
        md += &heavy_row(name, &m, rate);
        verdicts += &heavy_verdict(name, &m);
        md += &curves_line(name, &m);
    }
    md += "\n";
    md += &verdicts;
    md += "\n## The shading-cost sweep\n\n";
    md += SWEEP_HEADER;
    let mut points = vec![];
    for (axis, s) in sweep() {
        blurlab::errln!("sweep: {axis} {s:?}…");
        let scene = heavy_scene(s, sweep_plan.width)?;
        let m = measure(&scene, sweep_plan)?;
        md += &sweep_row(axis, &m, rate);
        points.push((axis, m));
    }
    md += "\n";
    md += &crossover(&points);
    blurlab::io::write_atomic(&out.join("shading-cost.md"), md.as_bytes())?;
    blurlab::outln!("wrote {}", out.join("shading-cost.md").display());
    Ok(())
}

fn intro(full: Plan, sweep: Plan) -> String {
    format!(
        "# Speed against error where shading is expensive\n\nRegenerate with `cargo run --release -p blurlab-lab --bin \
         shading-cost` ({} threads). The paper's promise is that motion blur costs one shading pass plus a blur, where \
         distribution ray tracing (DRT) pays the shading once per time sample; this page measures it on the built-in \
         `heavy` scenes (a 327 680-triangle rock and an 81 920-triangle one behind a BVH, 32 lights with shadows, a \
         textured die and two painted balls moving, a still glass ball and mirror, a reflecting checkered floor, depth 4; \
         `heavy-pan` adds a panning camera) at {} px wide (reference N = {}, DRT and accumulation to {}), and on `heavy` at {} px wide \
         (reference N = {}, curves to {}) with its lights, triangles and depth varied one at a time. Error: RMSE in \
         linear light against the reference (whose own noise, about DRT's RMSE at the reference's N, inflates RMSEs \
         near it). *Instant*: one instantaneous image, the cost of one shading pass. *Stage 1*: the paper's one pass of \
         typed samples (visible, hidden, shadow); *stage 2*: layers, PSFs, convolution and merge. *DRT ÷ paper* and \
         *accumulation ÷ paper*: the method's time at the paper's RMSE (log-log interpolation between its N or K) over \
         the paper's time, mean ± the 95 % interval (Student t) over {} repeats (the paper's method and the two \
         bracketing N are run again each repeat; times are wall-clock on a shared machine).\n\n",
        rayon::current_num_threads(),
        full.width,
        full.high,
        full.most,
        sweep.width,
        sweep.high,
        sweep.most,
        full.repeats
    )
}

const HEAVY_HEADER: &str = "| scene | size | triangles | instant | stage 1 | stage 2 | stage 2 ÷ floor | paper's RMSE | DRT: N at it | DRT ÷ paper | \
     accumulation: K at it | accumulation ÷ paper | velocity blur: time, RMSE |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";

const SWEEP_HEADER: &str = "| varied | lights | triangles | depth | instant | stage 1 | stage 2 | stage 2 ÷ floor | paper's RMSE | DRT: N at it | DRT ÷ paper | \
     accumulation: K at it | accumulation ÷ paper |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";

fn n_cell(a: &AtError) -> String {
    a.n.map_or("not reached".into(), |n| format!("{n:.1}"))
}

/// Stage 2's median time over its floor at `rate` multiply-adds a second.
fn floor_cell(m: &Measured, rate: f64) -> String {
    let s2 = m.stage_medians().1;
    let floor = m.multiply_adds / rate;
    format!(
        "{:.0}× ({:.2e} multiply-adds, {:.1} ms)",
        s2 / floor,
        m.multiply_adds,
        floor * 1e3
    )
}

/// The cells every table shares after the times: stage 2 against its floor, the paper's RMSE,
/// and DRT's and accumulation's N (or K) and ratio at that RMSE.
fn method_cells(m: &Measured, rate: f64) -> String {
    let paper = median(&m.paper());
    format!(
        "{} | {:.5} | {} | {} | {} | {}",
        floor_cell(m, rate),
        m.e_paper,
        n_cell(&m.drt),
        ratio_cell(&m.drt, paper),
        n_cell(&m.accumulation),
        ratio_cell(&m.accumulation, paper),
    )
}

fn heavy_row(name: &str, m: &Measured, rate: f64) -> String {
    let (s1, s2) = m.stage_medians();
    format!(
        "| {name} | {}×{} | {} | {:.2} s | {:.2} s | {:.2} s | {} | {:.2} s, {:.5} |\n",
        m.size.0,
        m.size.1,
        m.triangles,
        median(&m.instant),
        s1,
        s2,
        method_cells(m, rate),
        m.vector.0,
        m.vector.1
    )
}

fn curves_line(name: &str, m: &Measured) -> String {
    let show = |c: &[Point]| {
        c.iter()
            .map(|p| format!("{}: {:.2} s, {:.5}", p.n, p.seconds, p.rmse))
            .collect::<Vec<_>>()
            .join("; ")
    };
    format!(
        "\n<sub>{name}: DRT N = {}. Accumulation K = {}.</sub>\n\n",
        show(&m.drt.curve),
        show(&m.accumulation.curve)
    )
}

/// Whether the heavy scene meets the targets (10× DRT, 5× accumulation at equal RMSE),
/// and where not, why, from the measured split: DRT at the paper's RMSE costs about `N` instants,
/// the paper costs stage 1 + stage 2, so the ratio is bounded by `N · instant / (stage 1 +
/// stage 2)`.
fn heavy_verdict(name: &str, m: &Measured) -> String {
    let (instant, paper) = (median(&m.instant), median(&m.paper()));
    let (s1, s2) = m.stage_medians();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mut why = vec![];
    for (what, count, a, target) in [("DRT", "N", &m.drt, 10.0), ("accumulation", "K", &m.accumulation, 5.0)] {
        let r = mean(&a.ratios);
        match a.n {
            Some(_) if r >= target => why.push(format!("{what} ÷ paper {r:.2} meets {target}×")),
            Some(n) => why.push(format!(
                "{what} ÷ paper {r:.2}, short of {target}×: {what} reaches the paper's RMSE {:.5} at {count} = {n:.1}, \
                 about {n:.1} instants ({instant:.2} s each), while the paper's method costs {:.1} instants ({:.2} s \
                 stage 1 + {:.2} s stage 2), which predicts a ratio of about {n:.1} ÷ {:.1} = {:.2} (THEORY §6.8); \
                 even with stage 1 at one instant and stage 2 free the ratio could not pass {n:.1}, so what keeps it \
                 {} is the paper's RMSE, not the shading",
                m.e_paper,
                paper / instant,
                s1,
                s2,
                paper / instant,
                n * instant / paper,
                if n < target { format!("under {target}×") } else { "short".into() }
            )),
            None => why.push(format!(
                "{what} does not reach the paper's RMSE by {count} = {}",
                plan_most(a)
            )),
        }
    }
    format!("- **{name}**: {}.\n", why.join("; "))
}

fn plan_most(a: &AtError) -> u32 {
    a.curve.last().map_or(0, |p| p.n)
}

fn sweep_row(axis: &str, m: &Measured, rate: f64) -> String {
    let (s1, s2) = m.stage_medians();
    format!(
        "| {axis} | {} | {} | {} | {:.3} s | {:.3} s | {:.3} s | {} |\n",
        m.shading.0,
        m.triangles,
        m.shading.1,
        median(&m.instant),
        s1,
        s2,
        method_cells(m, rate),
    )
}

/// The crossover per axis: the instant's cost at which DRT ÷ paper passes 1 (log-log
/// interpolation between neighbouring points ordered by the instant's cost), or that it stays on
/// one side over the whole axis.
fn crossover(points: &[(&str, Measured)]) -> String {
    let mut md = String::from(
        "Crossover, per axis (the points of that axis and the base, ordered by the instant's cost; DRT ÷ paper is the \
         mean ratio, and the crossover is where it passes 1 by log-log interpolation):\n\n",
    );
    let base = points.iter().find(|(a, _)| *a == "base");
    if let Some((_, b)) = base {
        let (t2, paper, instant) = (b.stage_medians().1, median(&b.paper()), median(&b.instant));
        let s1 = b.stage_medians().0;
        let c1 = s1 / instant;
        if let Some(n) = b.drt.n {
            let _ = writeln!(
                md,
                "THEORY §6.8 from the base point alone (stage 1 = {c1:.2} instants, stage 2 = {t2:.3} s, N_e = {n:.1}): \
                 DRT ÷ paper = N_e·tᵢ/(c₁tᵢ + t₂), {:.2} at the base ({:.2} measured), tending to N_e/c₁ = {:.2} as \
                 shading grows, and passing 1 at an instant of tᵢ* = t₂/(N_e − c₁) = {}.\n",
                n * instant / paper,
                b.drt.ratios.iter().sum::<f64>() / b.drt.ratios.len().max(1) as f64,
                n / c1,
                if n > c1 { format!("{:.3} s", t2 / (n - c1)) } else { "never (N_e ≤ c₁)".into() }
            );
        }
    }
    for axis in ["lights", "triangles", "depth"] {
        let mut on: Vec<&Measured> = points.iter().filter(|(a, _)| *a == axis).map(|(_, m)| m).collect();
        on.extend(base.map(|(_, m)| m));
        on.sort_by(|a, b| median(&a.instant).total_cmp(&median(&b.instant)));
        let ratio = |m: &Measured| {
            let r = &m.drt.ratios;
            (r.iter().sum::<f64>() / r.len().max(1) as f64, median(&m.instant))
        };
        let measured: Vec<(f64, f64)> = on.iter().filter(|m| m.drt.n.is_some()).map(|m| ratio(m)).collect();
        let mut found = None;
        for w in measured.windows(2) {
            let ((ra, ta), (rb, tb)) = (w[0], w[1]);
            if (ra - 1.0) * (rb - 1.0) <= 0.0 && ra != rb {
                let f = ra.ln() / (ra.ln() - rb.ln());
                found = Some((ta.ln() + f * (tb.ln() - ta.ln())).exp());
                break;
            }
        }
        let (lo, hi) = measured
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), (r, _)| (lo.min(*r), hi.max(*r)));
        let _ = writeln!(
            md,
            "- **{axis}**: {}.",
            match found {
                Some(t) => format!("the paper's method starts to win where one instant costs {t:.3} s (DRT ÷ paper {lo:.2} … {hi:.2} over the axis)"),
                None if lo > 1.0 => format!("the paper's method wins at every point (DRT ÷ paper {lo:.2} … {hi:.2})"),
                None if measured.is_empty() => "DRT never reached the paper's RMSE on this axis".into(),
                None => format!("the paper's method loses at every point (DRT ÷ paper {lo:.2} … {hi:.2})"),
            }
        );
    }
    md
}
