//! The command line: bad input exits with status 2, names the field and the value, and leaves
//! no output file; good input writes what it says.

use std::path::PathBuf;
use std::process::Command;

fn blurlab(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_blurlab"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("blurlab-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn bad_input_is_refused_with_the_field_named() {
    let dir = temp_dir("bad");
    let out = dir.join("psf.npy");
    let out_s = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["uniform:length=nan"], "motion.length"),
        (&["uniform:length=inf"], "motion.length"),
        (&["harmonic:amplitude=2,period=0"], "motion.period"),
        (&["uniform:length=3", "box:length=-1"], "shutter.length"),
        (&["uniform:length=3", "box:length=0"], "shutter.length"),
        (&["uniform:length=3", "table:points=[[0,0],[1,0]]"], "shutter"),
        (
            &["uniform:length=3", "table:points=[[0,0],[0.5,1],[0.4,1]]"],
            "shutter.points[2].t",
        ),
        (
            &["uniform:length=3", "table:points=[[0,0],[0.5,1.5]]"],
            "shutter.points[1].s",
        ),
        (
            &["uniform:length=3", "multi:count=0,period=0.1,open=0.05"],
            "shutter.count",
        ),
        (&["uniform:length=9000"], "max-extent"),
        (&["uniform:lenght=3"], "lenght"),
        (&["disc:radius=-1"], "disc.radius"),
        (&["focal-plane:cutoff=2"], "focal-plane.cutoff"),
        (&["keyframes:points=[[0,0,0],[0,1,1]]"], "motion.points[1].t"),
        (&["wobble:x=1"], "wobble"),
        (&["uniform:length=3", "uniform:length=4"], "second motion path"),
    ];
    for (specs, field) in cases {
        let mut args = vec!["psf"];
        args.extend_from_slice(specs);
        args.extend_from_slice(&["--out", out_s]);
        let (code, _, err) = blurlab(&args);
        assert_eq!(code, 2, "{specs:?}: {err}");
        assert!(err.contains(field), "{specs:?}: stderr does not name `{field}`: {err}");
        assert!(!err.contains("panicked"), "{specs:?}: {err}");
        assert!(!out.exists(), "{specs:?} left an output file");
    }
    // Bad options.
    for args in [
        &["psf", "uniform:length=3", "--origin", "1.5,0.5", "--out", out_s][..],
        &["psf", "uniform:length=3", "--supersample", "0", "--out", out_s],
        &[
            "psf",
            "uniform:length=3",
            "--out",
            dir.join("psf.txt").to_str().unwrap(),
        ],
    ] {
        let (code, _, err) = blurlab(args);
        assert_eq!(code, 2, "{args:?}: {err}");
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no file of any kind was left"
    );
}

#[test]
fn psf_writes_npy_with_sidecar_png_and_csv() {
    let dir = temp_dir("good");
    let npy = dir.join("p.npy");
    let (code, _, err) = blurlab(&["psf", "uniform:length=20,angle=30", "--out", npy.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&npy).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header = String::from_utf8_lossy(&bytes[..128]);
    assert!(
        header.contains("'descr': '<f8'") && header.contains("'shape': (11, 18)"),
        "{header}"
    );
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("p.json")).unwrap()).unwrap();
    assert!((json["sum"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(json["model"]["motion"]["kind"], "uniform");
    for ext in ["png", "csv"] {
        let f = dir.join(format!("p.{ext}"));
        let (code, _, err) = blurlab(&["psf", "accel:length=12", "--out", f.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(std::fs::metadata(&f).unwrap().len() > 0);
    }
    let csv = std::fs::read_to_string(dir.join("p.csv")).unwrap();
    let total: f64 = csv.trim().split(',').map(|x| x.trim().parse::<f64>().unwrap()).sum();
    assert!((total - 1.0).abs() < 1e-12);
}

#[test]
fn mtf_writes_png_svg_and_csv() {
    let dir = temp_dir("mtf");
    let png = dir.join("m.png");
    let csv = dir.join("m.csv");
    let (code, _, err) = blurlab(&[
        "mtf",
        "harmonic:amplitude=8,period=0.25",
        "--out",
        png.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--points",
        "64",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("u,v,analytic,grid,numeric,bound"));
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!((v[4] - v[3]).abs() <= v[5], "numeric vs grid outside the bound: {line}");
    }
    let svg = dir.join("m.svg");
    let (code, _, err) = blurlab(&["mtf", "disc:radius=3", "--out", svg.to_str().unwrap(), "--svg"]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

#[test]
fn specs_lists_every_kind() {
    let (code, out, _) = blurlab(&["specs"]);
    assert_eq!(code, 0);
    for k in blurlab::spec::PATH_KINDS.iter().chain(blurlab::spec::SHUTTER_KINDS) {
        assert!(out.contains(k), "`blurlab specs` does not mention {k}");
    }
}
