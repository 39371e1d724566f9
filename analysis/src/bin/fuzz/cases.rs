//! The generated cases: a command line and the input files it reads, from a seed. Every case is
//! reproducible alone (`fuzz --replay I` rebuilds case I from the run's seed), and the families
//! cover what a hostile user can reach: the spec grammar through `psf` and `mtf`, built-in scene
//! files with numbers, keys and types changed through `render`, pictures through `blur`, files
//! cut or with flipped bytes, argument soup over every subcommand's flags, and paths that are not
//! what they seem.

use crate::leaves::{leaf_mut, numeric_leaves};
use crate::parts::{motion, Assets, Built, Rng};
use blurlab::scene::BUILTIN;

/// One generated case: the arguments after `blurlab --max-memory …`, and the files to create
/// in its folder first.
pub struct Case {
    /// Which family made it (a row of the report).
    pub family: Family,
    /// Command-line arguments.
    pub args: Vec<String>,
    /// Input files: name and bytes.
    pub files: Vec<(String, Vec<u8>)>,
    /// A signal sent this many milliseconds after the start (SIGINT or SIGTERM), if any.
    pub interrupt: Option<(u64, i32)>,
    /// The largest file the case may write, bytes: a disk that is full past it.
    pub file_limit: Option<u64>,
    /// Its stdout is `/dev/full`.
    pub stdout_full: bool,
    /// Further command lines (after `blurlab --max-memory …`) run at the same time in the same
    /// folder; empty for a lone run.
    pub together: Vec<Vec<String>>,
}

/// The case families, in the report's order.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Family {
    /// `psf SPEC… --out p.{npy,csv,png}` with raster options.
    Psf,
    /// `mtf SPEC… --out m.{png,svg} [--csv]`.
    Mtf,
    /// `render` of a built-in scene file with values, keys or types changed.
    Scene,
    /// `blur` of a generated picture with a generated motion.
    Blur,
    /// Scene files, pictures and arrays cut short or with bytes flipped.
    Corrupt,
    /// Random flags and values over every subcommand.
    Soup,
    /// Inputs that are pipes or folders, outputs that are folders or given twice, kernels whose
    /// `.npy` header lies.
    Paths,
    /// Valid commands on a full disk (a file-size limit) or with stdout on `/dev/full`.
    FullDisk,
    /// Valid commands run two to four at once into one set of outputs.
    Concurrent,
}

impl Family {
    /// All families, in order.
    pub const ALL: [Family; 9] = [
        Family::Psf,
        Family::Mtf,
        Family::Scene,
        Family::Blur,
        Family::Corrupt,
        Family::Soup,
        Family::Paths,
        Family::FullDisk,
        Family::Concurrent,
    ];

    /// Share of the cases, in percent.
    fn weight(self) -> u32 {
        match self {
            Family::Psf => 26,
            Family::Mtf => 14,
            Family::Scene => 18,
            Family::Blur => 12,
            Family::Corrupt => 10,
            Family::Soup => 12,
            Family::Paths => 4,
            Family::FullDisk => 3,
            Family::Concurrent => 1,
        }
    }

    /// The report's name for it.
    pub fn name(self) -> &'static str {
        match self {
            Family::Psf => "psf specs",
            Family::Mtf => "mtf specs",
            Family::Scene => "mutated scenes",
            Family::Blur => "blur",
            Family::Corrupt => "corrupted files",
            Family::Soup => "argument soup",
            Family::Paths => "odd paths",
            Family::FullDisk => "full disk",
            Family::Concurrent => "concurrent runs",
        }
    }
}

/// Case `index` of the run seeded `seed`; `assets` supplies the valid files cases start from.
pub fn generate(seed: u64, index: u64, assets: &Assets) -> Case {
    let mut r = Rng::for_case(seed, index);
    let weights: Vec<u32> = Family::ALL.iter().map(|f| f.weight()).collect();
    let family = Family::ALL[r.weighted(&weights)];
    let mut case = Case {
        family,
        args: vec![],
        files: vec![],
        interrupt: None,
        file_limit: None,
        stdout_full: false,
        together: vec![],
    };
    let (args, files) = match family {
        Family::Psf => psf_case(&mut r),
        Family::Mtf => mtf_case(&mut r),
        Family::Scene => scene_case(&mut r),
        Family::Blur => blur_case(&mut r, assets),
        Family::Corrupt => corrupt_case(&mut r, assets),
        Family::Soup => crate::soup::soup_case(&mut r, assets),
        Family::Paths => crate::paths::paths_case(&mut r, assets),
        Family::FullDisk => {
            let d = crate::disk::full_disk_case(&mut r, assets);
            (case.file_limit, case.stdout_full) = (d.file_limit, d.stdout_full);
            (d.args, d.files)
        }
        Family::Concurrent => {
            let (mut lines, files) = crate::disk::together_case(&mut r, assets);
            let first = lines.remove(0);
            case.together = lines;
            (first, files)
        }
    };
    // One case in twenty of the families that do work is interrupted at a random instant.
    let interrupt = (matches!(family, Family::Psf | Family::Scene | Family::Blur) && r.chance(0.05)).then(|| {
        let signal = if r.chance(0.5) { libc::SIGINT } else { libc::SIGTERM };
        (r.below(25) as u64, signal)
    });
    (case.args, case.files, case.interrupt) = (args, files, interrupt);
    case
}

fn shutter(r: &mut Rng) -> Option<String> {
    let w = |r: &mut Rng| r.wild_text();
    Some(match r.below(8) {
        0 | 1 => return None,
        2 => format!("box:start={},length={}", w(r), w(r)),
        3 => format!("trapezoid:ramp={}", w(r)),
        4 => format!("trapezoid:open={},close={},length={}", w(r), w(r), w(r)),
        5 => format!("multi:count={},period={},open={}", r.below(300), w(r), w(r)),
        6 => format!("table:points=[[0,0],[{},{}],[1,0]]", w(r), w(r)),
        _ => format!("between-lens:open={},close={}", w(r), w(r)),
    })
}

fn optics(r: &mut Rng) -> Vec<String> {
    let mut out = vec![];
    if r.chance(0.2) {
        out.push(format!("disc:radius={}", r.wild_text()));
    }
    if r.chance(0.15) {
        out.push(format!(
            "focal-plane:cutoff={},half-width={}",
            r.wild_text(),
            r.wild_text()
        ));
    }
    out
}

/// A model as specs, occasionally with a component repeated, unknown or malformed.
fn specs(r: &mut Rng) -> Vec<String> {
    let mut out = vec![motion(r)];
    out.extend(shutter(r));
    out.extend(optics(r));
    match r.below(20) {
        0 => out.push(motion(r)),
        1 => out.push("wobble:length=3".into()),
        2 => out.push("uniform:length=3,colour=2".into()),
        3 => out.push("{kind = \"uniform\", length = 4".into()),
        _ => {}
    }
    out
}

fn raster_options(r: &mut Rng, args: &mut Vec<String>) {
    if r.chance(0.2) {
        let s = *r.pick(&["1", "2", "4", "7", "16", "0", "-3", "1e9", "x"]);
        args.extend(["--supersample".into(), s.into()]);
    }
    if r.chance(0.15) {
        args.extend(["--origin".into(), format!("{},{}", r.wild_text(), r.wild_text())]);
    }
    if r.chance(0.15) {
        args.extend([
            "--max-extent".into(),
            r.pick(&["16", "64", "100000", "0", "-1", "1e400"]).to_string(),
        ]);
    }
    if r.chance(0.15) {
        args.extend(["--reference".into(), r.wild_text()]);
    }
}

fn psf_case(r: &mut Rng) -> Built {
    let mut args = vec!["psf".to_string()];
    args.extend(specs(r));
    let out = *r.pick(&["p.npy", "p.npy", "p.csv", "p.png", "p.txt"]);
    args.extend(["--out".into(), out.into()]);
    raster_options(r, &mut args);
    if out == "p.png" && r.chance(0.5) {
        args.extend(["--zoom".into(), r.pick(&["1", "8", "0", "100000"]).to_string()]);
    }
    (args, vec![])
}

fn mtf_case(r: &mut Rng) -> Built {
    let mut args = vec!["mtf".to_string()];
    args.extend(specs(r));
    if r.chance(0.2) {
        args.extend(["--svg".into(), "--out".into(), "m.svg".into()]);
    } else {
        args.extend(["--out".into(), "m.png".into()]);
    }
    if r.chance(0.6) {
        args.extend(["--csv".into(), "m.csv".into()]);
    }
    if r.chance(0.3) {
        args.extend(["--angle".into(), r.wild_text()]);
    }
    if r.chance(0.3) {
        args.extend([
            "--points".into(),
            r.pick(&["2", "17", "1000", "1", "0", "100000000"]).to_string(),
        ]);
    }
    raster_options(r, &mut args);
    (args, vec![])
}

/// A built-in scene at a small size (unless the change hits the size), with one to three
/// numbers replaced by wild ones, or a key removed, added or given the wrong type.
fn mutated_scene(r: &mut Rng) -> String {
    let (_, _, src) = BUILTIN[r.below(BUILTIN.len())];
    let mut tree: toml::Value = toml::from_str(src).expect("built-in scenes parse");
    if let Some(camera) = tree.get_mut("camera").and_then(|c| c.as_table_mut()) {
        // Mostly tiny; one in ten large enough for the memory budget to matter.
        let (w, h) = if r.chance(0.1) {
            (48 + r.below(113), 36 + r.below(85))
        } else {
            (8 + r.below(25), 6 + r.below(19))
        };
        camera.insert("width".into(), toml::Value::Integer(w as i64));
        camera.insert("height".into(), toml::Value::Integer(h as i64));
        camera.insert("samples".into(), toml::Value::Integer(1 + r.below(2) as i64));
    }
    let mut leaves = vec![];
    numeric_leaves(&tree, &mut vec![], &mut leaves);
    for _ in 0..1 + r.below(3) {
        let path = r.pick(&leaves).clone();
        let value = r.wild();
        let Some(leaf) = leaf_mut(&mut tree, &path) else {
            continue;
        };
        *leaf = match r.below(10) {
            0 => toml::Value::String("fast".into()),
            1 => toml::Value::Array(vec![]),
            2 if leaf.is_integer() && value.abs() < 9e18 => toml::Value::Integer(value as i64),
            _ => toml::Value::Float(value),
        };
    }
    let mut text = toml::to_string(&tree).expect("a TOML tree prints");
    match r.below(12) {
        0 => text = text.replacen("[camera]", "[camera]\nzoom = 2", 1),
        1 => text = text.replacen("shape = ", "shape_ = ", 1),
        2 => text.push_str("\n[[objects]]\nname = \"extra\"\n"),
        _ => {}
    }
    text
}

fn scene_case(r: &mut Rng) -> Built {
    let mut args: Vec<String> = vec!["render".into(), "m.toml".into()];
    match r.below(4) {
        0 => args.extend(["--out".into(), "img.exr".into(), "--layers".into(), "l.exr".into()]),
        1 => args.extend(["--out".into(), "img.png".into(), "--samples".into(), "s.csv".into()]),
        _ => args.extend(["--out".into(), "run".into()]),
    }
    if r.chance(0.5) {
        args.extend(["--reference".into(), (1 + r.below(3)).to_string()]);
    }
    if r.chance(0.1) {
        args.extend(["--max-variance".into(), r.wild_text()]);
    }
    if r.chance(0.1) {
        args.extend(["--focal-plane".into(), r.wild_text()]);
    }
    (args, vec![("m.toml".into(), mutated_scene(r).into_bytes())])
}

/// A picture as OpenEXR, values drawn from `wild` (so tiny, huge and non-finite texels occur).
fn wild_exr(r: &mut Rng) -> Vec<u8> {
    let (w, h) = (1 + r.below(40), 1 + r.below(40));
    let special = r.chance(0.3);
    let mut band =
        || ndarray::Array2::from_shape_fn((h, w), |_| if special && r.chance(0.1) { r.wild() } else { r.unit() });
    let (red, green, blue) = (band(), band(), band());
    let layer: blurlab::io::NamedLayer = (String::new(), vec![("R", &red), ("G", &green), ("B", &blue)]);
    blurlab::io::multilayer_exr(&[layer]).unwrap_or_default()
}

fn blur_case(r: &mut Rng, assets: &Assets) -> Built {
    let (name, bytes) = match r.below(5) {
        0 => ("in.png", assets.png8.clone()),
        1 => ("in.png", assets.png16.clone()),
        2 => ("in.exr", assets.exr.clone()),
        3 => ("in.png", assets.large.clone()),
        _ => ("in.exr", wild_exr(r)),
    };
    let mut args: Vec<String> = vec!["blur".into(), name.into(), "--motion".into(), motion(r)];
    if let Some(s) = shutter(r) {
        args.extend(["--shutter".into(), s]);
    }
    let out = *r.pick(&["b.png", "b.exr", "b.exr", "b.jpg"]);
    args.extend(["--out".into(), out.into()]);
    if r.chance(0.3) {
        let engine = *r.pick(&[
            "auto",
            "direct",
            "sparse",
            "separable",
            "running",
            "fft",
            "fft32",
            "overlap-save",
        ]);
        args.extend(["--engine".into(), engine.into()]);
    }
    if r.chance(0.2) {
        args.extend(["--tolerance".into(), r.wild_text()]);
    }
    if r.chance(0.2) {
        let boundary = *r.pick(&["zero", "clamp", "reflect", "wrap", "mirror"]);
        args.extend(["--boundary".into(), boundary.into()]);
    }
    if r.chance(0.1) {
        args.extend(["--spectra".into(), "spectra".into()]);
    }
    if r.chance(0.1) {
        args.extend(["--layer".into(), r.pick(&["", "rgb", "none", "a.b"]).to_string()]);
    }
    raster_options(r, &mut args);
    (args, vec![(name.into(), bytes)])
}

/// `bytes` cut short, with bytes flipped, or with bytes inserted.
fn damage(r: &mut Rng, mut bytes: Vec<u8>) -> Vec<u8> {
    if bytes.is_empty() {
        return bytes;
    }
    match r.below(3) {
        0 => bytes.truncate(r.below(bytes.len())),
        1 => {
            // Headers matter most: half the flips land in the first 64 bytes.
            for _ in 0..1 + r.below(8) {
                let span = if r.chance(0.5) {
                    bytes.len().min(64)
                } else {
                    bytes.len()
                };
                let i = r.below(span);
                bytes[i] ^= 1 << r.below(8);
            }
        }
        _ => {
            let i = r.below(bytes.len());
            let junk: Vec<u8> = (0..1 + r.below(16)).map(|_| r.below(256) as u8).collect();
            bytes.splice(i..i, junk);
        }
    }
    bytes
}

fn corrupt_case(r: &mut Rng, assets: &Assets) -> Built {
    match r.below(4) {
        0 => {
            let scene = mutated_scene(r).into_bytes();
            let text = damage(r, scene);
            let verb = if r.chance(0.7) { "render" } else { "paths" };
            (vec![verb.into(), "m.toml".into()], vec![("m.toml".into(), text)])
        }
        1 | 2 => {
            let (name, bytes) = match r.below(3) {
                0 => ("in.png", &assets.png8),
                1 => ("in.png", &assets.png16),
                _ => ("in.exr", &assets.exr),
            };
            let bytes = damage(r, bytes.clone());
            let args: Vec<String> = if r.chance(0.7) {
                vec![
                    "blur".into(),
                    name.into(),
                    "--motion".into(),
                    "uniform:length=3".into(),
                    "--out".into(),
                    "b.exr".into(),
                ]
            } else {
                vec![
                    "sfr".into(),
                    name.into(),
                    "--roi".into(),
                    "24,0,24,24".into(),
                    "--csv".into(),
                    "s.csv".into(),
                ]
            };
            (args, vec![(name.into(), bytes)])
        }
        _ => {
            // A scene whose texture is a damaged picture.
            let texture = if r.chance(0.5) {
                ("t.png", &assets.png8)
            } else {
                ("t.exr", &assets.exr)
            };
            let scene = BUILTIN.iter().find(|s| s.0 == "disc").expect("the disc scene").2;
            let scene = scene
                .replacen("width = 160", "width = 24", 1)
                .replacen("height = 120", "height = 16", 1)
                .replacen("ior = 1.0 }", &format!("ior = 1.0, texture = \"{}\" }}", texture.0), 1);
            let files = vec![
                ("m.toml".into(), scene.into_bytes()),
                (texture.0.into(), damage(r, texture.1.clone())),
            ];
            (
                vec!["render".into(), "m.toml".into(), "--out".into(), "run".into()],
                files,
            )
        }
    }
}
