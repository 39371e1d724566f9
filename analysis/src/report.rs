//! `reports/` regenerated as a whole or in parts, with its index: the validation table and MTF
//! gallery and the rendered MTF (the command line's `validate` pages), the paper's figures (its
//! demo), speed against error, the convolution engines, the comparison with SciPy, OpenCV and
//! FFTW (`analysis/peers`) and the fuzzing report (the `fuzz` program, through cargo).

use blurlab::convolve::planner::Costs;
use blurlab::error::{Error, Result};
use blurlab::io;
use std::fmt::Write as _;
use std::path::Path;

/// The parts of the `report` program: `(name, file, what it is)`.
pub const PARTS: &[(&str, &str, &str)] = &[
    (
        "validation",
        "validation.md",
        "every rasterised PSF against its analytic pixel-grid transfer function, with the bound each gap must meet; the MTF gallery (mtf-gallery.md)",
    ),
    (
        "rendered-mtf",
        "rendered-mtf.md",
        "slanted-edge targets rendered by the reference and by the paper's method, their measured SFR against the analytic H (continuous and pixel-grid), with derived bounds",
    ),
    (
        "figures",
        "figures/README.md",
        "the paper's figures 4, 7 and 8 end to end (the `demo`), each beside its distribution-ray-traced reference and error map",
    ),
    (
        "speed-vs-error",
        "speed-vs-error.md",
        "the paper's method, the hybrid at four tolerances, accumulation of K instants, a velocity-buffer blur and distribution ray tracing at 160 px and 640 × 480: time, error, error by region, the predicted error's recall, precision and rank correlation, time ratios at equal error",
    ),
    (
        "shading-cost",
        "shading-cost.md",
        "the heavy scenes (a 409 600-triangle BVH, 32 lights, depth 4) at 640 × 480 and a sweep of their lights, triangles and depth: stage 1 and stage 2 apart, the paper's method against DRT and accumulation at equal RMSE with 95 % intervals, the crossover",
    ),
    (
        "convolution",
        "convolution.md",
        "the convolution engines: crossovers, growth with image size, the oblique-line target, the planner against the measured fastest in sample and on a held-out grid, speed against error",
    ),
    (
        "roofline",
        "roofline.md",
        "the machine's measured f64 and f32 arithmetic peak and memory bandwidth, and each spatial engine's achieved rate on the peers cases, one thread",
    ),
    (
        "peers",
        "peers.md",
        "blurlab's engines against SciPy and OpenCV on the same images, and its raw 2-D transform against FFTW, in the same run",
    ),
    (
        "sfr-peers",
        "sfr-peers.md",
        "blurlab's slanted-edge SFR against the ISO 12233 reference (sfrmat5) and MTF Mapper on the same noisy and clean synthetic edges of closed-form SFR",
    ),
    (
        "fuzz",
        "fuzz.md",
        "10⁵ generated cases through the binary: panics, aborts, hangs, non-finite outputs, files left, messages, and peak memory against the budget",
    ),
];

/// Regenerates the parts named in `only` (all when empty) under `out` and rewrites the index
/// `out/README.md`; returns whether every validation case passed. `costs`: the planner's
/// constants for the figures and the speed-against-error report.
pub fn run(out: &Path, only: &[String], costs: &Costs) -> Result<bool> {
    for o in only {
        if !PARTS.iter().any(|p| p.0 == o) {
            return Err(Error::invalid(
                "only",
                o,
                PARTS.iter().map(|p| p.0).collect::<Vec<_>>().join(", "),
            ));
        }
    }
    let wanted = |name: &str| only.is_empty() || only.iter().any(|o| o == name);
    std::fs::create_dir_all(out).map_err(|e| Error::Io {
        path: out.to_path_buf(),
        message: e.to_string(),
    })?;
    let commit = source_version();
    let mut ok = true;
    let mut status: Vec<(&str, String)> = vec![];
    for (name, _, _) in PARTS {
        if !wanted(name) {
            continue;
        }
        let start = std::time::Instant::now();
        blurlab::errln!("report: {name}…");
        let result: Result<String> = match *name {
            "validation" => blurlab_cli::validate::regenerate(out).map(|pass| {
                ok &= pass;
                "regenerated".into()
            }),
            "rendered-mtf" => blurlab_cli::rendered_page::regenerate(out).map(|pass| {
                ok &= pass;
                "regenerated".into()
            }),
            "figures" => blurlab_cli::demo::run(
                &out.join("figures"),
                blurlab_cli::demo::Size::FULL,
                costs,
                blurlab_cli::demo::Validation::LinkTo(".."),
            )
            .map(|(_, pass)| {
                ok &= pass;
                "regenerated".into()
            }),
            "speed-vs-error" => {
                crate::speed_vs_error::run(out, &crate::speed_vs_error::SIZES, costs).map(|_| "regenerated".into())
            }
            "shading-cost" => crate::shading_cost::run(out, crate::shading_cost::FULL, crate::shading_cost::SWEEP)
                .map(|_| "regenerated".into()),
            "convolution" => crate::convolution::report(out).map(|_| "regenerated".into()),
            "roofline" => crate::roofline::report(out).map(|_| "regenerated".into()),
            "fuzz" => Ok(run_fuzz(&out.join("fuzz.md"))),
            "sfr-peers" => crate::sfr_real::regenerate(out, crate::sfr_peers::SEEDS),
            _ => {
                let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("peers");
                match std::process::Command::new("bash")
                    .arg(&script)
                    .arg(out.join("peers.md"))
                    .status()
                {
                    Ok(s) if s.success() => Ok("regenerated".into()),
                    Ok(s) => Ok(format!(
                        "not regenerated (analysis/peers exited with {s}); the file is from an earlier run"
                    )),
                    Err(e) => Ok(format!("not regenerated ({e}); the file is from an earlier run")),
                }
            }
        };
        let what = result?;
        status.push((
            name,
            format!("{what} in {:.0} s by commit `{commit}`", start.elapsed().as_secs_f64()),
        ));
    }
    write_index(out, &status)?;
    Ok(ok)
}

/// Runs the fuzzing harness (the lab's `fuzz` program, built by cargo from this checkout) against
/// the `blurlab` program beside this one, writing `file`; says what happened (an earlier file is
/// kept if it cannot run).
fn run_fuzz(file: &Path) -> String {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let binary = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join("blurlab")))
        .filter(|b| b.is_file());
    let mut command = std::process::Command::new("cargo");
    command
        .current_dir(manifest)
        .args([
            "run",
            "--release",
            "--quiet",
            "-p",
            "blurlab-lab",
            "--bin",
            "fuzz",
            "--",
            "--out",
        ])
        .arg(file);
    if let Some(b) = binary {
        command.arg("--binary").arg(b);
    }
    match command.status() {
        Ok(s) if s.success() => "regenerated".into(),
        Ok(s) => format!("not regenerated (the fuzzing harness exited with {s}); the file is from an earlier run"),
        Err(e) => format!("not regenerated (cargo: {e}); the file is from an earlier run"),
    }
}

/// The index `out/README.md`: each part, what it shows, and its last run (kept from the previous
/// index for parts not run now).
fn write_index(out: &Path, status: &[(&str, String)]) -> Result<()> {
    let mut md = format!(
        "# Reports\n\nEverything here is regenerated by `cargo run --release -p blurlab-lab --bin report` (the whole takes \
         about the sum of the parts' last times below; `--only PART,…` runs some of them), on {} threads; each part names the commit of the \
         checkout that built it (`-dirty`: with uncommitted changes).\n\n\
         | report | what it shows | last run |\n|---|---|---|\n",
        rayon::current_num_threads()
    );
    let previous = std::fs::read_to_string(out.join("README.md")).unwrap_or_default();
    for (name, file, what) in PARTS {
        let last = status
            .iter()
            .find(|s| s.0 == *name)
            .map(|s| s.1.clone())
            .or_else(|| {
                // Keep the earlier run's line for parts not run now.
                previous
                    .lines()
                    .find(|l| l.starts_with(&format!("| [{name}]")))
                    .and_then(|l| l.rsplit('|').nth(1).map(|c| c.trim().to_string()))
            })
            .unwrap_or_else(|| "not run".into());
        let _ = writeln!(md, "| [{name}]({file}) | {what} | {last} |");
    }
    md += "\nThe standalone programs: `cargo run --release -p blurlab-lab --bin convolution`, `cargo run --release -p \
           blurlab-lab --bin speed-vs-error`, `cargo run --release -p blurlab-lab --bin shading-cost`, `analysis/peers`, `cargo run --release -p blurlab-lab --bin fuzz`, \
           `cargo run --release -- demo --out reports/figures`, `cargo run --release -- validate`, `cargo run --release -- \
           validate --rendered`.\n";
    io::write_atomic(&out.join("README.md"), md.as_bytes())?;
    blurlab::outln!("wrote {}", out.join("README.md").display());
    Ok(())
}

/// The checkout's commit, with `-dirty` when files outside `reports/` (the outputs themselves)
/// differ from it; `unknown` outside a checkout.
fn source_version() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
            .output()
            .ok()
    };
    let Some(head) = git(&["rev-parse", "--short=7", "HEAD"]).filter(|o| o.status.success()) else {
        return "unknown".into();
    };
    let head = String::from_utf8_lossy(&head.stdout).trim().to_string();
    let clean = git(&["diff", "--quiet", "HEAD", "--", ".", ":(exclude)reports"]).is_some_and(|o| o.status.success());
    if clean {
        head
    } else {
        format!("{head}-dirty")
    }
}
