//! The messages a new user meets first, each checked: a mistake's error names its cause and the
//! fix, and output says what it wrote and lines up.

mod common;

fn run(dir: &std::path::Path, args: &[&str]) -> (i32, String, String) {
    let o = common::blurlab_command().args(args).current_dir(dir).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

#[test]
fn each_mistake_is_named_with_its_fix() {
    let dir = common::temp_dir("messages");
    // (arguments, words the error must hold)
    let cases: [(&[&str], &[&str]); 6] = [
        (&["render", "fig9"], &["fig9", "fig7", "whitted", "blurlab scenes"]),
        (
            &["psf", "uniform:length=12,angle=30deg", "--out", "p.npy"],
            &["`30deg`", "unit", "`angle=30`"],
        ),
        (&["psf", "uniform:length=", "--out", "p.npy"], &["`length` is missing"]),
        (&["mtf", "uniform:length=8", "--out", "m.svg"], &["m.svg", "--svg"]),
        (
            &["mtf", "uniform:length=8", "--out", "m.png", "--csv", "m.png"],
            &["csv", "other than --out"],
        ),
        (&["blur", "x.png", "--out", "y.png"], &["--motion", "--psf", "--kernel"]),
    ];
    for (args, words) in cases {
        let (code, _, err) = run(&dir, args);
        assert_eq!(code, 2, "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{args:?}: `{w}` not in: {err}");
        }
        assert!(!err.contains("expected newline"), "{args:?}: a parser's words: {err}");
    }
    assert!(common::files(&dir).is_empty(), "{:?}", common::files(&dir));
}

#[test]
fn every_file_written_is_named_and_fitted_values_read_as_numbers() {
    let dir = common::temp_dir("messages-out");
    let (code, out, err) = run(&dir, &["mtf", "uniform:length=8", "--out", "m.png", "--csv", "m.csv"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote m.png") && out.contains("wrote m.csv"), "{out}");
    // A fitted length of 11.999999999999998 is written as 12.
    let model =
        blurlab::psf::Model::from_specs(&["uniform:length=11.999999999999998,angle=30.000000000000004"]).unwrap();
    assert_eq!(model.describe(), "uniform:angle=30,length=12");
    // `check` on a one-row box: no interval wider than its parameter's range (a ± 2.1e5° angle
    // or a ± 1.4e3 px radius says only that the cells do not pin it: "unresolved").
    for spec in ["uniform:length=12", "uniform:length=20,angle=45"] {
        let (code, _, err) = run(&dir, &["psf", spec, "--out", "k.csv"]);
        assert_eq!(code, 0, "{err}");
        let (_, out, err) = run(&dir, &["check", "k.csv"]);
        for line in out.lines().filter(|l| l.contains(" ± ")) {
            for part in line.split(" ± ").skip(1) {
                let width = part.split([' ', ',', ')', '°']).next().unwrap();
                if width == "unresolved" {
                    continue;
                }
                let w: f64 = width.parse().unwrap_or_else(|_| panic!("`{width}` in {line}"));
                assert!(w <= 90.0, "{spec}: an interval ± {w} in: {line}\n{err}");
            }
        }
        assert!(!out.contains("99999999"), "{out}");
    }
}

#[test]
fn tables_line_up_and_validation_prints_a_summary() {
    let dir = common::temp_dir("messages-tables");
    // `render`'s object list: every object's `travel` in one column, names of any length.
    let (code, out, err) = run(&dir, &["render", "fig8", "--out", "f8"]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = out.lines().filter(|l| l.contains(" travel ")).collect();
    assert!(rows.len() >= 8, "{out}");
    for key in [" travel ", "space variance", "PSF ≤", "engines"] {
        let at: Vec<usize> = rows
            .iter()
            .map(|l| l.chars().count() - l[l.find(key).unwrap()..].chars().count())
            .collect();
        assert!(at.windows(2).all(|w| w[0] == w[1]), "`{key}` at columns {at:?}:\n{out}");
    }
    // `--explain`: every supported engine's time in one column, and the caveat on warm runs.
    let (code, _, err) = run(&dir, &["chart", "--out", "c.png", "--size", "64"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(
        &dir,
        &[
            "blur",
            "c.png",
            "--motion",
            "uniform:length=9",
            "--out",
            "b.png",
            "--explain",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let ms: Vec<usize> = err
        .lines()
        .filter(|l| l.contains(" yes "))
        .map(|l| l.chars().count() - l[l.find(" ms ").unwrap()..].chars().count())
        .collect();
    assert!(ms.len() >= 7 && ms.windows(2).all(|w| w[0] == w[1]), "{ms:?}\n{err}");
    assert!(err.contains("warm runs'") && err.contains("time constants"), "{err}");
    // `validate --rendered`: one line a target and the count, not the Markdown page.
    let (code, out, err) = run(
        &dir,
        &[
            "validate",
            "--rendered",
            "--target",
            "edge-accel",
            "--time-samples",
            "16",
            "--out",
            "v",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("1 of 1 targets pass both") && !out.contains("|---"),
        "{out}"
    );
}
