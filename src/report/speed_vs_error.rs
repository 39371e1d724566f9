//! Speed against error, the user's central question: for `fig7`, `fig8`, `disc` and `crossing`,
//! the paper's method (one render plus the processor) against distribution ray tracing with
//! N = 1, 2, 4, … 256 time samples: wall time and RMSE against a high-sample reference (and for
//! `disc` also against its closed form), the paper's error split by region, and the time ratio
//! at equal error. Writes `reports/speed-vs-error.md` and one chart per scene.
//!
//! Run with `cargo run --release --bin speed-vs-error [-- OUT_DIR [WIDTH HIGH_N]]` (defaults:
//! `reports`, 160 px wide, 1024 reference samples; a few minutes on 2 cores), or as part of
//! `blurlab report`.

use crate::blur::{Processed, Settings};
use crate::convolve::planner::Costs;
use crate::metrics::{masked_rmse, rmse};
use crate::pipeline::stages;
use crate::plot::{palette, LineChart, Series};
use crate::render::Renderer;
use crate::scene::Scene;
use ndarray::Array2;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One scene's measurements: the high-sample reference, the paper's method (time, RMSE),
/// DRT at N = 1 … 256 `(time, RMSE, N)`, and the four regions' masks.
struct Measured {
    scene: Scene,
    truth: Vec<Array2<f64>>,
    paper: Processed,
    t_paper: f64,
    /// Fastest and slowest of the paper's runs.
    t_range: (f64, f64),
    e_paper: f64,
    drt: Vec<(f64, f64, u32)>,
    regions: [(&'static str, Array2<bool>); 4],
}

/// Runs the reference, the paper's method and DRT on the built-in scene `name` at `width`.
fn measure(name: &str, width: u32, high: u32, settings: &Settings) -> crate::Result<Measured> {
    let mut s = Scene::load_or_builtin(Path::new(name))?;
    let aspect = s.camera.height as f64 / s.camera.width as f64;
    s.camera.width = width;
    s.camera.height = ((width as f64 * aspect).round() as u32).max(1);
    let r = Renderer::new(&s);
    crate::errln!("{name}: high-sample reference…");
    let truth = r.render_reference(high, 1_000_003)?;
    // The paper's method is fast enough to time PAPER_RUNS times: the median, and the range.
    let mut times = Vec::with_capacity(PAPER_RUNS);
    let mut p = None;
    for _ in 0..PAPER_RUNS {
        let t = Instant::now();
        p = Some(stages(&s, settings)?);
        times.push(t.elapsed().as_secs_f64());
    }
    let p = p.expect("at least one run");
    times.sort_by(f64::total_cmp);
    let (t_paper, t_range) = (times[PAPER_RUNS / 2], (times[0], times[PAPER_RUNS - 1]));
    let e_paper = rmse(&p.merged.rgb, &truth);
    let mut drt = vec![];
    let mut n = 1u32;
    while n <= 256 {
        let t = Instant::now();
        let img = r.render_reference(n, 7)?;
        let dt = t.elapsed().as_secs_f64();
        drt.push((dt, rmse(&img, &truth), n));
        n *= 2;
    }
    // Regions from the instantaneous coverage α0 and the true time band α1 (the fraction of
    // the exposure a moving object is the primary surface, by the reference's own sampling).
    let (h, w) = truth[0].dim();
    let mut a0 = Array2::<f64>::zeros((h, w));
    for l in &p.layers[1..] {
        a0 += &l.coverage;
    }
    let a1 = &r.moving_coverage(high.min(256), 1_000_003)?;
    let region = |f: &dyn Fn(f64, f64) -> bool| Array2::from_shape_fn((h, w), |ix| f(a0[ix], a1[ix]));
    let interior = region(&|x, y| x >= 0.999 && y >= 0.999);
    let covered = region(&|x, y| x <= 1e-3 && y > 1e-3);
    let revealed = region(&|x, y| x > 1e-3 && y < 0.999);
    let still = region(&|x, y| x <= 1e-3 && y <= 1e-3);
    Ok(Measured {
        truth,
        t_paper,
        t_range,
        e_paper,
        drt,
        regions: [
            ("moving object interior", interior),
            ("covered background", covered),
            ("revealed background", revealed),
            ("no moving silhouette (shadows, reflections)", still),
        ],
        paper: p,
        scene: s,
    })
}

/// The scene's conclusion line and summary-table row.
fn verdict(name: &str, m: &Measured) -> (String, String) {
    let (drt, t_paper, e_paper) = (&m.drt, m.t_paper, m.e_paper);
    let (mut conclusions, mut summary) = (String::new(), String::new());
    let equal = time_at_error(drt, e_paper);
    let e256 = drt.last().map_or(f64::NAN, |d| d.1);
    let _ = writeln!(
        conclusions,
        "- **{name}**: {}",
        match equal {
            Some((t, n)) if (t / t_paper - 1.0).abs() < 0.2 => format!(
                "a tie in time (DRT with N ≈ {n:.1} matches the paper's RMSE {e_paper:.5} in {:.2}× its time, \
                 within this machine's timing noise), and the paper's method is at its error floor: DRT at \
                 N = 256 reaches {e256:.5}.",
                t / t_paper
            ),
            Some((t, n)) if t > t_paper => format!(
                "the paper's method wins: DRT needs N ≈ {n:.1} and {:.1}× the time to match its RMSE {e_paper:.5}; \
                 past that DRT keeps improving (N = 256: {e256:.5}) while the paper's method stays at its floor.",
                t / t_paper
            ),
            Some((t, n)) => format!(
                "DRT wins: N ≈ {n:.1} already matches the paper's RMSE {e_paper:.5}, in {:.2}× its time — the \
                 paper's method is at its error floor here.",
                t / t_paper
            ),
            None => format!("DRT does not reach the paper's RMSE {e_paper:.5} by N = 256 ({e256:.5})."),
        }
    );
    let _ = writeln!(
        summary,
        "| {name} | {t_paper:.3} s | {e_paper:.5} | {} | {} | {} | {e256:.5} |",
        equal.map_or("—".into(), |e| format!("{:.1}", e.1)),
        equal.map_or("not reached by N = 256".into(), |e| format!("{:.3} s", e.0)),
        equal.map_or(
            "> ".to_string() + &format!("{:.1}×", drt.last().unwrap().0 / t_paper),
            |e| format!("{:.1}×", e.0 / t_paper)
        ),
    );
    (conclusions, summary)
}

/// The scene's chart (written into `out/speed-vs-error/`) and its section of the page.
fn scene_details(out: &Path, name: &str, width: u32, m: &Measured) -> crate::Result<String> {
    let (drt, t_paper, e_paper, truth, p, s) = (&m.drt, m.t_paper, m.e_paper, &m.truth, &m.paper, &m.scene);
    let mut details = String::new();
    let mut chart = LineChart {
        title: format!("{name}: wall time against RMSE ({width} px wide)"),
        x_label: "wall time (s)".into(),
        y_label: "RMSE vs reference".into(),
        series: vec![
            Series {
                label: "distribution ray tracing, N = 1 … 256".into(),
                points: drt.iter().map(|d| (d.0, d.1)).collect(),
                colour: palette(0),
                dashed: false,
            },
            Series {
                label: "paper's method".into(),
                points: vec![(t_paper, e_paper)],
                colour: palette(1),
                dashed: true,
            },
        ],
        log_x: true,
        log_y: true,
    };
    let mut closed = String::new();
    if let Some(exact) = crate::report::closed_form::disc_exposure(s, s.camera.samples as usize) {
        let ex = [exact.clone(), exact.clone(), exact];
        let e_truth = rmse(truth, &ex);
        let e_p = rmse(&p.merged.rgb, &ex);
        closed = format!(
            "Against the closed form: paper's method {e_p:.5}, high-sample reference {e_truth:.5} (its own error).\n\n"
        );
        chart.series.push(Series {
            label: "paper's method vs closed form".into(),
            points: vec![(t_paper, e_p)],
            colour: palette(2),
            dashed: true,
        });
    }
    crate::io::write_atomic(&out.join(format!("speed-vs-error/{name}.png")), &chart.png(800, 500)?)?;
    let mut rows = String::new();
    for (label, mask) in &m.regions {
        let (e, count) = masked_rmse(&p.merged.rgb, truth, mask);
        let (e0, _) = masked_rmse(&p.instantaneous, truth, mask);
        let _ = writeln!(rows, "| {label} | {count} | {e:.5} | {e0:.5} |");
    }
    let _ = write!(
        details,
        "## {name}\n\n![](speed-vs-error/{name}.png)\n\n{closed}| N | DRT time | DRT RMSE |\n|---|---|---|\n{}\n\
         Paper's method: {t_paper:.3} s (median of {PAPER_RUNS} runs, {:.3}–{:.3} s), RMSE {e_paper:.5}. Its error by region (pixels; instantaneous image's \
         error beside it):\n\n| region | pixels | paper's RMSE | instantaneous RMSE |\n|---|---|---|---|\n{rows}\n",
        drt.iter()
            .map(|d| format!("| {} | {:.3} s | {:.5} |", d.2, d.0, d.1))
            .collect::<Vec<_>>()
            .join("\n"),
        m.t_range.0,
        m.t_range.1,
    );
    crate::errln!("{name}: paper {t_paper:.3} s / {e_paper:.5}");
    Ok(details)
}

/// Runs of the paper's method per scene (its time is their median).
const PAPER_RUNS: usize = 5;

/// Log-log interpolation of the DRT time at which its RMSE reaches `target`.
fn time_at_error(points: &[(f64, f64, u32)], target: f64) -> Option<(f64, f64)> {
    for w in points.windows(2) {
        let ((t0, e0, _), (t1, e1, _)) = ((w[0].0, w[0].1, w[0].2), (w[1].0, w[1].1, w[1].2));
        if e0 >= target && e1 <= target && e1 < e0 {
            let f = (e0.ln() - target.ln()) / (e0.ln() - e1.ln());
            let n = (w[0].2 as f64).ln() + f * ((w[1].2 as f64).ln() - (w[0].2 as f64).ln());
            return Some(((t0.ln() + f * (t1.ln() - t0.ln())).exp(), n.exp()));
        }
    }
    points.first().filter(|p| p.1 <= target).map(|p| (p.0, p.2 as f64))
}

/// Default image width of the comparison, pixels.
pub const WIDTH: u32 = 160;
/// Default time samples of the high-sample reference.
pub const HIGH: u32 = 1024;

/// Writes `speed-vs-error.md` and its charts into `out`, at `width` pixels wide, against a
/// reference of `high` time samples.
pub fn run(out: &Path, width: u32, high: u32, costs: &Costs) -> crate::Result<()> {
    let settings = Settings {
        costs: *costs,
        ..Settings::default()
    };
    let out = out.to_path_buf();
    std::fs::create_dir_all(out.join("speed-vs-error")).map_err(|e| crate::Error::Io {
        path: out.clone(),
        message: e.to_string(),
    })?;
    let mut md = format!(
        "# Speed against error\n\nRegenerate with `cargo run --release --bin speed-vs-error` \
         (this run: {width} px wide, high-sample reference N = {high}, {} threads). The paper's time is the median of 5 runs; DRT times are one run \
         each on a shared machine (±30 %). Error: RMSE in linear light against the high-sample reference \
         (`disc`: also against its closed form). DRT = distribution ray tracing in time with N stratified \
         samples per pixel.\n\n",
        rayon::current_num_threads()
    );
    let mut summary = String::from(
        "## Summary\n\n| scene | paper's time | paper's RMSE | DRT N at equal RMSE | DRT time at equal RMSE | \
         time ratio | DRT N=256 RMSE |\n|---|---|---|---|---|---|---|\n",
    );
    let mut details = String::new();
    let mut conclusions = String::from("\n");
    for name in ["fig7", "fig8", "disc", "crossing"] {
        let m = measure(name, width, high, &settings)?;
        let (conclusion, row) = verdict(name, &m);
        conclusions += &conclusion;
        summary += &row;
        details += &scene_details(&out, name, width, &m)?;
        crate::errln!("{name}: paper {:.3} s / {:.5}", m.t_paper, m.e_paper);
    }
    md += &summary;
    md += &conclusions;
    md += "\nTime ratio: DRT's time to reach the paper's RMSE (log-log interpolation between its N), over the \
           paper's time. Regions, from the instantaneous coverage α₀ and the true time band α (the fraction of the \
           exposure a moving object is the primary surface, sampled like the reference): *interior*, α₀ = α = 1; \
           *covered background*, α₀ = 0 < α (swept over during the exposure); *revealed background*, α₀ > 0 and \
           α < 1 (covered at the instant, uncovered for part of the exposure: where the paper's method relies on \
           hidden samples); *no moving silhouette*, α₀ = α = 0, where only moving shadows and reflections err.\n\n";
    md += &details;
    crate::io::write_atomic(&out.join("speed-vs-error.md"), md.as_bytes())?;
    crate::outln!("wrote {}", out.join("speed-vs-error.md").display());
    Ok(())
}
