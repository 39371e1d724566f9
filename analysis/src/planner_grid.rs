//! The convolution report's planner sections: the planner's choice against the measured fastest
//! engine over the in-sample grid (the constants calibrated in the same run), and over a
//! held-out grid with the shipped constants and the calibrated ones.

use super::bench::{chart, image, kernel, predictions, series, time_interleaved, TOLERANCE};
use blurlab::bands::Bands;
use blurlab::convolve::planner::{self, Costs};
use blurlab::convolve::{Boundary, EngineKind, Problem};
use std::fmt::Write as _;
use std::path::Path;

type R<T> = blurlab::Result<T>;

/// Section 3: the planner's choice against the measured fastest over a grid of cases.
pub(super) fn planner_against_fastest(out: &Path, costs: &Costs, md: &mut String) -> R<()> {
    // 3. Planner against the measured fastest.
    let _ = writeln!(
        md,
        "## The planner's choice against the measured fastest (tolerance {TOLERANCE:e})\n"
    );
    let kernels = [
        "uniform:length=1",
        "uniform:length=8",
        "uniform:length=64",
        "uniform:length=512",
        "uniform:length=8,angle=30",
        "uniform:length=64,angle=30",
        "uniform:length=256,angle=60",
        "disc:radius=2",
        "disc:radius=8",
        "disc:radius=32",
        "accel:length=64,angle=20",
        "harmonic:amplitude=20,period=0.5,angle=45",
        "uniform:length=128,angle=90",
    ];
    let mut rows = vec![];
    for &size in &[256usize, 512, 1024, 2048] {
        for &bands in &[1usize, 4] {
            let imgs = Bands::from_fn(bands, |b| image(size, size, 10 + b as u64))?;
            for spec in kernels {
                let k = kernel(spec)?;
                let p = Problem::new(&imgs, k.clone(), Boundary::Zero, None)?;
                let plan = predictions(&p, TOLERANCE, costs);
                let best_pred = plan
                    .estimates
                    .iter()
                    .filter(|e| e.supported && e.error <= TOLERANCE)
                    .map(|e| e.time)
                    .fold(f64::INFINITY, f64::min);
                let candidates: Vec<EngineKind> = plan
                    .estimates
                    .iter()
                    .filter(|e| {
                        e.supported
                            && e.error <= TOLERANCE
                            && (e.time <= (10.0 * best_pred).min(8.0) || e.engine == plan.choice)
                    })
                    .map(|e| e.engine)
                    .collect();
                let times = time_interleaved(&p, &candidates, 5);
                let measured: Vec<(EngineKind, f64)> = candidates.iter().copied().zip(times).collect();
                let (fastest, tbest) = measured.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
                let tchoice = measured.iter().find(|m| m.0 == plan.choice).unwrap().1;
                rows.push((size, bands, spec, plan.choice, tchoice, fastest, tbest));
                blurlab::errln!(
                    "planner {size} {bands} {spec}: {} {:.2} ms vs {} {:.2} ms",
                    plan.choice.name(),
                    tchoice * 1e3,
                    fastest.name(),
                    tbest * 1e3
                );
            }
        }
    }
    let within = rows.iter().filter(|r| r.4 <= 1.1 * r.6).count();
    let _ = writeln!(md, "{} cases (4 sizes × 2 band counts × {} kernels). The planner's choice is within 10% of the measured fastest in **{} of {} ({:.1}%)**; the median ratio choice/fastest is {:.3} and the worst {:.2}.\n", rows.len(), kernels.len(), within, rows.len(), 100.0 * within as f64 / rows.len() as f64, {
        let mut r: Vec<f64> = rows.iter().map(|r| r.4 / r.6).collect();
        r.sort_by(f64::total_cmp);
        r[r.len() / 2]
    }, rows.iter().map(|r| r.4 / r.6).fold(0.0, f64::max));
    let mut ratios: Vec<f64> = rows.iter().map(|r| r.4 / r.6).collect();
    ratios.sort_by(f64::total_cmp);
    chart(
        &out.join("convolution-planner.png"),
        "planner: time of the chosen engine / time of the fastest, sorted",
        "case (sorted)",
        "ratio",
        vec![
            series(
                "chosen / fastest",
                0,
                ratios.iter().enumerate().map(|(i, r)| (i as f64, *r)).collect(),
                true,
            ),
            series("1.1", 3, vec![(0.0, 1.1), (ratios.len() as f64, 1.1)], false),
        ],
        false,
        false,
    )?;
    let _ = writeln!(md, "![planner](convolution-planner.png)\n\n| size | bands | PSF | chosen | time | fastest | time |\n|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {}² | {} | `{}` | {} | {:.2} ms | {} | {:.2} ms |",
            r.0,
            r.1,
            r.2,
            r.3.name(),
            r.4 * 1e3,
            r.5.name(),
            r.6 * 1e3
        );
    }

    Ok(())
}

/// Section 3b: the planner on a grid calibration never saw (non-square sizes, 2 and 3 bands,
/// other lengths, angles, radii and cascades, three tolerances), with the shipped constants
/// and with this run's: the share of cases within 10% of the measured fastest and the worst
/// ratio, for each.
pub(super) fn planner_held_out(calibrated: &Costs, md: &mut String) -> R<()> {
    let shipped = Costs::default();
    let kernels = [
        "uniform:length=3,angle=15",
        "uniform:length=20,angle=75",
        "uniform:length=150,angle=45",
        "uniform:length=700,angle=135",
        "uniform:length=40,angle=26.56505117707799",
        "disc:radius=5",
        "disc:radius=13",
        "accel:length=30,angle=50",
        "harmonic:amplitude=6,period=0.7,angle=10",
        "uniform:length=30,angle=30 disc:radius=4",
    ];
    let sizes = [(640usize, 384usize), (1536, 864), (3000, 200)];
    let tolerances = [1e-12, TOLERANCE, 1e-3];
    let mut rows = vec![];
    for &(w, h) in &sizes {
        for &bands in &[2usize, 3] {
            let imgs = Bands::from_fn(bands, |b| image(w, h, 40 + b as u64))?;
            for spec in kernels {
                let k = kernel(spec)?;
                let p = Problem::new(&imgs, k.clone(), Boundary::Zero, None)?;
                for tolerance in tolerances {
                    rows.push(held_out_case(&p, (w, h, bands, spec, tolerance), &shipped, calibrated));
                }
            }
        }
    }
    // (within 10%, worst ratio) of a choice's time over the fastest.
    let summary = |ratios: Vec<f64>| {
        let within = ratios.iter().filter(|x| **x <= 1.1).count();
        (within, ratios.iter().copied().fold(0.0, f64::max))
    };
    let (sw, sworst) = summary(rows.iter().map(|r| r.shipped.1 / r.fastest.1).collect());
    let (cw, cworst) = summary(rows.iter().map(|r| r.calibrated.1 / r.fastest.1).collect());
    let n = rows.len();
    let _ = writeln!(md, "## The planner out of sample

A grid neither calibration nor the grid above uses: sizes {}, 2 and 3 bands, {} kernels (other lengths, angles, radii, a slope-1/2 line and a cascade), tolerances 1e-12, {TOLERANCE:e} and 1e-3: {n} cases. Candidates (every engine within tolerance predicted within 10× of the best by either set of constants, and both choices) run in turn, medians of 3 rounds.
", sizes.iter().map(|(w, h)| format!("{w}×{h}")).collect::<Vec<_>>().join(", "), kernels.len());
    let _ = writeln!(
        md,
        "| constants | within 10% of the fastest | worst ratio |
|---|---|---|
| shipped defaults (`Costs::default`) | **{sw} of {n} ({:.1}%)** | {sworst:.2} |
| calibrated in this run | **{cw} of {n} ({:.1}%)** | {cworst:.2} |
",
        100.0 * sw as f64 / n as f64,
        100.0 * cw as f64 / n as f64
    );
    let _ = writeln!(md, "{}\n", target_line(&rows, sw));
    let _ = writeln!(
        md,
        "Cases where the shipped defaults' choice is over 10% slower than the fastest:

| size | bands | PSF | tolerance | shipped choice | time | calibrated choice | time | fastest | time |
|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows.iter().filter(|r| r.shipped.1 > 1.1 * r.fastest.1) {
        let _ = writeln!(
            md,
            "| {}×{} | {} | `{}` | {:e} | {} | {:.2} ms | {} | {:.2} ms | {} | {:.2} ms |",
            r.case.0,
            r.case.1,
            r.case.2,
            r.case.3,
            r.case.4,
            r.shipped.0.name(),
            r.shipped.1 * 1e3,
            r.calibrated.0.name(),
            r.calibrated.1 * 1e3,
            r.fastest.0.name(),
            r.fastest.1 * 1e3
        );
    }
    let _ = writeln!(md);
    Ok(())
}

/// One held-out case: its shape, and each set of constants' choice and the fastest engine, with
/// measured seconds.
struct HeldOut {
    case: (usize, usize, usize, &'static str, f64),
    shipped: (EngineKind, f64),
    calibrated: (EngineKind, f64),
    fastest: (EngineKind, f64),
}

/// Times, in turn, every engine within tolerance that either set of constants predicts within
/// 10× of its best, and both choices; medians of 3 rounds.
fn held_out_case(
    p: &Problem,
    case: (usize, usize, usize, &'static str, f64),
    shipped: &Costs,
    calibrated: &Costs,
) -> HeldOut {
    let (w, h, bands, spec, tolerance) = case;
    let a = predictions(p, tolerance, shipped);
    let b = predictions(p, tolerance, calibrated);
    // Time every engine within tolerance whose prediction (either set) is within
    // 10× of that set's best, and both choices.
    let near = |plan: &planner::Plan, e: &planner::Estimate| {
        let best = plan
            .estimates
            .iter()
            .filter(|e| e.supported && e.error <= tolerance)
            .map(|e| e.time)
            .fold(f64::INFINITY, f64::min);
        e.supported && e.error <= tolerance && e.time <= (10.0 * best).min(8.0)
    };
    let candidates: Vec<EngineKind> = EngineKind::all()
        .into_iter()
        .filter(|k| {
            let of = |plan: &planner::Plan| {
                plan.estimates
                    .iter()
                    .find(|e| e.engine == *k)
                    .is_some_and(|e| near(plan, e))
            };
            of(&a) || of(&b) || *k == a.choice || *k == b.choice
        })
        .collect();
    let times = time_interleaved(p, &candidates, 3);
    let t = |e: EngineKind| times[candidates.iter().position(|c| *c == e).expect("timed")];
    let (fastest, tbest) = candidates
        .iter()
        .zip(&times)
        .min_by(|x, y| x.1.total_cmp(y.1))
        .map(|(e, t)| (*e, *t))
        .expect("an engine always qualifies (direct)");
    blurlab::errln!(
                        "held out {w}×{h} {bands} {spec} {tolerance:e}: shipped {} {:.2} ms, calibrated {} {:.2} ms, fastest {} {:.2} ms",
                        a.choice.name(),
                        t(a.choice) * 1e3,
                        b.choice.name(),
                        t(b.choice) * 1e3,
                        fastest.name(),
                        tbest * 1e3
                    );
    HeldOut {
        case,
        shipped: (a.choice, t(a.choice)),
        calibrated: (b.choice, t(b.choice)),
        fastest: (fastest, tbest),
    }
}

/// The target for this grid (the shipped defaults within 10 % of the fastest in at least
/// 95 % of the cases), met or short by how many cases, and the misses grouped by which engine was
/// chosen and which was fastest, with the worst ratio of each group.
fn target_line(rows: &[HeldOut], within: usize) -> String {
    let needed = (0.95 * rows.len() as f64).ceil() as usize;
    let head = format!(
        "**Target** (shipped defaults within 10 % of the fastest in at least 95 % of the cases, {needed} of {}): ",
        rows.len()
    );
    if within >= needed {
        return head + "met.";
    }
    let mut groups: Vec<((&str, &str), usize, f64)> = vec![];
    for r in rows.iter().filter(|r| r.shipped.1 > 1.1 * r.fastest.1) {
        let key = (r.shipped.0.name(), r.fastest.0.name());
        let ratio = r.shipped.1 / r.fastest.1;
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => {
                g.1 += 1;
                g.2 = g.2.max(ratio);
            }
            None => groups.push((key, 1, ratio)),
        }
    }
    let misses: Vec<String> = groups
        .iter()
        .map(|((chosen, fastest), count, worst)| {
            format!("{count} where {chosen} was chosen and {fastest} was fastest (at most {worst:.2}×)")
        })
        .collect();
    head + &format!("short by {} case(s): {}.", needed - within, misses.join("; "))
}
