//! One function per subcommand (except the scene commands, in `render.rs`): parse what the
//! arguments say, call the library, write the files, print one line per file.

use crate::args::{extension, RasterArgs};
use blurlab::error::{finite, Error, Result};
use blurlab::io;
use blurlab::psf;
use blurlab_cli::calibration;
use blurlab_cli::{demo as demo_report, validate as validation};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit status 0, or 1 when something the command checked failed.
fn status(passed: bool) -> ExitCode {
    if passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// `blurlab demo`.
pub fn demo(out: &Path, small: bool) -> Result<ExitCode> {
    let size = if small {
        demo_report::Size::SMALL
    } else {
        demo_report::Size::FULL
    };
    let costs = calibration::costs()?;
    let start = std::time::Instant::now();
    let (_, passed) = demo_report::run(out, size, &costs, demo_report::Validation::Write)?;
    blurlab::outln!(
        "wrote {} ({:.1} s on {} threads)",
        out.join("README.md").display(),
        start.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    Ok(status(passed))
}

/// `blurlab validate`.
pub fn validate(out: &Path) -> Result<ExitCode> {
    Ok(status(validation::regenerate(out)?))
}

/// `blurlab validate --rendered`: the built-in targets (or `targets`), `time_samples` reference
/// samples per point sample.
pub fn validate_rendered(out: &Path, targets: &[std::path::PathBuf], time_samples: u32) -> Result<ExitCode> {
    use blurlab_cli::{rendered, rendered_page};
    if targets.is_empty() {
        return Ok(status(rendered_page::regenerate_with(out, time_samples)?));
    }
    if time_samples == 0 {
        return Err(Error::invalid("time-samples", 0, "at least 1"));
    }
    // Every target is read, and named once, before the first is rendered: a typo in the last one
    // must not cost the renders before it, and two targets of one name would write one page.
    let mut scenes = vec![];
    for t in targets {
        let name = t
            .file_stem()
            .map_or("target".into(), |s| s.to_string_lossy().to_string());
        if scenes.iter().any(|(n, _, _)| *n == name) {
            return Err(Error::invalid(
                "target",
                t.display(),
                format!(
                    "each target once (a target named `{name}` is already given: its pages would be written twice)"
                ),
            ));
        }
        let scene = blurlab::scene::Scene::load_or_builtin(t).map_err(|e| match e {
            // The scene was named by `--target`: the message says so.
            Error::Invalid { field, value, expected } if field == "scene" => Error::Invalid {
                field: "target".into(),
                value,
                expected,
            },
            e => e,
        })?;
        scenes.push((name, t, scene));
    }
    let mut rows = vec![];
    for (name, t, scene) in &scenes {
        rows.push(rendered::run_scene(
            scene,
            (name, &format!("`{}`", t.display())),
            time_samples,
            1,
        )?);
    }
    blurlab::out!("{}", rendered_page::summary(&rows));
    rendered_page::write_reports(out, &rows)?;
    blurlab::outln!("wrote {}", out.join("rendered-mtf.md").display());
    Ok(status(rows.iter().all(|r| r.reference_passes() && r.paper_passes())))
}

/// `blurlab psf`: `.npy` with a JSON sidecar, a `.png` heat map, or `.csv`.
pub fn psf(specs: &[String], out: &Path, raster: &RasterArgs, zoom: Option<u32>) -> Result<ExitCode> {
    let model = raster.model(specs)?;
    let opts = raster.options()?;
    let ext = extension("out", out, &["npy", "png", "csv"])?;
    if let (false, Some(z)) = (ext == "png", zoom) {
        return Err(Error::invalid("zoom", z, "no value unless --out is a .png heat map"));
    }
    let p = psf::build(&model, &opts)?;
    // What the encoding adds to the weights already held.
    let cells = p.weights().len() as f64;
    match ext.as_str() {
        "npy" => blurlab::budget::check("out", out.display(), cells * 16.0)?,
        "csv" => blurlab::budget::check("out", out.display(), cells * (8.0 + io::CSV_BYTES_PER_VALUE as f64))?,
        _ => {}
    }
    // The heat map's default zoom: 8 screen pixels a cell, more for a narrow PSF, so that its
    // short side spans at least 128 screen pixels while its long side stays within 1024 (a 4×1
    // box had been an 8-pixel strip under its own tick label); less for a PSF so wide that the
    // map would pass 2048 pixels. An explicit --zoom is honoured, within the budget.
    let zoom = zoom.unwrap_or_else(|| default_zoom(p.size()));
    match ext.as_str() {
        "npy" => {
            let bytes = io::npy_bytes(p.weights())?;
            let json = psf::sidecar_json(&p, &model, specs)?;
            io::write_set(&[
                (out.to_path_buf(), bytes),
                (out.with_extension("json"), json.into_bytes()),
            ])?;
        }
        "png" => io::write_atomic(out, &blurlab_cli::plot::heatmap_png(&p, specs, zoom)?)?,
        _ => io::write_atomic(out, &io::csv_bytes(p.weights(), &psf::csv_header(&p, specs)))?,
    }
    blurlab::outln!(
        "{}: {}×{} cells, origin ({}, {}), sum {:.15}, L1 error bound {:.2e}",
        out.display(),
        p.size().0,
        p.size().1,
        p.origin()[0],
        p.origin()[1],
        p.sum(),
        p.error_bound()
    );
    Ok(ExitCode::SUCCESS)
}

/// The PSF heat map's zoom for a `(width, height)` PSF when `--zoom` is not given.
fn default_zoom((w, h): (usize, usize)) -> u32 {
    let (short, long) = (w.min(h).max(1), w.max(h).max(1));
    let widen = 128usize.div_ceil(short).min(1024 / long).max(8);
    widen.min(2048 / long).max(1) as u32
}

/// `blurlab mtf`: the chart (PNG or SVG) and optionally its samples as CSV.
pub fn mtf(
    specs: &[String],
    out: &Path,
    svg: bool,
    csv: Option<&Path>,
    angle: Option<f64>,
    points: usize,
    raster: &RasterArgs,
) -> Result<ExitCode> {
    let model = raster.model(specs)?;
    let opts = raster.options()?;
    let angle = match angle {
        Some(a) => finite("angle", a)?,
        None => model.motion_direction(),
    };
    if !(2..=100_000).contains(&points) {
        return Err(Error::invalid("points", points, "between 2 and 100000"));
    }
    match (svg, extension("out", out, if svg { &["svg"] } else { &["png"] })) {
        (_, Ok(_)) => {}
        // The commonest slip: an SVG asked for by its name alone.
        (false, Err(_)) if extension("out", out, &["svg"]).is_ok() => {
            return Err(Error::invalid(
                "out",
                out.display(),
                "a file ending in .png (for an SVG chart add --svg)",
            ))
        }
        (_, Err(e)) => return Err(e),
    }
    let (_, rows) = blurlab::spectrum::mtf_section(&model, &opts, angle, points)?;
    let chart = validation::mtf_chart(&model.describe(), &rows, angle);
    let mut set = vec![(
        out.to_path_buf(),
        if svg {
            chart.svg(900, 640)?.into_bytes()
        } else {
            chart.png(900, 640)?
        },
    )];
    if let Some(path) = csv {
        // An analytic column is empty where the model has no closed form.
        let cell = |x: Option<f64>| x.map(|x| format!("{x:e}")).unwrap_or_default();
        let mut s = String::from("u,v,analytic,grid,numeric,bound\n");
        for r in &rows {
            s.push_str(&format!(
                "{:e},{:e},{},{},{:e},{}\n",
                r.u,
                r.v,
                cell(r.analytic),
                cell(r.grid),
                r.numeric,
                cell(r.bound)
            ));
        }
        set.push((path.to_path_buf(), s.into_bytes()));
    }
    io::write_set(&set)?;
    for (path, _) in &set {
        blurlab::outln!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `blurlab calibrate`: measure the planner's constants and store them.
pub fn calibrate(out: Option<PathBuf>) -> Result<ExitCode> {
    let path = match out.or_else(calibration::path) {
        Some(p) => p,
        None => return Err(Error::invalid("out", "unset", "a path (no HOME to default to)")),
    };
    let costs = blurlab::convolve::planner::calibrate()?;
    let text = costs.to_toml();
    io::write_atomic(
        &path,
        format!("# blurlab cost model constants (seconds per model unit), measured by `blurlab calibrate`\n{text}")
            .as_bytes(),
    )?;
    blurlab::out!("{text}");
    blurlab::outln!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}

/// `blurlab chart`: the built-in test chart, the chart of four blurred squares (`squares`), or a
/// sinusoidal Siemens star of `star` cycles.
pub fn chart(out: &Path, size: usize, bits: u8, squares: bool, star: Option<usize>) -> Result<ExitCode> {
    if !(16..=io::MAX_IMAGE_SIDE as usize).contains(&size) {
        return Err(Error::invalid(
            "size",
            size,
            format!("a side in 16..={}", io::MAX_IMAGE_SIDE),
        ));
    }
    let encoding = match bits {
        8 => io::Encoding::Srgb8,
        16 => io::Encoding::Srgb16,
        b => return Err(Error::invalid("bits", b, "8 or 16")),
    };
    // Three f64 bands, the encoder's buffer and the encoded file: about 48 bytes a pixel.
    blurlab::budget::check("size", size, (size * size) as f64 * 48.0)?;
    let picture = if squares {
        let layout = blurlab::chart::four_squares(size);
        let band = blurlab::chart::squares_chart(size, size, &layout, 0.1, 0.6)?;
        for (k, sq) in layout.iter().enumerate() {
            let mtf50 = sq.blur.crossing(0.5, sq.angle_deg).unwrap_or(f64::NAN);
            blurlab::outln!(
                "square {}: centre ({:.1}, {:.1}), tilt {}°, blur {:?}: MTF50 {mtf50:.4} cycles/pixel along each side's normal",
                k + 1,
                sq.centre.0,
                sq.centre.1,
                sq.angle_deg,
                sq.blur
            );
        }
        io::Picture {
            bands: blurlab::bands::Bands::new(vec![band.clone(), band.clone(), band])?,
            alpha: None,
            encoding,
        }
    } else if let Some(cycles) = star {
        let band = blurlab::chart::siemens_star(size, cycles)?;
        let half = size as f64 / 2.0;
        blurlab::outln!(
            "sinusoidal star of {cycles} cycles: centre ({half}, {half}), radius {:.1} px; measure it with `blurlab sfr {} --star {half},{half},{:.1}`",
            0.45 * size as f64,
            out.display(),
            0.45 * size as f64
        );
        io::Picture {
            bands: blurlab::bands::Bands::new(vec![band.clone(), band.clone(), band])?,
            alpha: None,
            encoding,
        }
    } else {
        blurlab::chart::test_chart(size, encoding)?
    };
    let bytes = io::picture_bytes(&picture, out)?;
    io::write_atomic(out, &bytes)?;
    blurlab::outln!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
