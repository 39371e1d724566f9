//! Speed against error, the user's central question: for `fig7`, `fig8`, `disc` and `crossing`,
//! at 160 px wide (the quick case) and at 640 × 480, the paper's method, the hybrid renderer at
//! several tolerances (THEORY §6.7), the compositor's accumulation of K instants, and
//! distribution ray tracing with N = 1, 2, 4, … time samples: wall time and RMSE against a
//! high-sample reference (for `disc` also its closed form), each method's error by region, how
//! well the hybrid's predicted error map finds the true one, and time ratios at equal error.
//! Writes `reports/speed-vs-error.md` and one chart per scene and size.
//!
//! Run with `cargo run --release -p blurlab-lab --bin speed-vs-error [-- OUT_DIR [WIDTH HIGH_N]]` (defaults:
//! `reports`, both sizes; with a width, that size alone), or as part of the `report` program.

use super::speed_measure::{measure, time_at_error, Measured, Point, Size, PAPER_RUNS, REPEAT_BUDGET, TOLERANCES};
use blurlab::blur::Settings;
use blurlab::convolve::planner::Costs;
use blurlab::metrics::{masked_rmse, rmse};
use blurlab_cli::plot::{palette, LineChart, Series};
use std::fmt::Write as _;
use std::path::Path;

/// The sizes the `report` program measures: the quick case (160 px wide, reference N = 1024, DRT to
/// N = 256) and the real size (640 × 480, reference N = 256, DRT to N = 64; about two minutes a
/// scene on 2 cores).
pub const SIZES: [Size; 2] = [
    Size {
        width: 160,
        high: 1024,
        most: 256,
    },
    Size {
        width: 640,
        high: 256,
        most: 64,
    },
];

/// The scenes compared.
pub const SCENES: [&str; 4] = ["fig7", "fig8", "disc", "crossing"];

/// The hybrid's target against DRT at equal RMSE.
const TARGET_RATIO: f64 = 20.0;

/// Writes `speed-vs-error.md` and its charts into `out` for each of `sizes`.
pub fn run(out: &Path, sizes: &[Size], costs: &Costs) -> blurlab::Result<()> {
    let settings = Settings {
        costs: *costs,
        ..Settings::default()
    };
    std::fs::create_dir_all(out.join("speed-vs-error")).map_err(|e| blurlab::Error::Io {
        path: out.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut md = intro(sizes);
    let mut details = String::new();
    md += "## Summary\n\n| scene | size | paper: time, RMSE | hybrid: tolerance, time, RMSE | DRT N = 16 RMSE | DRT at the hybrid's RMSE: N, time | hybrid's time ratio | re-rendered | recall (of pixels truly above) |\n|---|---|---|---|---|---|---|---|---|\n";
    let mut verdicts = String::new();
    for size in sizes {
        for name in SCENES {
            let m = measure(name, *size, &settings)?;
            let (row, verdict) = summary(name, &m);
            md += &row;
            verdicts += &verdict;
            details += &scene_section(out, name, &m)?;
        }
    }
    md += "\n";
    md += &verdicts;
    md += &definitions();
    md += &details;
    blurlab::io::write_atomic(&out.join("speed-vs-error.md"), md.as_bytes())?;
    blurlab::outln!("wrote {}", out.join("speed-vs-error.md").display());
    Ok(())
}

fn intro(sizes: &[Size]) -> String {
    let list: Vec<String> = sizes
        .iter()
        .map(|s| {
            format!(
                "{} px wide (reference N = {}, DRT and accumulation to {})",
                s.width, s.high, s.most
            )
        })
        .collect();
    format!(
        "# Speed against error\n\nRegenerate with `cargo run --release -p blurlab-lab --bin speed-vs-error` (this run: {}; {} threads). \
         Error: RMSE in linear light against the high-sample reference, which has its own error (the DRT curve's \
         slope gives it: about the DRT RMSE at N equal to the reference's, so RMSEs near it are inflated). Times: the \
         paper's method is the median of {PAPER_RUNS} runs; the hybrid's prediction and re-render, DRT and accumulation \
         are medians of up to three runs while they take under {REPEAT_BUDGET} s, else one run, on a shared machine \
         (±30 %). Stage 1 is counted once: the hybrid's time is the paper's median plus its prediction and re-render. \
         The true error map is the paper's against the reference, so it holds the reference's own error too: at a \
         moving edge a reference of N samples can be off by up to 2/N (0.008 at N = 256), so recall and precision at \
         tolerances near that count the reference's noise as the paper's error.\n\n",
        list.join(" and "),
        rayon::current_num_threads()
    )
}

fn definitions() -> String {
    "\nDefinitions. *DRT*: distribution ray tracing in time with N stratified, jittered samples per pixel. \
     *Accumulation*: the compositor's frame average of K instantaneous images at the midpoints of K equal shares of \
     the shutter. *Velocity-buffer blur*: a game engine's post-process (McGuire et al. 2012, `blur::vector`): one image \
     at mid-exposure, each pixel's screen velocity, tile and neighbour maxima, and 15 depth-weighted samples along the \
     neighbourhood's velocity. *Hybrid* (THEORY §6.7, `render --pixel-error E`): the paper's method, its error predicted per pixel \
     without the reference (probes of the exposure against the method's own model, and stage 1's silhouette samples \
     swept along the path), and DRT only at the pixels predicted above E, each with N = ⌈jumps / 2E⌉ (16 … 256) \
     samples. *Recall*: the share of the pixels whose true error (against the reference) exceeds E that the \
     prediction puts above E; *precision*: the share of the pixels predicted above E whose true error exceeds it; \
     *kept RMSE*: the hybrid's RMSE over the pixels it kept from the paper's method. *Time ratio*: DRT's time to reach \
     the hybrid's RMSE (log-log interpolation between its N) over the hybrid's time. Regions, from the instantaneous \
     coverage α₀ and the true time band α (the fraction of the exposure a moving object is the primary surface, \
     sampled like the reference): *interior*, α₀ = α = 1; *covered background*, α₀ = 0 < α; *revealed background*, \
     α₀ > 0 and α < 1; *no moving silhouette*, α₀ = α = 0, where only moving shadows and reflections err.\n\n"
        .into()
}

/// The hybrid point the summary shows: the fastest whose RMSE is at or below DRT's at N = 16,
/// else the most accurate.
fn chosen(m: &Measured) -> usize {
    let d16 = m.drt.iter().find(|p| p.n == 16).map_or(0.0, |p| p.rmse);
    let meeting = (0..m.hybrid.len())
        .filter(|&i| m.hybrid[i].rmse <= d16)
        .min_by(|&a, &b| m.hybrid[a].total.total_cmp(&m.hybrid[b].total));
    meeting.unwrap_or_else(|| {
        (0..m.hybrid.len())
            .min_by(|&a, &b| m.hybrid[a].rmse.total_cmp(&m.hybrid[b].rmse))
            .unwrap_or(0)
    })
}

/// The scene's summary row and its conclusion.
fn summary(name: &str, m: &Measured) -> (String, String) {
    let (w, h) = (m.scene.camera.width, m.scene.camera.height);
    let d16 = m.drt.iter().find(|p| p.n == 16).map_or(f64::NAN, |p| p.rmse);
    let hp = m.hybrid[chosen(m)];
    let at = time_at_error(&m.drt, hp.rmse);
    let ratio = at.map(|(t, _)| t / hp.total);
    let row = format!(
        "| {name} | {w}×{h} | {:.3} s, {:.5} | {}, {:.3} s, {:.5} | {d16:.5} | {} | {} | {:.1} % | {:.1} % (of {}) |\n",
        m.t_paper.0,
        m.e_paper,
        hp.tolerance,
        hp.total,
        hp.rmse,
        at.map_or(
            format!("not reached by N = {}", m.drt.last().map_or(0, |p| p.n)),
            |(t, n)| format!("{n:.1}, {t:.3} s")
        ),
        ratio.map_or("—".into(), |r| format!("{r:.2}×")),
        100.0 * hp.share,
        100.0 * hp.recall,
        hp.counts.0,
    );
    let mut why = vec![];
    if hp.rmse > d16 {
        why.push(format!("its RMSE {:.5} stays above DRT N = 16's {d16:.5}", hp.rmse));
    }
    if ratio.is_none_or(|r| r < TARGET_RATIO) {
        why.push(format!(
            "it is {} DRT at equal RMSE, short of {TARGET_RATIO}×: the paper's method takes {:.3} s, the prediction {:.3} s \
             over {} probed pixels, and the re-render {:.3} s for {:.1} % of the frame at a mean N of {:.1}",
            ratio.map_or("not comparable with".into(), |r| format!("{r:.2}× faster than")),
            m.t_paper.0,
            hp.predict,
            hp.probed,
            hp.rerender,
            100.0 * hp.share,
            hp.mean_samples
        ));
        if let Some((t, _)) = at {
            why.push(closing(t, m.t_paper.0));
        }
    }
    if hp.recall < 0.9 {
        why.push(format!(
            "its prediction finds {:.1} % of the pixels above the tolerance (target 90 %)",
            100.0 * hp.recall
        ));
    }
    let verdict = if why.is_empty() {
        format!(
            "- **{name}, {w}×{h}**: the hybrid at E = {} meets every target.\n",
            hp.tolerance
        )
    } else {
        format!(
            "- **{name}, {w}×{h}**, hybrid at E = {}: {}.\n",
            hp.tolerance,
            why.join("; ")
        )
    };
    (row, verdict)
}

/// What would close a time-ratio shortfall, given DRT's time `t_drt` at the hybrid's RMSE and
/// the paper's time `t_paper`: the paper's method alone bounds the ratio, whatever the predictor.
fn closing(t_drt: f64, t_paper: f64) -> String {
    let cap = t_drt / t_paper;
    let need = if cap < TARGET_RATIO {
        format!(
            "so {TARGET_RATIO}× needs the paper's method itself {:.1}× faster, not a better predictor",
            TARGET_RATIO / cap
        )
    } else {
        format!(
            "so the prediction and the re-render together must cost under {:.3} s",
            t_drt / TARGET_RATIO - t_paper
        )
    };
    format!(
        "what would close it: with a free prediction and re-render the ratio would be {cap:.1}× (DRT's {t_drt:.3} s over \
         the paper's {t_paper:.3} s), {need}"
    )
}

/// The scene's chart and its section of the page.
fn scene_section(out: &Path, name: &str, m: &Measured) -> blurlab::Result<String> {
    let (w, h) = (m.scene.camera.width, m.scene.camera.height);
    let file = format!("speed-vs-error/{name}-{w}.png");
    blurlab::io::write_atomic(&out.join(&file), &chart(name, m).png(800, 500)?)?;
    let mut s = format!("## {name}, {w}×{h}\n\n![]({file})\n\n");
    if let Some(exact) = crate::closed_form::disc_exposure(&m.scene, m.scene.camera.samples as usize) {
        let ex = blurlab::bands::Bands::from_fn(3, |_| exact.clone())?;
        let _ = writeln!(
            s,
            "Against the closed form: paper's method {:.5}, hybrid at E = {} {:.5}, high-sample reference {:.5} (its own error).\n",
            rmse(&m.paper.merged.rgb, &ex),
            TOLERANCES[2],
            m.hybrid_image.as_ref().map_or(f64::NAN, |h| rmse(h, &ex)),
            rmse(&m.truth, &ex)
        );
    }
    let _ = writeln!(
        s,
        "Paper's method: {:.3} s (median of {PAPER_RUNS} runs, {:.3}–{:.3} s), RMSE {:.5}. Velocity-buffer blur \
         (one image at mid-exposure, {} gather samples): {:.3} s, RMSE {:.5}.\n",
        m.t_paper.0, m.t_paper.1, m.t_paper.2, m.e_paper, m.vector.0.n, m.vector.0.seconds, m.vector.0.rmse
    );
    s += "| N or K | DRT time | DRT RMSE | accumulation time | accumulation RMSE |\n|---|---|---|---|---|\n";
    for (d, a) in m.drt.iter().zip(&m.accumulated) {
        let _ = writeln!(
            s,
            "| {} | {:.3} s | {:.5} | {:.3} s | {:.5} |",
            d.n, d.seconds, d.rmse, a.seconds, a.rmse
        );
    }
    s += "\nThe hybrid, and its prediction against the true error map (Spearman's rank correlation of the two maps over the frame: ";
    let _ = writeln!(s, "{:.3}):\n", m.spearman);
    s += "| tolerance | predict | re-render | total | RMSE | kept RMSE | re-rendered | mean N | probed | recall | precision | truly above / predicted above |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for p in &m.hybrid {
        let _ = writeln!(
            s,
            "| {} | {:.3} s | {:.3} s | {:.3} s | {:.5} | {:.5} | {:.1} % | {:.1} | {} | {:.1} % | {:.1} % | {} / {} |",
            p.tolerance,
            p.predict,
            p.rerender,
            p.total,
            p.rmse,
            p.kept_rmse,
            100.0 * p.share,
            p.mean_samples,
            p.probed,
            100.0 * p.recall,
            100.0 * p.precision,
            p.counts.0,
            p.counts.1
        );
    }
    let exact: Vec<String> = m
        .hybrid
        .iter()
        .filter_map(|p| {
            let (recall, precision, real, flagged) = p.exact?;
            Some(format!(
                "E = {}: recall {:.1} %, precision {:.1} % ({real} / {flagged})",
                p.tolerance,
                100.0 * recall,
                100.0 * precision
            ))
        })
        .collect();
    if !exact.is_empty() {
        let _ = writeln!(
            s,
            "\nAgainst the closed form instead of the reference (the true error without the reference's own noise, which at a \
             moving edge reaches 2/N): {}.",
            exact.join("; ")
        );
    }
    let _ = writeln!(
        s,
        "\nError by region (RMSE; pixels):\n\n| region | pixels | instantaneous | paper | hybrid E = {} | velocity-buffer blur | accumulation K = 16 | DRT N = 16 |\n|---|---|---|---|---|---|---|---|",
        TOLERANCES[2]
    );
    for (label, mask) in &m.regions {
        let e = |img: Option<&blurlab::bands::Bands>| match img {
            None => "—".to_string(),
            Some(img) => format!("{:.5}", masked_rmse(img, &m.truth, mask).0),
        };
        let count = mask.iter().filter(|&&b| b).count();
        let _ = writeln!(
            s,
            "| {label} | {count} | {} | {} | {} | {} | {} | {} |",
            e(Some(&m.paper.instantaneous)),
            e(Some(&m.paper.merged.rgb)),
            e(m.hybrid_image.as_ref()),
            e(Some(&m.vector.1)),
            e(m.at16.1.as_ref()),
            e(m.at16.0.as_ref())
        );
    }
    s += "\n";
    blurlab::errln!("{name} {w}×{h}: paper {:.3} s / {:.5}", m.t_paper.0, m.e_paper);
    Ok(s)
}

fn chart(name: &str, m: &Measured) -> LineChart {
    let pts = |c: &[Point]| c.iter().map(|p| (p.seconds, p.rmse)).collect::<Vec<_>>();
    LineChart {
        title: format!(
            "{name}: wall time against RMSE ({}×{})",
            m.scene.camera.width, m.scene.camera.height
        ),
        x_label: "wall time (s)".into(),
        y_label: "RMSE vs reference".into(),
        series: vec![
            Series {
                label: format!("distribution ray tracing, N = 1 … {}", m.drt.last().map_or(0, |p| p.n)),
                points: pts(&m.drt),
                colour: palette(0),
                dashed: false,
            },
            Series {
                label: format!(
                    "accumulation of K instants, K = 1 … {}",
                    m.accumulated.last().map_or(0, |p| p.n)
                ),
                points: pts(&m.accumulated),
                colour: palette(3),
                dashed: false,
            },
            Series {
                label: format!("hybrid, E = {} … {}", TOLERANCES[0], TOLERANCES[TOLERANCES.len() - 1]),
                points: m.hybrid.iter().map(|p| (p.total, p.rmse)).collect(),
                colour: palette(2),
                dashed: false,
            },
            Series {
                label: "velocity-buffer blur (McGuire et al. 2012)".into(),
                points: vec![(m.vector.0.seconds, m.vector.0.rmse)],
                colour: palette(4),
                dashed: true,
            },
            Series {
                label: "paper's method".into(),
                points: vec![(m.t_paper.0, m.e_paper)],
                colour: palette(1),
                dashed: true,
            },
        ],
        log_x: true,
        log_y: true,
        marks: vec![],
    }
}
