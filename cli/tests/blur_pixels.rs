//! `blurlab blur` end to end: the pixels it writes are the input convolved with the PSF, within
//! the error its options allow, and from an OpenEXR file it reads the layer it is told to.

mod common;

use blurlab::psf::{self, Model, Options};
use ndarray::Array2;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("blurlab-blur-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn blurlab(args: &[&str]) -> (i32, String, String) {
    let out = common::blurlab_command().args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// The motion PSF of `spec` on the pixel grid, with the cell of displacement zero.
fn psf_of(spec: &str) -> (Array2<f64>, (usize, usize)) {
    let model = Model::from_motion(spec, None).unwrap();
    let p = psf::build(&model, &Options::default()).unwrap();
    let o = p.origin();
    (p.weights().clone(), (o[0].floor() as usize, o[1].floor() as usize))
}

/// `image` blurred by the kernel `(w, anchor)` with the picture mirrored past its edges (the
/// command's default `reflect`, half-sample symmetric: `… b a | a b c …`), written out as sums
/// over the kernel (a point at p lands at p + displacement), sharing no code with the engines.
fn convolve(image: &Array2<f64>, w: &Array2<f64>, anchor: (usize, usize)) -> Array2<f64> {
    let (h, wd) = image.dim();
    let mut out = Array2::zeros((h, wd));
    for ((i, j), &k) in w.indexed_iter() {
        let (dy, dx) = (i as isize - anchor.1 as isize, j as isize - anchor.0 as isize);
        for y in 0..h as isize {
            for x in 0..wd as isize {
                let mirror = |i: isize, n: isize| {
                    if i < 0 {
                        -i - 1
                    } else if i >= n {
                        2 * n - i - 1
                    } else {
                        i
                    }
                };
                let (sy, sx) = (mirror(y - dy, h as isize), mirror(x - dx, wd as isize));
                out[[y as usize, x as usize]] += k * image[[sy as usize, sx as usize]];
            }
        }
    }
    out
}

fn srgb_decode(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn srgb_encode(l: f64) -> f64 {
    let l = l.clamp(0.0, 1.0);
    if l <= 0.0031308 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

#[test]
fn blurred_png_pixels_are_the_input_convolved_with_the_psf() {
    let dir = temp_dir("png");
    let chart = dir.join("chart16.png");
    let out = dir.join("out.png");
    let spec = "uniform:length=9,angle=30";
    let tolerance = 5e-6;
    assert_eq!(
        blurlab(&[
            "chart",
            "--out",
            chart.to_str().unwrap(),
            "--size",
            "64",
            "--bits",
            "16"
        ])
        .0,
        0
    );
    let (code, _, err) = blurlab(&[
        "blur",
        chart.to_str().unwrap(),
        "--motion",
        spec,
        "--relative-error",
        &tolerance.to_string(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let input = image::open(&chart).unwrap().to_rgb16();
    let output = image::open(&out).unwrap().to_rgb16();
    let (w, anchor) = psf_of(spec);
    // The derived limit, in 16-bit codes: the engine's error is at most `tolerance` × the
    // image's linear peak (≤ 1); sRGB encoding multiplies a linear error by at most 12.92 (its
    // steepest slope, on the linear segment); the two roundings to a code differ by at most 1.
    let limit = 1.0 + tolerance * 12.92 * 65535.0;
    let mut worst = 0.0f64;
    for c in 0..3 {
        let linear = Array2::from_shape_fn((64, 64), |(y, x)| {
            srgb_decode(input.get_pixel(x as u32, y as u32)[c] as f64 / 65535.0)
        });
        let expected = convolve(&linear, &w, anchor);
        for ((y, x), &l) in expected.indexed_iter() {
            let code = (srgb_encode(l) * 65535.0).round();
            let got = output.get_pixel(x as u32, y as u32)[c] as f64;
            worst = worst.max((got - code).abs());
        }
    }
    assert!(
        worst <= limit,
        "worst pixel {worst} codes from the sum, limit {limit:.2}"
    );
}

/// A two-part OpenEXR file: part `flat` with R, G, B all 0.25, and part `spot` holding a single
/// bright pixel (1.0 at `(x, y) = (20, 12)`) in R, G, B, and in channels `spot2.Y` a second
/// spot at `(8, 5)` (a channel-prefix layer inside the part).
fn write_parts(path: &Path) {
    use exr::prelude::*;
    let (w, h) = (40usize, 24usize);
    let plane = |f: &dyn Fn(usize, usize) -> f32| FlatSamples::F32((0..w * h).map(|i| f(i % w, i / w)).collect());
    let flat = || plane(&|_, _| 0.25);
    let spot = |sx: usize, sy: usize| plane(&move |x, y| if (x, y) == (sx, sy) { 1.0 } else { 0.0 });
    let part = |name: &str, channels: Vec<(&str, FlatSamples)>| {
        let list = channels.into_iter().map(|(n, d)| AnyChannel::new(n, d)).collect();
        Layer::new(
            (w, h),
            LayerAttributes::named(name),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(list),
        )
    };
    let layers = vec![
        part("flat", vec![("R", flat()), ("G", flat()), ("B", flat())]),
        part(
            "spot",
            vec![
                ("R", spot(20, 12)),
                ("G", spot(20, 12)),
                ("B", spot(20, 12)),
                ("spot2.Y", spot(8, 5)),
            ],
        ),
    ];
    let image = Image::from_layers(ImageAttributes::new(IntegerBounds::from_dimensions((w, h))), layers);
    image.write().to_file(path).unwrap();
}

#[test]
fn blur_reads_the_exr_layer_it_is_told_to_and_names_it() {
    let dir = temp_dir("layer");
    let input = dir.join("parts.exr");
    write_parts(&input);
    let spec = "uniform:length=6";
    let (w, anchor) = psf_of(spec);
    let run = |layer: Option<&str>, out: &Path| {
        let mut args = vec![
            "blur",
            input.to_str().unwrap(),
            "--motion",
            spec,
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(l) = layer {
            args.extend(["--layer", l]);
        }
        blurlab(&args)
    };
    // No --layer: the first part, named.
    let first = dir.join("first.exr");
    let (code, stdout, err) = run(None, &first);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("layer `flat`"), "{stdout}");
    // The spot part: a lone pixel blurred is the PSF itself, placed at the spot. The engine's
    // error is below its tolerance (5e-6 of the peak, 1 here) and f32 storage adds 2⁻²⁴ of each
    // value (≤ 1): the limit is their sum.
    let limit = 5e-6 + 2f64.powi(-24);
    for (layer, spot, bands) in [("spot", (20, 12), 3), ("spot.spot2", (8, 5), 1)] {
        let out = dir.join(format!("{layer}.exr"));
        let (code, stdout, err) = run(Some(layer), &out);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains(&format!("layer `{layer}`")), "{stdout}");
        let img = image::open(&out).unwrap().to_rgb32f();
        let mut delta = Array2::zeros((24, 40));
        delta[[spot.1, spot.0]] = 1.0;
        let expected = convolve(&delta, &w, anchor);
        for ((y, x), &e) in expected.indexed_iter() {
            for c in 0..bands {
                let got = img.get_pixel(x as u32, y as u32)[c] as f64;
                assert!(
                    (got - e).abs() <= limit,
                    "{layer} ({x}, {y}) band {c}: {got} against {e}"
                );
            }
        }
    }
    // A layer the file lacks: exit 2, the value and the file's layers named, nothing written.
    let missing = dir.join("missing.exr");
    let (code, _, err) = run(Some("nope"), &missing);
    assert_eq!(code, 2);
    assert!(
        err.contains("layer") && err.contains("nope") && err.contains("`spot`"),
        "{err}"
    );
    assert!(!missing.exists());
}

#[test]
fn the_code_value_tables_decode_every_sample_as_the_per_sample_path_does() {
    // Every 16-bit code value (a 256×256 grey picture holding each once), and 8-bit RGBA with
    // alpha: the table path's linear values equal, bit for bit, sRGB-decoding the `image`
    // crate's own f32 conversion sample by sample (the path float pictures take).
    use blurlab::io::{linear_picture, srgb_to_linear};
    let grey = image::DynamicImage::ImageLuma16(image::ImageBuffer::from_fn(256, 256, |x, y| {
        image::Luma([(y * 256 + x) as u16])
    }));
    let rgba = image::DynamicImage::ImageRgba8(image::ImageBuffer::from_fn(256, 4, |x, y| {
        image::Rgba([x as u8, (255 - x) as u8, (x * 7 + y) as u8, (x ^ 0x5a) as u8])
    }));
    for img in [grey, rgba] {
        let fast = linear_picture(&img);
        let f32s = img.to_rgba32f();
        for (c, band) in fast.bands.iter().enumerate() {
            for ((y, x), v) in band.indexed_iter() {
                let want = srgb_to_linear(f32s.get_pixel(x as u32, y as u32)[c] as f64);
                assert_eq!(v.to_bits(), want.to_bits(), "band {c} at ({x}, {y})");
            }
        }
        if let Some(alpha) = &fast.alpha {
            for ((y, x), v) in alpha.indexed_iter() {
                assert_eq!(*v, f32s.get_pixel(x as u32, y as u32)[3] as f64);
            }
        }
    }
}
