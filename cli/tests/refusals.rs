//! Issue 33's third round of bad input: each case had been accepted, misnamed or read as a flag.
//! Each is now exit status 2 with one line naming the user's own key and value, and no output.

mod common;

use blurlab::bands::Bands;
use common::{assert_refused as refused, run_in as run, temp_dir};

#[test]
fn values_that_start_with_a_minus_are_values_and_are_refused_by_name() {
    let dir = temp_dir("minus-values");
    assert_eq!(run(&dir, &["chart", "--out", "c.png", "--size", "64"]).0, 0);
    refused(
        &dir,
        &[
            (&["sfr", "c.png", "--roi", "-1,0,16,16"], &["`roi`", "-1,0,16,16"]),
            (
                &[
                    "blur",
                    "c.png",
                    "--motion",
                    "uniform:length=3",
                    "--out",
                    "b.png",
                    "--relative-error",
                    "-inf",
                ],
                &["`relative-error`", "-inf"],
            ),
            (
                &["--max-memory", "-1G", "psf", "uniform:length=3", "--out", "p.npy"],
                &["`max-memory`", "-1G"],
            ),
            (&["sfr", "c.png", "--pitch", "-2"], &["`pitch`", "-2"]),
            (
                &["render", "disc", "--out", "o.png", "--focal-plane", "-3"],
                &["`focal-plane`", "-3"],
            ),
        ],
    );
}

#[test]
fn scene_and_spec_refusals_name_the_key_the_user_wrote() {
    let dir = temp_dir("own-keys");
    assert_eq!(run(&dir, &["scenes", "--write", "sc"]).0, 0);
    let slit = std::fs::read_to_string(dir.join("sc/edge-slit-along.toml")).unwrap();
    let far = std::fs::read_to_string(dir.join("sc/edge-slit-far.toml")).unwrap();
    // A travel of 1e100 had been refused as "shutter ∫ s dt = -0", 1e9 as the motion's travel;
    // a slit just short of the lens as a shutter that never opens.
    std::fs::write(dir.join("slow.toml"), slit.replace("travel = 2.0", "travel = 1e100")).unwrap();
    std::fs::write(dir.join("slower.toml"), slit.replace("travel = 2.0", "travel = 1e9")).unwrap();
    std::fs::write(
        dir.join("lens.toml"),
        far.replace("distance = 0.2 }", "distance = 0.55555555 }"),
    )
    .unwrap();
    refused(
        &dir,
        &[
            (
                &["render", "slow.toml", "--out", "o"],
                &["camera.curtain.travel", "1e100"],
            ),
            (
                &["render", "slower.toml", "--out", "o"],
                &["camera.curtain.travel", "1000000000"],
            ),
            (
                &["render", "lens.toml", "--out", "o"],
                &["camera.curtain.distance", "0.55555555"],
            ),
            // One `ramp` for both: the message had named `shutter.open`.
            (
                &[
                    "psf",
                    "uniform:length=5",
                    "trapezoid:length=1,ramp=0.7",
                    "--out",
                    "t.npy",
                ],
                &["shutter.ramp", "0.7"],
            ),
            // Two ramps that together outlast the exposure: the message had named
            // `shutter.open` and given their sum as its value.
            (
                &[
                    "psf",
                    "uniform:length=5",
                    "trapezoid:open=0.6,close=0.6,length=1",
                    "--out",
                    "t.npy",
                ],
                &["`shutter.open + shutter.close` = 0.6 + 0.6"],
            ),
            // A target had been named `scene`; one given twice had run and then clashed.
            (
                &["validate", "--rendered", "--target", "nosuch"],
                &["`target`", "nosuch"],
            ),
            (
                &[
                    "validate",
                    "--rendered",
                    "--target",
                    "edge-accel",
                    "--target",
                    "edge-accel",
                ],
                &["`target`", "edge-accel", "once"],
            ),
        ],
    );
    // An edge 0.01 units from the lens: a defocus disc of ~3000 px per region. It had run for
    // minutes and grown past the memory budget (the fuzzer's case 93536 was the same in a curtain).
    let defocus = std::fs::read_to_string(dir.join("sc/edge-defocus.toml")).unwrap();
    let near = defocus.replace("translate = [0.0, 0.0, 0.0]", "translate = [0.0, 0.0, 9.99]");
    assert_ne!(near, defocus);
    std::fs::write(dir.join("at-lens.toml"), near).unwrap();
    refused(
        &dir,
        &[(&["render", "at-lens.toml", "--out", "o"], &["`kernels`", "cells"])],
    );
    // The same slit a little further from the lens still renders.
    std::fs::write(
        dir.join("near.toml"),
        far.replace("distance = 0.2 }", "distance = 0.5 }"),
    )
    .unwrap();
    assert_eq!(run(&dir, &["render", "near.toml", "--out", "near.png"]).0, 0);
}

#[test]
fn kernels_that_overflow_and_pictures_of_noise_are_refused() {
    let dir = temp_dir("overflow-noise");
    // Finite weights whose sum is not: had been "gap NaN times the bound NaN" and exit 1.
    let row = vec!["1.5e307"; 21].join(",");
    let zeros = vec!["0"; 21].join(",");
    std::fs::write(dir.join("huge.csv"), format!("{zeros}\n{row}\n{zeros}\n")).unwrap();
    std::fs::write(
        dir.join("box.csv"),
        format!("{zeros}\n{}\n{zeros}\n", vec!["1"; 21].join(",")),
    )
    .unwrap();
    // Uniform noise with no edge in it: had been measured as an edge with MTF figures.
    let noise = blurlab::numeric::uniform_noise(64, 64, 7);
    let picture = blurlab::io::Picture {
        bands: Bands::from(noise),
        alpha: None,
        encoding: blurlab::io::Encoding::Srgb16,
    };
    let path = dir.join("noise.png");
    std::fs::write(&path, blurlab::io::picture_bytes(&picture, &path).unwrap()).unwrap();
    let exr = dir.join("noise.exr");
    std::fs::write(&exr, blurlab::io::picture_bytes(&picture, &exr).unwrap()).unwrap();
    refused(
        &dir,
        &[
            (&["check", "huge.csv"], &["huge.csv", "sum"]),
            (
                &["blur", "noise.png", "--kernel", "huge.csv", "--out", "b.png"],
                &["`kernel`", "huge.csv", "sum"],
            ),
            // `--layer` names an OpenEXR layer; with a CSV it had been ignored.
            (&["check", "box.csv", "--layer", ""], &["`layer`"]),
            // An empty layer name, even on an OpenEXR file whose one layer has no name (it had
            // read that layer, and elsewhere printed the value as nothing).
            (
                &["sfr", "noise.exr", "--layer", ""],
                &["`layer` = \"\"", "leave --layer out"],
            ),
            (&["sfr", "noise.png", "--roi", "0,0,64,64"], &["`edge`", "noise"]),
        ],
    );
    assert_eq!(run(&dir, &["check", "box.csv"]).0, 0, "the same box, summable, is read");
}
