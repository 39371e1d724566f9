//! The "paths" family: inputs and outputs that are not what they seem. An input that is a named
//! pipe (opening it would block for ever) or a folder; an output that is an existing folder, in
//! a folder that does not exist, or given twice; a kernel `.npy` whose header lies (a shape of
//! 10¹⁰ values over a few bytes, 3 dimensions, an integer or complex dtype, Fortran order, a
//! header length past the file's end). Each must be refused before any work, with one `error:`
//! line, and leave nothing behind.

use crate::parts::{Assets, Built, Rng, FIFO, FOLDER};
use blurlab::scene::BUILTIN;

/// A tiny valid scene (the built-in disc at 24 × 16 px).
fn scene() -> Vec<u8> {
    let disc = BUILTIN.iter().find(|s| s.0 == "disc").expect("the disc scene").2;
    disc.replacen("width = 160", "width = 24", 1)
        .replacen("height = 120", "height = 16", 1)
        .into_bytes()
}

/// `.npy` bytes: `header` (padded as the format asks), then `data_bytes` bytes of float64 1.0s.
fn npy(header: &str, data_bytes: usize) -> Vec<u8> {
    let mut h = header.to_string();
    // Pad so magic (6) + version (2) + length (2) + header is a multiple of 64, ending in '\n'.
    while !(10 + h.len() + 1).is_multiple_of(64) {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend((0..data_bytes).map(|i| {
        if i % 8 == 6 {
            0xf0
        } else if i % 8 == 7 {
            0x3f
        } else {
            0
        }
    }));
    out
}

/// A kernel whose header lies about what follows.
fn lying_kernel(r: &mut Rng) -> Vec<u8> {
    let d = |descr: &str, fortran: &str, shape: &str| {
        format!("{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {shape}, }}")
    };
    match r.below(7) {
        0 => npy(&d("<f8", "False", "(100000, 100000)"), 200),
        1 => npy(&d("<f8", "False", "(5, 5, 5)"), 1000),
        2 => npy(&d("<i8", "False", "(5, 5)"), 200),
        3 => npy(&d("<c16", "False", "(5, 5)"), 400),
        4 => npy(&d("<f8", "True", "(5, 5)"), 200),
        5 => {
            // The header-length field claims more than the file holds.
            let mut bytes = npy(&d("<f8", "False", "(5, 5)"), 200);
            bytes[8..10].copy_from_slice(&60000u16.to_le_bytes());
            bytes
        }
        _ => npy(&d("<f8", "False", "(0, 5)"), 0),
    }
}

/// One case of the family.
pub fn paths_case(r: &mut Rng, assets: &Assets) -> Built {
    let s = |v: &[&str]| v.iter().map(|a| a.to_string()).collect::<Vec<String>>();
    let odd_input = if r.chance(0.5) { FIFO.to_vec() } else { FOLDER.to_vec() };
    let png = assets.png8.clone();
    match r.below(6) {
        // An input that is a pipe or a folder.
        0 => match r.below(5) {
            0 => (
                s(&["blur", "in.png", "--motion", "uniform:length=3", "--out", "b.png"]),
                vec![("in.png".into(), odd_input)],
            ),
            1 => (s(&["sfr", "in.png"]), vec![("in.png".into(), odd_input)]),
            2 => (
                s(&["check", "k.npy", "--model", "uniform:length=5"]),
                vec![("k.npy".into(), odd_input)],
            ),
            3 => (
                s(&["render", "s.toml", "--out", "o.png"]),
                vec![("s.toml".into(), odd_input)],
            ),
            _ => (
                s(&["blur", "in.png", "--kernel", "k.npy", "--out", "b.png"]),
                vec![("in.png".into(), png), ("k.npy".into(), odd_input)],
            ),
        },
        // An output that is an existing folder, or inside a folder that does not exist.
        1 | 2 => {
            let (out, files): (&str, Vec<(String, Vec<u8>)>) = if r.chance(0.5) {
                ("x.out", vec![("x.out".into(), FOLDER.to_vec())])
            } else {
                ("missing/x.out", vec![])
            };
            let mut files = files;
            let args = match r.below(4) {
                0 => s(&["psf", "uniform:length=5", "--out", &format!("{out}.npy")]),
                1 => s(&["mtf", "uniform:length=5", "--out", &format!("{out}.png")]),
                2 => {
                    files.push(("in.png".into(), png));
                    s(&[
                        "blur",
                        "in.png",
                        "--motion",
                        "uniform:length=3",
                        "--out",
                        &format!("{out}.png"),
                    ])
                }
                _ => {
                    files.push(("s.toml".into(), scene()));
                    s(&["render", "s.toml", "--out", &format!("{out}.png"), "--reference", "4"])
                }
            };
            // The folder was named x.out; the outputs above add an extension, so make the
            // folder the very path given.
            let files = files
                .into_iter()
                .map(|(name, bytes)| {
                    if name == "x.out" {
                        let given = args.iter().find(|a| a.starts_with("x.out")).cloned().unwrap_or(name);
                        (given, bytes)
                    } else {
                        (name, bytes)
                    }
                })
                .collect();
            (args, files)
        }
        // One path given for two outputs.
        3 => match r.below(3) {
            0 => (
                s(&["mtf", "uniform:length=5", "--out", "m.png", "--csv", "m.png"]),
                vec![],
            ),
            1 => (
                s(&[
                    "sfr",
                    "in.png",
                    "--roi",
                    "24,0,24,24",
                    "--csv",
                    "s.csv",
                    "--esf",
                    "s.csv",
                ]),
                vec![("in.png".into(), png)],
            ),
            _ => (
                s(&["render", "s.toml", "--out", "o.exr", "--layers", "o.exr"]),
                vec![("s.toml".into(), scene())],
            ),
        },
        // A kernel whose header lies.
        _ => {
            let kernel = lying_kernel(r);
            if r.chance(0.5) {
                (s(&["check", "k.npy"]), vec![("k.npy".into(), kernel)])
            } else {
                (
                    s(&["blur", "in.png", "--kernel", "k.npy", "--out", "b.png"]),
                    vec![("in.png".into(), png), ("k.npy".into(), kernel)],
                )
            }
        }
    }
}
