//! The argument-soup family: every subcommand with flags drawn from its own and values that
//! break parsers and validators, kept to what starts within a case's time limit.

use crate::parts::{motion, Assets, Built, Rng};

/// Values that break parsers and validators.
const AWKWARD: &[&str] = &[
    "-1",
    "0",
    "1",
    "2",
    "3",
    "0.5",
    "1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "4294967296",
    "99999999999999999999",
    "",
    "x",
    "1,2",
    "0.5,0.5",
    "-0.5,2",
    "uniform:length=3",
    "fig7",
    "in.png",
    "o.exr",
    "o.png",
    "o.csv",
    "d/",
    "/dev/null",
    ",",
    "8GiB",
    "1KiB",
    "ünïcode",
];

pub fn soup_case(r: &mut Rng, assets: &Assets) -> Built {
    const VERBS: &[(&str, &[&str])] = &[
        (
            "psf",
            &[
                "--out",
                "--origin",
                "--supersample",
                "--max-extent",
                "--reference",
                "--zoom",
            ],
        ),
        (
            "mtf",
            &[
                "--out",
                "--svg",
                "--csv",
                "--angle",
                "--points",
                "--supersample",
                "--origin",
            ],
        ),
        (
            "render",
            &[
                "--out",
                "--reference",
                "--seed",
                "--samples",
                "--layers",
                "--max-resolution",
                "--max-variance",
                "--focal-plane",
            ],
        ),
        (
            "blur",
            &[
                "--motion",
                "--shutter",
                "--out",
                "--engine",
                "--tolerance",
                "--boundary",
                "--layer",
                "--spectra",
                "--explain",
                "--origin",
            ],
        ),
        (
            "sfr",
            &["--roi", "--channel", "--layer", "--fit", "--csv", "--out", "--model"],
        ),
        ("check", &["--model", "--origin", "--roi", "--layer", "--map"]),
        ("validate", &["--rendered", "--target", "--time-samples", "--out"]),
        ("paths", &["--steps"]),
        ("chart", &["--out", "--size", "--bits"]),
        ("scenes", &["--write"]),
        ("specs", &[]),
    ];
    let (verb, flags) = *r.pick(VERBS);
    let mut args = vec![verb.to_string()];
    let positional = match verb {
        "psf" | "mtf" => Some(motion(r)),
        "render" | "paths" => Some(r.pick(&["disc", "fig7", "crossing", "nope", "in.png", ""]).to_string()),
        "blur" | "sfr" | "check" => Some(r.pick(&["in.png", "in.exr", "missing.png", "."]).to_string()),
        _ => None,
    };
    args.extend(positional);
    for _ in 0..if flags.is_empty() { 0 } else { r.below(5) } {
        args.push(r.pick(flags).to_string());
        if r.chance(0.85) {
            args.push(r.pick(AWKWARD).to_string());
        }
    }
    if r.chance(0.1) {
        args.insert(0, r.pick(&["--max-memory", "--max-memory"]).to_string());
        args.insert(1, r.pick(AWKWARD).to_string());
    }
    // Keep what a valid soup can start within a test's time: reference renders of built-in
    // scenes at full size take minutes by design, which is not what this family looks for
    // (nor the plain `validate`'s whole table, nor every rendered target at once).
    if verb == "validate" {
        let target = *r.pick(&["edge-uniform", "edge-defocus", "disc", "nope", "in.png"]);
        args.extend(["--rendered", "--target", target].map(String::from));
    }
    for (i, a) in args.clone().iter().enumerate() {
        if a == "--time-samples"
            && args
                .get(i + 1)
                .is_some_and(|v| v.parse::<f64>().is_ok_and(|n| n > 2.0 && n < 1e12))
        {
            args[i + 1] = "2".into();
        }
    }
    if verb == "render" {
        for (i, a) in args.clone().iter().enumerate() {
            if a == "--reference"
                && args
                    .get(i + 1)
                    .is_some_and(|v| v.parse::<f64>().is_ok_and(|n| n > 3.0 && n < 1e6))
            {
                args[i + 1] = "2".into();
            }
        }
    }
    let files = vec![
        ("in.png".into(), assets.png8.clone()),
        ("in.exr".into(), assets.exr.clone()),
    ];
    (args, files)
}
