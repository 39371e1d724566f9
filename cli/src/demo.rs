//! `blurlab demo`: the paper's figures end to end, measured, into one folder with a Markdown page.
//!
//! - Figure 4: the built-in test chart, its spectrum, that spectrum times the PSF's transfer
//!   function, and the blurred chart.
//! - Figure 7: the magnet and balls (a) instantaneous, (b) exposure `T`, (c) exposure `2T`, (d)
//!   multiple exposure (five openings of `0.2T` every `0.4T` over `2T`).
//! - Figure 8: the moving die and glass balls in a mirror, (a) instantaneous, (b) exposure `T`.
//!
//! Each blurred figure stands beside its distribution-ray-traced reference and the error map,
//! with times and RMSE; then the validation table and the MTF gallery.

use blurlab::blur::Settings;
use blurlab::convolve::planner::Costs;
use blurlab::error::Result;
use blurlab::io;
use blurlab::pipeline::{compute, Options, Summary};
use blurlab::psf::shutter::ShutterSpec;
use blurlab::scene::Scene;
use std::fmt::Write as _;
use std::path::Path;

/// Demo size settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Size {
    /// Image size divisor against the built-in scenes (1: 320 × 240).
    pub divisor: u32,
    /// Reference time samples.
    pub reference: u32,
}

impl Size {
    /// The default demo: full built-in resolution, 32 time samples per reference pixel.
    pub const FULL: Size = Size {
        divisor: 1,
        reference: 32,
    };
    /// The CI demo: a quarter of the resolution, 4 time samples.
    pub const SMALL: Size = Size {
        divisor: 4,
        reference: 4,
    };
}

/// Figure 4's panels into `dir`: log-magnitude spectra (luminance) of the image, of the PSF's
/// transfer function and of their product, on the image's grid, and of the blurred image.
pub fn write_spectra(dir: &Path, picture: &io::Picture, psf: &blurlab::psf::Psf, blurred: &io::Picture) -> Result<()> {
    let files = spectra_files(picture, psf.weights().view(), blurred)?;
    io::write_set(&files.into_iter().map(|(n, b)| (dir.join(n), b)).collect::<Vec<_>>())
}

/// Memory [`spectra_files`] needs for a `w × h` picture and a `kw × kh` kernel, beyond the
/// pictures it is given: per cell of the transform grid, the luminance (8 bytes), a complex
/// spectrum and its FFT's scratch (32), the three magnitudes and the blurred one (32), the
/// centred copy a panel draws (8), and the panel's raster and encoding (about 16): 96 bytes.
pub fn spectra_bytes((w, h): (usize, usize), (kw, kh): (usize, usize)) -> f64 {
    (w.max(kw) * h.max(kh)) as f64 * 96.0
}

/// Figure 4's panels as `(file name, PNG bytes)`: see [`write_spectra`]. `kernel` is the PSF's
/// weights on the pixel grid (`[row, column]`). |G| equals |F·H| where the blur was periodic
/// (`Boundary::Wrap`); another boundary adds its edges' spectrum (a cross on both axes).
pub fn spectra_files(
    picture: &io::Picture,
    kernel: ndarray::ArrayView2<f64>,
    blurred: &io::Picture,
) -> Result<Vec<(&'static str, Vec<u8>)>> {
    use blurlab::spectrum::Spectrum;
    let l = picture.luminance();
    let (h, w) = l.dim();
    let (kh, kw) = kernel.dim();
    let (nx, ny) = (w.max(kw), h.max(kh));
    let f = Spectrum::of_array(l.view(), nx, ny, 1.0).magnitude();
    let hmag = Spectrum::of_array(kernel, nx, ny, 1.0).magnitude();
    let product = &f * &hmag;
    let panels = [
        ("image-spectrum.png", "|F|: the image's spectrum", &f),
        ("psf-transfer.png", "|H|: the PSF's transfer function", &hmag),
        ("product-spectrum.png", "|F·H|: their product", &product),
    ];
    let mut files = vec![];
    for (name, title, values) in panels {
        files.push((name, spectrum_png(values, title)?));
    }
    let blurred_lum = Spectrum::of_array(blurred.luminance().view(), nx, ny, 1.0).magnitude();
    files.push((
        "blurred-spectrum.png",
        spectrum_png(&blurred_lum, "|G|: the blurred image's spectrum")?,
    ));
    Ok(files)
}

/// One log-magnitude spectrum panel of figure 4: DC in the centre, axes in cycles per pixel, a
/// colour bar of `|X|` relative to the panel's peak over six decades.
fn spectrum_png(magnitude: &ndarray::Array2<f64>, title: &str) -> Result<Vec<u8>> {
    use crate::plot::{Axis, ColourMap, MapScale, Ramp};
    let (h, w) = magnitude.dim();
    let peak = magnitude.iter().cloned().fold(0.0, f64::max);
    ColourMap {
        values: &ColourMap::centred(magnitude),
        zoom: 1,
        title: title.into(),
        x: Axis::frequencies(w, "u (cycles per pixel)"),
        y: Axis::frequencies(h, "v (cycles per pixel, down)"),
        scale: MapScale::Log {
            max: peak,
            decades: 6.0,
        },
        ramp: Ramp::Grey,
        bar_label: format!(
            "magnitude relative to the peak ({}), log scale",
            crate::plot::number(peak)
        ),
    }
    .png()
}

fn figure4(dir: &Path, size: Size, costs: &Costs) -> Result<String> {
    let side = (256 / size.divisor as usize).max(32);
    let chart = blurlab::chart::test_chart(side, io::Encoding::Srgb8)?;
    let spec = "uniform:length=16,angle=30";
    let model = blurlab::psf::spec::Model::from_specs(&[spec])?;
    let psf = blurlab::psf::build(&model, &blurlab::psf::Options::default())?;
    let kernel = blurlab::convolve::Kernel::from_psf(&psf)?;
    // A periodic boundary, so that the blurred image's DFT is exactly the product of the two
    // panels before it (a reflected or zero border adds the border's own spectrum, a cross on
    // both axes): a circular convolution is the product of the DFTs (THEORY §7.2).
    let (bands, plan) = blurlab::convolve::convolve_auto(
        &chart.bands,
        &kernel,
        blurlab::convolve::Boundary::Wrap,
        None,
        5e-6,
        costs,
    )?;
    let blurred = io::Picture {
        bands,
        alpha: None,
        encoding: io::Encoding::Srgb8,
    };
    let fig = dir.join("fig4");
    std::fs::create_dir_all(&fig).map_err(|e| blurlab::Error::Io {
        path: fig.clone(),
        message: e.to_string(),
    })?;
    io::write_atomic(
        &fig.join("original.png"),
        &io::picture_bytes(&chart, Path::new("o.png"))?,
    )?;
    io::write_atomic(
        &fig.join("blurred.png"),
        &io::picture_bytes(&blurred, Path::new("b.png"))?,
    )?;
    write_spectra(&fig, &chart, &psf, &blurred)?;
    Ok(format!(
        "## Figure 4: blurring in the frequency domain\n\nThe built-in test chart ({side}×{side}), PSF \
         `{spec}` (engine `{}`), blurred with a periodic boundary: the picture wraps round at its borders, \
         and in exchange the blurred image's spectrum |G| is exactly |F|·|H| (a reflected or zero border \
         would add its own spectrum, a cross on both axes).\n\n| original | its spectrum | × the PSF's transfer function | blurred | \
         blurred's spectrum |\n|---|---|---|---|---|\n| ![](fig4/original.png) | ![](fig4/image-spectrum.png) | \
         ![](fig4/product-spectrum.png) | ![](fig4/blurred.png) | ![](fig4/blurred-spectrum.png) |\n\nThe \
         transfer function alone: ![](fig4/psf-transfer.png)\n\n",
        plan.choice.name()
    ))
}

fn shutter(json: serde_json::Value) -> Result<ShutterSpec> {
    serde_json::from_value(json).map_err(|e| blurlab::Error::Unsupported(format!("built-in shutter: {e}")))
}

/// One blurred figure: run, write into `dir/<key>/`, and return its table row.
fn panel(
    dir: &Path,
    key: &str,
    title: &str,
    scene: &Scene,
    size: Size,
    costs: &Costs,
    bar: &blurlab::progress::Bar,
) -> Result<(String, Summary)> {
    let opts = Options {
        reference: Some(size.reference),
        settings: Settings {
            costs: *costs,
            ..Settings::default()
        },
        ..Options::default()
    };
    let (images, summary) = compute(scene, key, &opts)?;
    crate::run_folder::write(&dir.join(key), &images, &summary, false)?;
    bar.inc(1);
    let row = format!(
        "| {title} | ![]({key}/instantaneous.png) | ![]({key}/blurred.png) | ![]({key}/reference.png) | \
         ![]({key}/error.png) | {:.2} s | {:.2} s | {:.4} ({:.1} dB) | {:.4} |\n",
        summary.seconds_paper,
        summary.seconds_reference.unwrap_or(f64::NAN),
        summary.rmse_blurred.unwrap_or(f64::NAN),
        summary.psnr_blurred.unwrap_or(f64::NAN),
        summary.rmse_instantaneous.unwrap_or(f64::NAN),
    );
    Ok((row, summary))
}

/// The hybrid's tolerance in the demo (per-pixel RMS, linear light).
pub const HYBRID_TOLERANCE: f64 = 0.005;

/// The hybrid renderer on `fig8` and `crossing`, where the paper's method has its floor: each
/// run's folder `<scene>-hybrid/`, and the page's section.
fn hybrid_section(dir: &Path, size: Size, costs: &Costs) -> Result<String> {
    let mut rows = String::new();
    for name in ["fig8", "crossing"] {
        let scene = scaled(name, size)?;
        let key = format!("{name}-hybrid");
        let opts = Options {
            reference: Some(size.reference),
            settings: Settings {
                costs: *costs,
                ..Settings::default()
            },
            hybrid: Some(blurlab::blur::HybridOptions::at(HYBRID_TOLERANCE)),
            ..Options::default()
        };
        let (images, summary) = compute(&scene, &key, &opts)?;
        crate::run_folder::write(&dir.join(&key), &images, &summary, false)?;
        let h = summary.hybrid.as_ref().expect("asked for");
        let _ = writeln!(
            rows,
            "| {name} | ![]({key}/blurred.png) | ![]({key}/predicted-error.png) | ![]({key}/error.png) | \
             ![]({key}/hybrid.png) | {:.4} | {:.4} | {:.1} % (mean N {:.1}) | {:.2} s + {:.2} s + {:.2} s |",
            summary.rmse_blurred.unwrap_or(f64::NAN),
            h.rmse.unwrap_or(f64::NAN),
            100.0 * h.share_rerendered,
            h.mean_samples,
            summary.seconds_paper,
            h.seconds_predict,
            h.seconds_rerender,
        );
    }
    Ok(format!(
        "## Exactness only where the method errs: the hybrid\n\n`blurlab render SCENE --pixel-error {HYBRID_TOLERANCE}`: \
         the paper's error predicted per pixel without the reference (THEORY §6.7), and only the pixels predicted \
         above the tolerance re-rendered by stratified time sampling. RMSEs against the reference of {} time \
         samples (whose own error they include); times: paper + prediction + re-render.\n\n| scene | paper's method | \
         predicted error | true error | hybrid | paper's RMSE | hybrid's RMSE | re-rendered | time |\n\
         |---|---|---|---|---|---|---|---|---|\n{rows}\n",
        size.reference
    ))
}

fn scaled(name: &str, size: Size) -> Result<Scene> {
    let mut s = Scene::load_or_builtin(Path::new(name))?;
    s.camera.width = (s.camera.width / size.divisor).max(8);
    s.camera.height = (s.camera.height / size.divisor).max(8);
    Ok(s)
}

/// Where the demo's validation table and MTF gallery go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Validation<'a> {
    /// Into `validation/` beside the page (a demo folder that stands alone).
    Write,
    /// Not written: the page links to the ones already in this folder (relative to the page),
    /// as the lab's `report` program does for `reports/figures/` (`..`: `reports/validation.md`).
    LinkTo(&'a str),
}

/// Writes the whole demo into `dir` and returns the Markdown page's text (also written as
/// `dir/README.md`) and whether every validation case passed. `costs`: the planner's constants.
pub fn run(dir: &Path, size: Size, costs: &Costs, validation: Validation) -> Result<(String, bool)> {
    let start = std::time::Instant::now();
    std::fs::create_dir_all(dir).map_err(|e| blurlab::Error::Io {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut md = String::from(
        "# blurlab demo: Potmesil & Chakravarty (1983), end to end\n\nRegenerate with `cargo run --release -- demo`. \
         Every blurred image (the paper's method: one instantaneous render, per-object PSFs from the projected \
         paths, convolution, time-and-depth merge) stands beside a distribution-ray-traced reference and the \
         per-pixel RMS error (linear light; black 0 → yellow at the 99th percentile of the run's non-zero errors, rounded up to 1, 2 or 5 × 10ᵏ, read from its colour bar). Times are wall clock on this machine.\n\n",
    );
    md += &figure4(dir, size, costs)?;
    let bar = blurlab::progress::Bar::new(6, "demo");
    let header = "| panel | instantaneous | paper's method | reference | error | paper's time | reference time | \
                  RMSE (PSNR) | RMSE if not blurred |\n|---|---|---|---|---|---|---|---|---|\n";
    // Figure 7.
    let mut fig7 = scaled("fig7", size)?;
    let mut rows = String::new();
    let (row, _) = panel(dir, "fig7b", "(b) exposure T", &fig7, size, costs, &bar)?;
    rows += &row;
    fig7.shutter = shutter(serde_json::json!({"kind": "box", "start": 0.0, "length": 2.0}))?;
    let (row, _) = panel(dir, "fig7c", "(c) exposure 2T", &fig7, size, costs, &bar)?;
    rows += &row;
    fig7.shutter = shutter(serde_json::json!({"kind": "multi", "count": 5, "period": 0.4, "open": 0.2}))?;
    let (row, _) = panel(dir, "fig7d", "(d) multiple exposure", &fig7, size, costs, &bar)?;
    rows += &row;
    let _ = write!(
        md,
        "## Figure 7: a magnet and ten balls accelerating toward it\n\n(a) the instantaneous image is the \
         second column of every row. {}×{}, reference {} time samples per pixel.\n\n{header}{rows}\n",
        fig7.camera.width, fig7.camera.height, size.reference
    );
    // Figure 8.
    let fig8 = scaled("fig8", size)?;
    let (row, _) = panel(dir, "fig8b", "(b) exposure T", &fig8, size, costs, &bar)?;
    let _ = write!(
        md,
        "## Figure 8: a moving die and three glass balls in a mirror\n\n(a) instantaneous: second column. The \
         reflections and refractions of each moving object are blurred with that object's PSF (its `gain` \
         and `loss` bands); its images in the planar mirror move along its path reflected in the mirror \
         (THEORY §6.6).\n\n{header}{row}\n"
    );
    // The two scenes with known closed form and known failure.
    let mut rows = String::new();
    for (name, title) in [
        ("disc", "disc (closed form)"),
        ("crossing", "crossing (depth order changes)"),
    ] {
        let s = scaled(name, size)?;
        let (row, _) = panel(dir, name, title, &s, size, costs, &bar)?;
        rows += &row;
    }
    let _ = write!(
        md,
        "## Where the method is exact and where it is not\n\n{header}{rows}\n`crossing`: two balls whose \
         depth order changes during the exposure; each layer has one mean depth, so the merge cannot \
         change their order mid-exposure (the paper's known limitation).\n\n"
    );
    md += &hybrid_section(dir, size, costs)?;
    // Validation and MTF gallery: the table on the page (no second page heading), the files
    // beside it or linked.
    let results = crate::validate::run_all()?;
    let folder = match validation {
        Validation::Write => {
            crate::validate::write_reports(&dir.join("validation"), &results)?;
            "validation"
        }
        Validation::LinkTo(rel) => rel,
    };
    let passed = results.iter().filter(|r| r.passed()).count();
    let table: String = crate::validate::report(&results)
        .lines()
        .filter(|l| l.starts_with('|'))
        .map(|l| format!("{l}\n"))
        .collect();
    let _ = write!(
        md,
        "## PSF validation and MTF gallery\n\n{passed} of {} cases pass ([validation page]({folder}/validation.md) \
         with what each column means, [MTF gallery]({folder}/mtf-gallery.md)):\n\n{table}\n",
        results.len(),
    );
    // The rendered MTF: the renderer's pictures measured against the analytic H.
    let rendered = crate::rendered::run_all(size.reference)?;
    let rendered_page = match validation {
        Validation::Write => {
            crate::rendered_page::write_reports(dir, &rendered)?;
            "rendered-mtf.md".to_string()
        }
        Validation::LinkTo(rel) => format!("{rel}/rendered-mtf.md"),
    };
    let rendered_passed = rendered
        .iter()
        .filter(|r| r.reference_passes() && r.paper_passes())
        .count();
    let table: String = crate::rendered_page::table(&rendered)
        .lines()
        .map(|l| format!("{}\n", l.replace("](#", &format!("]({rendered_page}#"))))
        .collect();
    let _ = write!(
        md,
        "## Rendered MTF: the renders measured against the analytic H\n\n{rendered_passed} of {} slanted-edge \
         targets pass, reference with {} time samples per point sample ([rendered-MTF page]({rendered_page}) with \
         each target's chart and what each column means):\n\n{table}\n",
        rendered.len(),
        size.reference,
    );
    let _ = writeln!(
        md,
        "Demo wall time: {:.1} s on {} threads.",
        start.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    io::write_atomic(&dir.join("README.md"), md.as_bytes())?;
    Ok((md, passed == results.len() && rendered_passed == rendered.len()))
}
