//! `sfr` on a chart without `--roi`: the edge finder finds every slanted edge of a chart of
//! tilted squares by itself (dark on light or light on dark, clean or noisy), each edge's MTF50
//! matches its closed form, and pictures with no usable edge get no edges (and, from the
//! command, exit status 2 naming the picture).

mod common;

use blurlab::chart::{four_squares, squares_chart, Square};
use blurlab::sfr::{find_edges, measure, Sfr, SfrOptions};
use common::Rng;
use ndarray::Array2;

/// The square an edge found at `centre` belongs to.
fn square_of(squares: &[Square], centre: (f64, f64)) -> Square {
    *squares
        .iter()
        .min_by(|a, b| {
            let d = |s: &Square| (s.centre.0 - centre.0).hypot(s.centre.1 - centre.1);
            d(a).total_cmp(&d(b))
        })
        .unwrap()
}

/// Every edge found in `picture`, measured, with its square's closed-form MTF50.
fn measured(picture: &Array2<f64>, squares: &[Square]) -> Vec<(Sfr, f64)> {
    find_edges(picture)
        .unwrap()
        .iter()
        .map(|e| {
            let sq = square_of(squares, e.centre);
            (
                measure(picture, e.roi, SfrOptions::default()).unwrap(),
                sq.blur.crossing(0.5, sq.angle_deg).unwrap(),
            )
        })
        .collect()
}

/// The issue's bar: every edge of the clean chart, at two sizes, within 0.5 % of its closed form
/// (measured: within 0.37 %, the acceleration's).
#[test]
fn every_edge_of_a_clean_chart_is_found_within_half_a_percent() {
    for size in [512, 640] {
        let squares = four_squares(size);
        let picture = squares_chart(size, size, &squares, 0.1, 0.6).unwrap();
        let edges = measured(&picture, &squares);
        assert_eq!(edges.len(), 16, "size {size}");
        for (sfr, truth) in &edges {
            let got = sfr.mtf50().unwrap();
            assert!(
                (got / truth - 1.0).abs() < 5e-3,
                "size {size}: MTF50 {got} against {truth}"
            );
        }
    }
}

/// Light squares on a dark ground, and the chart under noise (σ 0.004 on a contrast of 0.5):
/// all 16 found; under noise each MTF50 is within four of its own standard deviations (the
/// SFR's noise sd at MTF50 over the curve's slope there) and 0.5 % of the closed form.
#[test]
fn light_squares_and_noisy_charts_are_found_too() {
    let squares = four_squares(640);
    let dark = squares_chart(640, 640, &squares, 0.1, 0.6).unwrap();
    let light = dark.mapv(|v| 0.7 - v);
    assert_eq!(find_edges(&light).unwrap().len(), 16);
    let mut rng = Rng(17);
    let noisy = dark.mapv(|v| v + 0.004 * rng.normal());
    let edges = measured(&noisy, &squares);
    assert_eq!(edges.len(), 16);
    for (sfr, truth) in &edges {
        let got = sfr.mtf50().unwrap();
        let i = sfr.points.iter().position(|p| p.frequency >= got).unwrap();
        let (a, b) = (sfr.points[i - 1], sfr.points[i]);
        let slope = ((b.sfr - a.sfr) / (b.frequency - a.frequency)).abs();
        let tolerance = 4.0 * b.noise_sd / slope + 5e-3 * truth;
        assert!(
            (got - truth).abs() <= tolerance,
            "MTF50 {got} against {truth} (± {tolerance})"
        );
    }
}

/// No usable edge: a constant picture, squares along the axes (no slant) and at 45° (the
/// estimator's limit), and a picture too small to hold a region.
#[test]
fn pictures_without_a_slanted_edge_have_none() {
    let constant = Array2::from_elem((200, 200), 0.4);
    assert!(find_edges(&constant).unwrap().is_empty());
    for tilt in [0.1, 45.0] {
        let sq = Square {
            centre: (100.3, 100.2),
            side: 90.0,
            angle_deg: tilt,
            blur: blurlab::chart::EdgeBlur::NONE,
        };
        let picture = squares_chart(200, 200, &[sq], 0.1, 0.6).unwrap();
        assert!(find_edges(&picture).unwrap().is_empty(), "tilt {tilt}");
    }
    assert!(find_edges(&Array2::from_elem((1, 300), 0.5)).unwrap().is_empty());
}

/// The command: `chart --squares` then `sfr` without `--roi` lists the 16 edges with their
/// MTF50s, writes the field map, the curves and the ESF/LSF; a picture with no edge is refused
/// naming the picture (not a `--roi` nobody gave), status 2, nothing written.
#[test]
fn the_command_measures_a_chart_and_refuses_a_blank_picture() {
    let dir = common::temp_dir("sfr-chart");
    let (code, err) = common::run_in(&dir, &["chart", "--squares", "--bits", "16", "--out", "sq.png"]);
    assert_eq!(code, 0, "{err}");
    let o = common::blurlab_command()
        .args([
            "sfr",
            "sq.png",
            "--out",
            "field.png",
            "--csv",
            "c.csv",
            "--esf",
            "e.csv",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("16 slanted edges found in the 512×512 picture"), "{out}");
    for f in ["field.png", "c.csv", "e.csv"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("c.csv")).unwrap();
    assert!(
        csv.starts_with("edge,frequency,sfr,noise_sd\n") && csv.contains("\n16,"),
        "{}",
        &csv[..80]
    );
    let blank = image::GrayImage::from_pixel(64, 64, image::Luma([128]));
    blank.save(dir.join("blank.png")).unwrap();
    let (code, err) = common::run_in(&dir, &["sfr", "blank.png", "--csv", "b.csv"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("invalid `input` = blank.png") && err.contains("none was found"),
        "{err}"
    );
    assert!(!dir.join("b.csv").exists());
}

/// A point-sampled edge whose bright side sits at the top code is found (a hard staircase is
/// still one run) and measured, with a warning that it is clipped; a 1-row picture has no edge
/// (status 2, naming it).
#[test]
fn a_clipped_edge_is_measured_with_a_warning() {
    let dir = common::temp_dir("sfr-clipped");
    let t = 5f64.to_radians().tan();
    let clipped = image::GrayImage::from_fn(100, 128, |x, y| {
        image::Luma([if (x as f64) < 50.0 + (y as f64 - 64.0) * t {
            60
        } else {
            255
        }])
    });
    clipped.save(dir.join("clipped.png")).unwrap();
    let o = common::blurlab_command()
        .args(["sfr", "clipped.png"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}");
    assert!(
        out.contains("warning: clipped: 50 % of the region's pixels are at the top code"),
        "{out}"
    );
    image::GrayImage::from_fn(64, 1, |x, _| image::Luma([if x < 32 { 0 } else { 255 }]))
        .save(dir.join("row.png"))
        .unwrap();
    let (code, err) = common::run_in(&dir, &["sfr", "row.png"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("invalid `input` = row.png"), "{err}");
}

/// `--channel all`: a picture whose red edge is sharp (pixel aperture only) and whose green and
/// blue are blurred by a 3 px box gives one row per channel, the red MTF50 that of the pixel
/// aperture and the blue that of the box, each within 0.5 % of its closed form; the CSV has a
/// `channel` column.
#[test]
fn every_channel_is_measured_in_one_run() {
    use blurlab::chart::{EdgeBlur, SlantedEdge};
    let dir = common::temp_dir("sfr-channels");
    let (w, h) = (100usize, 128usize);
    let edge = |blur| SlantedEdge::centred(w, h, 5.0, blur).picture(w, h).unwrap();
    let (sharp, soft) = (edge(EdgeBlur::NONE), edge(EdgeBlur::BSpline { order: 1, width: 3.0 }));
    let code = |v: f64| (blurlab::io::linear_to_srgb(0.2 + 0.6 * v) * 65535.0).round() as u16;
    let img = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_fn(w as u32, h as u32, |x, y| {
        let (i, j) = (x as usize, y as usize);
        image::Rgb([code(sharp[[j, i]]), code(soft[[j, i]]), code(soft[[j, i]])])
    });
    img.save(dir.join("rgb.png")).unwrap();
    let o = common::blurlab_command()
        .args(["sfr", "rgb.png", "--channel", "all", "--csv", "c.csv"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    let mtf50 = |channel: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.split_whitespace().nth(1) == Some(channel))
            .unwrap_or_else(|| panic!("no row for {channel}: {out}"));
        // edge, channel, "(x," "y)", slant, region, MTF50 …
        line.split_whitespace().nth(6).unwrap().parse().unwrap()
    };
    let truth = |blur: EdgeBlur| blur.crossing(0.5, 5.0).unwrap();
    let (r, b) = (mtf50("r"), mtf50("b"));
    assert!((r / truth(EdgeBlur::NONE) - 1.0).abs() < 5e-3, "{out}");
    assert!(
        (b / truth(EdgeBlur::BSpline { order: 1, width: 3.0 }) - 1.0).abs() < 5e-3,
        "{out}"
    );
    assert!(out.lines().any(|l| l.split_whitespace().nth(1) == Some("y")), "{out}");
    let csv = std::fs::read_to_string(dir.join("c.csv")).unwrap();
    assert!(csv.starts_with("channel,frequency,sfr,noise_sd\nr,"), "{}", &csv[..60]);
}

/// Bars, not squares: a bar 40 px wide across the whole picture, tilted 6°, upright and lying
/// down, light on dark and dark on light. Each pixel is exact (the bar is the difference of two
/// nested half-planes, so its pixel mean is the difference of theirs). The finder finds the
/// bar's two long edges and nothing else, each measured within 0.5 % of the closed-form MTF50;
/// the bar's ends are outside the picture, so there is no third edge to find.
#[test]
fn bars_in_either_orientation_and_polarity_are_found() {
    let blur = blurlab::chart::EdgeBlur::Gaussian { sigma: 1.0 };
    let (w, h, width) = (320usize, 240usize, 40usize);
    // The edge through the centre and the same edge `width` columns further right.
    let edge = common::edge_picture(w + width, h, 6.0, blur);
    let inside = ndarray::Array2::from_shape_fn((h, w), |(y, x)| edge[[y, x + width]] - edge[[y, x]]);
    let truth = blur.crossing(0.5, 6.0).unwrap();
    for lying in [false, true] {
        for light in [true, false] {
            let bar = if lying { inside.t().to_owned() } else { inside.clone() };
            let picture = bar.mapv(|v| if light { 0.1 + 0.5 * v } else { 0.6 - 0.5 * v });
            let edges = find_edges(&picture).unwrap();
            let what = format!("lying {lying}, light {light}");
            assert_eq!(edges.len(), 2, "{what}: {edges:?}");
            for e in &edges {
                let got = measure(&picture, e.roi, SfrOptions::default())
                    .unwrap()
                    .mtf50()
                    .unwrap();
                assert!(
                    (got / truth - 1.0).abs() < 5e-3,
                    "{what}: MTF50 {got} against {truth} at {:?}",
                    e.centre
                );
            }
        }
    }
}
