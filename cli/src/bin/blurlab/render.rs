//! The scene subcommands: `render` (a folder end to end, or one image), `scenes` and `paths`.

use crate::args::extension;
use blurlab::blur::MAX_PROBES;
use blurlab::blur::{HybridOptions, Settings};
use blurlab::error::{positive, Error, Result};
use blurlab::io;
use blurlab::pipeline::{self, Summary};
use blurlab::render::{layers as build_layers, layers_exr, to_csv, Projector, Renderer};
use blurlab::scene::{Limits, Scene, BUILTIN};
use blurlab_cli::calibration;
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The arguments of `blurlab render`.
#[derive(Args)]
pub struct RenderArgs {
    /// Scene file (TOML) or built-in scene name (`blurlab scenes`).
    pub scene: PathBuf,
    /// Output folder, or a single .png/.exr image.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Time samples per sub-pixel sample for the reference image (1..=4096).
    #[arg(long)]
    pub reference: Option<u32>,
    /// Seed of the reference's time jitter (default 1; only with --reference).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Also write the typed samples as CSV (`kind,x,y,r,g,b,depth,object,weight,layer,direct,mirror`).
    #[arg(long)]
    pub samples: Option<PathBuf>,
    /// Also write the layers as one multi-layer OpenEXR file: layers `stationary` and
    /// `object-<id>`, channels R, G, B, coverage and Z (depth).
    #[arg(long)]
    pub layers: Option<PathBuf>,
    /// Largest accepted image width or height (pixels).
    #[arg(long, default_value_t = blurlab::scene::MAX_RESOLUTION)]
    pub max_resolution: u32,
    /// Largest space-variance figure (pixels) for one PSF per object; past it, the object is
    /// blurred piecewise with regional PSFs.
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub max_variance: f64,
    /// Largest displacement (pixels) that timing a travelling curtain's band of lines at its
    /// centre may cost; smaller gives more, narrower bands (THEORY §4.3).
    #[arg(long, default_value_t = 0.1, alias = "band-tolerance", allow_hyphen_values = true)]
    pub band_displacement: f64,
    /// Hybrid rendering: predict the paper's method's error per pixel from probes of the
    /// exposure (no reference) and re-render by stratified time sampling the pixels whose
    /// predicted error exceeds E (RMS over R, G, B, linear light), with as many samples as each
    /// pixel's variation needs for E (THEORY §6.7). Writes `hybrid.png`, `predicted-error.png`
    /// and a `hybrid` entry in `summary.json`.
    /// (`--tolerance` is an older name for it.)
    #[arg(long, value_name = "E", alias = "tolerance", allow_hyphen_values = true)]
    pub pixel_error: Option<f64>,
    /// Probes per pixel for `--pixel-error` (1..=256).
    #[arg(long, value_name = "K")]
    pub probes: Option<usize>,
    /// Also cascade a focal-plane shutter with cut-off D cycles per pixel into every moving
    /// object's PSF (THEORY §4.3).
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    pub focal_plane: Option<f64>,
}

/// `blurlab render`: a folder end to end, or with `--out FILE.png|.exr` only the
/// instantaneous image (and the reference, samples and layers when asked).
pub fn render(a: &RenderArgs) -> Result<ExitCode> {
    // Stage 2's settings are checked in every mode: with --out FILE they go unused, and a NaN
    // there had been accepted in silence.
    focal_plane(a)?;
    positive("max-variance", a.max_variance)?;
    positive("band-displacement", a.band_displacement)?;
    if let Some(n) = a.reference {
        if !(1..=4096).contains(&n) {
            return Err(Error::invalid("reference", n, "1..=4096 time samples"));
        }
    }
    if let (Some(seed), None, None) = (a.seed, a.reference, a.pixel_error) {
        return Err(Error::invalid(
            "seed",
            seed,
            "no value without --reference or --pixel-error (it seeds their time jitter)",
        ));
    }
    let ext = a
        .out
        .as_ref()
        .and_then(|o| o.extension())
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("png" | "exr") if a.pixel_error.is_some() || a.probes.is_some() => Err(Error::invalid(
            if a.pixel_error.is_some() {
                "pixel-error"
            } else {
                "probes"
            },
            a.pixel_error
                .map_or_else(|| a.probes.unwrap_or(0).to_string(), |t| t.to_string()),
            "no value with --out FILE: the hybrid render writes a folder",
        )),
        Some("png" | "exr") => render_image(a),
        // A name with an extension is a file the user wants, not a folder to make.
        Some(other) => Err(Error::invalid(
            "out",
            a.out.as_ref().map(|o| o.display().to_string()).unwrap_or_default(),
            format!("a folder (a name without an extension) or a .png/.exr image, not .{other}"),
        )),
        None => {
            for (field, given) in [("samples", &a.samples), ("layers", &a.layers)] {
                if let Some(p) = given {
                    return Err(Error::invalid(
                        field,
                        p.display(),
                        "no value in folder mode: it applies with --out FILE.png|.exr",
                    ));
                }
            }
            render_folder(a)
        }
    }
}

/// `--focal-plane`, checked: a cut-off in (0, 1] cycles per pixel.
fn focal_plane(a: &RenderArgs) -> Result<Option<f64>> {
    match a.focal_plane {
        Some(d) if !(d.is_finite() && d > 0.0 && d <= 1.0) => {
            Err(Error::invalid("focal-plane", d, "a cut-off in (0, 1] cycles per pixel"))
        }
        d => Ok(d),
    }
}

/// The scene limits the arguments set.
fn limits(a: &RenderArgs) -> Result<Limits> {
    if a.max_resolution == 0 {
        return Err(Error::invalid("max-resolution", 0, "a cap of at least 1 pixel a side"));
    }
    Ok(Limits {
        max_resolution: a.max_resolution,
    })
}

fn render_folder(a: &RenderArgs) -> Result<ExitCode> {
    let limits = limits(a)?;
    let name = a
        .scene
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scene")
        .to_string();
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&name));
    let scene = Scene::load_or_builtin_with(&a.scene, &limits)?;
    let focal_plane = focal_plane(a)?;
    if let (Some(k), None) = (a.probes, a.pixel_error) {
        return Err(Error::invalid(
            "probes",
            k,
            "no value without --pixel-error (it sets the hybrid's probes)",
        ));
    }
    let hybrid = a
        .pixel_error
        .map(|e| -> Result<HybridOptions> {
            let mut h = HybridOptions::at(positive("pixel-error", e)?);
            if let Some(k) = a.probes {
                if !(1..=MAX_PROBES).contains(&k) {
                    return Err(Error::invalid(
                        "probes",
                        k,
                        format!("1..={MAX_PROBES} probes per pixel"),
                    ));
                }
                h.probes = k;
            }
            h.seed = a.seed.unwrap_or(1);
            Ok(h)
        })
        .transpose()?;
    let opts = pipeline::Options {
        hybrid,
        reference: a.reference,
        seed: a.seed.unwrap_or(1),
        settings: Settings {
            max_variance: positive("max-variance", a.max_variance)?,
            band_displacement: positive("band-displacement", a.band_displacement)?,
            focal_plane,
            costs: calibration::costs()?,
            ..Default::default()
        },
    };
    if scene.objects.iter().all(|o| !o.moves()) && scene.camera.motion.is_none() {
        blurlab::outln!("nothing moves in this scene: the blurred image is the instantaneous image");
    }
    let (images, summary) = pipeline::compute(&scene, &name, &opts)?;
    blurlab_cli::run_folder::write(&dir, &images, &summary, true)?;
    print_summary(&name, &summary, a.reference);
    print_hybrid(&summary);
    blurlab::outln!("wrote {}", dir.display());
    Ok(ExitCode::SUCCESS)
}

fn print_hybrid(summary: &Summary) {
    let Some(h) = &summary.hybrid else { return };
    blurlab::outln!(
        "  hybrid at pixel error {}: {} of {} probed pixels re-rendered ({:.1} % of the frame, mean {:.1} time samples); predict {:.2} s, re-render {:.2} s, total {:.2} s{}",
        h.pixel_error,
        h.pixels_rerendered,
        h.pixels_probed,
        100.0 * h.share_rerendered,
        h.mean_samples,
        h.seconds_predict,
        h.seconds_rerender,
        h.seconds_total,
        h.rmse.map_or(String::new(), |e| format!("; RMSE {e:.5}"))
    );
}

fn print_summary(name: &str, summary: &Summary, reference: Option<u32>) {
    blurlab::outln!(
        "{name}: {}×{} on {} threads; paper's method {:.2} s (stage 1 {:.2} s, stage 2 {:.2} s)",
        summary.width,
        summary.height,
        summary.threads,
        summary.seconds_paper,
        summary.seconds_stage1,
        summary.seconds_stage2
    );
    // Columns as wide as their longest entry (an object's name, `sphere 1 in mirror`, had pushed
    // its row out of line).
    let moving: Vec<_> = summary.layers.iter().filter(|l| l.regions > 0).collect();
    let name_width = moving.iter().map(|l| l.name.chars().count()).max().unwrap_or(0);
    let how = |regions: usize| {
        if regions == 1 {
            "one PSF".to_string()
        } else {
            format!("{regions} regional PSFs")
        }
    };
    let how_width = moving.iter().map(|l| how(l.regions).len() + 1).max().unwrap_or(0);
    let size_width = moving
        .iter()
        .map(|l| format!("{}×{},", l.psf.0, l.psf.1).chars().count())
        .max()
        .unwrap_or(0);
    for l in moving {
        blurlab::outln!(
            "  {:<name_width$}  travel {:6.1} px, space variance {:6.2} px: {:<how_width$} PSF ≤ {:<size_width$} engines {}",
            l.name,
            l.travel,
            l.variance,
            format!("{},", how(l.regions)),
            format!("{}×{},", l.psf.0, l.psf.1),
            l.engines.join(", ")
        );
    }
    if let (Some(t), Some(e), Some(p), Some(e0)) = (
        summary.seconds_reference,
        summary.rmse_blurred,
        summary.psnr_blurred,
        summary.rmse_instantaneous,
    ) {
        blurlab::outln!(
            "  reference ({} time samples) {t:.2} s; RMSE blurred {e:.5} ({p:.1} dB), instantaneous {e0:.5}",
            reference.unwrap_or(0)
        );
    }
}

fn render_image(a: &RenderArgs) -> Result<ExitCode> {
    let out = a.out.clone().unwrap_or_default();
    let ext = extension("out", &out, &["png", "exr"])?;
    let encoding = if ext == "png" {
        io::Encoding::Srgb8
    } else {
        io::Encoding::LinearF32
    };
    if let Some(l) = &a.layers {
        extension("layers", l, &["exr"])?;
    }
    let limits = limits(a)?;
    let scene = Scene::load_or_builtin_with(&a.scene, &limits)?;
    let renderer = Renderer::new(&scene);
    if let Some(n) = a.reference {
        renderer.check_reference(n)?;
    }
    let encode = |bands| {
        io::picture_bytes(
            &io::Picture {
                bands,
                alpha: None,
                encoding,
            },
            &out,
        )
    };
    let start = std::time::Instant::now();
    let still = encode(renderer.render())?;
    let t_still = start.elapsed().as_secs_f64();
    let reference = match a.reference {
        Some(n) => {
            let start = std::time::Instant::now();
            let bytes = encode(renderer.render_reference(n, a.seed.unwrap_or(1))?)?;
            Some((bytes, start.elapsed().as_secs_f64()))
        }
        None => None,
    };
    // The whole first pass is kept (not only its samples), so its memory stays held against
    // the budget while the CSV and the layers are made from it: taking the samples alone had
    // let a 86 × 89 `heavy` with `--samples` peak at 1.19× its largest prediction.
    let first = if a.samples.is_some() || a.layers.is_some() {
        Some(renderer.first_pass()?)
    } else {
        None
    };
    let typed = first.as_ref().map(|f| &f.samples);
    // Every file of the run is encoded first and written as a set.
    let mut set = vec![(out.clone(), still)];
    let mut notes = vec![format!(
        "wrote {} ({t_still:.2} s, {} threads)",
        out.display(),
        rayon::current_num_threads()
    )];
    if let (Some(path), Some(typed)) = (&a.samples, &typed) {
        set.push((path.clone(), to_csv(typed)?.into_bytes()));
        notes.push(format!("wrote {} ({} samples)", path.display(), typed.len()));
    }
    if let (Some(path), Some(typed)) = (&a.layers, &typed) {
        let moving: Vec<bool> = scene.objects.iter().map(|o| o.moves()).collect();
        let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
        let layers = build_layers(typed, &moving, w, h)?;
        set.push((path.clone(), layers_exr(&layers)?));
        notes.push(format!("wrote {} ({} layers)", path.display(), layers.len()));
    }
    if let Some((bytes, t)) = reference {
        let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("render");
        let path = out.with_file_name(format!("{stem}-reference.{ext}"));
        set.push((path.clone(), bytes));
        notes.push(format!("wrote {} ({t:.2} s)", path.display()));
    }
    io::write_set(&set)?;
    for n in notes {
        blurlab::outln!("{n}");
    }
    Ok(ExitCode::SUCCESS)
}

/// `blurlab scenes`: list the built-in scenes, optionally writing them as TOML.
pub fn scenes(write: Option<&Path>) -> Result<ExitCode> {
    let width = BUILTIN.iter().map(|b| b.0.len()).max().unwrap_or(0);
    for (name, what, src) in BUILTIN {
        blurlab::outln!("{name:width$} {what}");
        if let Some(dir) = write {
            io::write_atomic(&dir.join(format!("{name}.toml")), src.as_bytes())?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `blurlab paths`: every moving object's image path and space-variance figure.
pub fn paths(scene: &Path, steps: usize) -> Result<ExitCode> {
    if !(1..=10_000).contains(&steps) {
        return Err(Error::invalid("steps", steps, "1..=10000"));
    }
    let scene = Scene::load_or_builtin(scene)?;
    let camera = Projector::new(&scene);
    for (i, o) in scene.objects.iter().enumerate() {
        if o.motion.is_none() {
            continue;
        }
        match camera.image_path(i, steps)? {
            Some((path, variance)) => {
                let pts: Vec<String> = path
                    .iter()
                    .map(|p| format!("t={:.3}: ({:.2}, {:.2})", p[0], p[1], p[2]))
                    .collect();
                blurlab::outln!(
                    "object {i} `{}`: space variance {variance:.3} px\n  {}",
                    o.name,
                    pts.join("\n  ")
                );
            }
            None => blurlab::outln!(
                "object {i} `{}`: no image path (unbounded, or behind the camera)",
                o.name
            ),
        }
    }
    Ok(ExitCode::SUCCESS)
}
