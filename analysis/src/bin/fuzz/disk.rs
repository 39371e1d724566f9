//! The "full disk" and "concurrent runs" families: valid commands whose outputs cannot all be
//! written, and valid commands racing each other into one set of outputs.
//!
//! A full disk is a file-size limit (`RLIMIT_FSIZE`, with `SIGXFSZ` ignored so that a write past
//! it fails with `EFBIG`, as `ENOSPC` does on a full disk; no mount or privilege needed), drawn
//! from 0 bytes to 4 MiB, or stdout on `/dev/full`. A run must then end in one `error:` line
//! with nothing of its set written and any older set in place, or succeed with every file whole
//! (a file as long as the limit was cut at it). Concurrent runs are two to four copies of `psf`
//! or `render` with different sizes into one output: each must succeed, leave no temporary, and
//! what is left must be one run's whole set (the `.npy` and its sidecar of one shape; a render
//! folder whose pictures have its summary's size).

use crate::parts::{Assets, Rng};
use blurlab::scene::BUILTIN;

/// A full-disk case: arguments, input files, the file-size limit, and whether stdout is
/// `/dev/full`.
pub struct FullDisk {
    pub args: Vec<String>,
    pub files: Vec<(String, Vec<u8>)>,
    pub file_limit: Option<u64>,
    pub stdout_full: bool,
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|a| a.to_string()).collect()
}

/// The built-in disc scene at `w × h` pixels.
pub fn disc_scene(w: usize, h: usize) -> Vec<u8> {
    let disc = BUILTIN.iter().find(|s| s.0 == "disc").expect("the disc scene").2;
    disc.replacen("width = 160", &format!("width = {w}"), 1)
        .replacen("height = 120", &format!("height = {h}"), 1)
        .into_bytes()
}

/// An older render's set in folder `o` (what a failed run must leave as it was).
fn older_set(assets: &Assets) -> Vec<(String, Vec<u8>)> {
    vec![
        ("o/summary.json".into(), b"{\"older\": true}\n".to_vec()),
        ("o/blurred.png".into(), assets.png8.clone()),
        ("o/instantaneous.png".into(), assets.png8.clone()),
    ]
}

/// One case of the full-disk family.
pub fn full_disk_case(r: &mut Rng, assets: &Assets) -> FullDisk {
    let scene = |r: &mut Rng| disc_scene(16 + r.below(112), 12 + r.below(84));
    let (args, files) = match r.below(8) {
        0 => {
            let out = *r.pick(&["p.npy", "p.csv", "p.png"]);
            (
                strings(&["psf", &format!("disc:radius={}", 2 + r.below(300)), "--out", out]),
                vec![],
            )
        }
        1 => (
            strings(&[
                "mtf",
                &format!("uniform:length={}", 3 + r.below(60)),
                "--out",
                "m.png",
                "--csv",
                "m.csv",
            ]),
            vec![],
        ),
        2 | 3 => {
            let mut files = vec![("s.toml".into(), scene(r))];
            if r.chance(0.5) {
                files.extend(older_set(assets));
            }
            (strings(&["render", "s.toml", "--out", "o"]), files)
        }
        4 => {
            let args = if r.chance(0.5) {
                strings(&["render", "s.toml", "--out", "o.png", "--reference", "2"])
            } else {
                strings(&["render", "s.toml", "--out", "o.exr", "--layers", "l.exr"])
            };
            (args, vec![("s.toml".into(), scene(r))])
        }
        5 => {
            let picture = if r.chance(0.3) {
                assets.large.clone()
            } else {
                assets.png16.clone()
            };
            (
                strings(&["blur", "in.png", "--motion", "uniform:length=5", "--out", "b.png"]),
                vec![("in.png".into(), picture)],
            )
        }
        6 => (
            strings(&["chart", "--out", "c.png", "--size", &(16 + r.below(600)).to_string()]),
            vec![],
        ),
        _ => (
            {
                let printing: [&[&str]; 4] = [&["--help"], &["scenes"], &["psf", "--help"], &["--version"]];
                strings(printing[r.below(printing.len())])
            },
            vec![],
        ),
    };
    // stdout on /dev/full one case in five (always for the commands that only print).
    let stdout_full = args.iter().all(|a| a != "--out") || r.chance(0.2);
    let file_limit = (!stdout_full).then(|| {
        if r.chance(0.15) {
            0
        } else {
            10f64.powf(r.unit() * 6.6) as u64
        }
    });
    FullDisk {
        args,
        files,
        file_limit,
        stdout_full,
    }
}

/// Command lines run at once, and the input files they share.
pub type Together = (Vec<Vec<String>>, Vec<(String, Vec<u8>)>);

/// One case of the concurrent family: two to four command lines run at once in one folder, and
/// their input files.
pub fn together_case(r: &mut Rng, assets: &Assets) -> Together {
    let copies = 2 + r.below(3);
    let mut files = vec![];
    let lines = if r.chance(0.5) {
        let sidecar_or_not = *r.pick(&["p.npy", "p.npy", "p.csv"]);
        (0..copies)
            .map(|k| {
                let radius = 3 + 40 * k + r.below(40);
                strings(&["psf", &format!("disc:radius={radius}"), "--out", sidecar_or_not])
            })
            .collect()
    } else {
        if r.chance(0.5) {
            files.extend(older_set(assets));
        }
        (0..copies)
            .map(|k| {
                let name = format!("s{k}.toml");
                files.push((
                    name.clone(),
                    disc_scene(16 + 24 * k + r.below(16), 12 + 8 * k + r.below(8)),
                ));
                strings(&["render", &name, "--out", "o"])
            })
            .collect()
    };
    (lines, files)
}

/// What is wrong with the set of outputs in `dir` after concurrent runs that all succeeded: a
/// `.npy` whose sidecar gives another shape, a render folder whose pictures are not its
/// summary's size, or a set with a file missing. `None` when it is one run's whole set.
pub fn mixed_set(dir: &std::path::Path) -> Option<String> {
    if dir.join("p.json").exists() || dir.join("p.npy").exists() {
        let sidecar: serde_json::Value = std::fs::read_to_string(dir.join("p.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())?;
        let claimed: Vec<u64> = sidecar["shape"]
            .as_array()
            .map(|a| a.iter().filter_map(|v| v.as_u64()).collect())
            .unwrap_or_default();
        let actual = npy_shape(&dir.join("p.npy"));
        if actual.as_deref() != Some(&claimed[..]) {
            return Some(format!("p.json says shape {claimed:?}, p.npy holds {actual:?}"));
        }
    }
    let folder = dir.join("o");
    if folder.is_dir() {
        let summary: Option<serde_json::Value> = std::fs::read_to_string(folder.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let Some(size) = summary.and_then(|s| Some((s["width"].as_u64()?, s["height"].as_u64()?))) else {
            return Some("o/summary.json is missing or is not a render's".into());
        };
        for name in ["instantaneous.png", "blurred.png"] {
            match png_size(&folder.join(name)) {
                Some(s) if s == size => {}
                other => return Some(format!("o/{name} is {other:?} where o/summary.json says {size:?}")),
            }
        }
    }
    None
}

/// The shape an `.npy` file's array has, if it reads as one of f64.
fn npy_shape(path: &std::path::Path) -> Option<Vec<u64>> {
    use ndarray_npy::ReadNpyExt;
    let a = ndarray::ArrayD::<f64>::read_npy(std::fs::File::open(path).ok()?).ok()?;
    Some(a.shape().iter().map(|&n| n as u64).collect())
}

/// A PNG's `(width, height)` from its header chunk.
fn png_size(path: &std::path::Path) -> Option<(u64, u64)> {
    let bytes = std::fs::read(path).ok()?;
    let be = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as u64)
    };
    (bytes.get(12..16) == Some(b"IHDR")).then_some(())?;
    Some((be(16)?, be(20)?))
}
