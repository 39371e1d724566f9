//! The data `analysis/peers` compares with SciPy, OpenCV and FFTW: each case's image, kernel,
//! blurlab's outputs and timings (one thread and all), the planner's choice at the CLI's default
//! tolerance, and the engines' transform sizes; and single timings ([`peers_time`]) that
//! `analysis/peers` interleaves with its peers'.

use super::bench::{image, kernel, time};
use blurlab::bands::Bands;
use blurlab::convolve::planner;
use blurlab::convolve::{Boundary, EngineKind, Kernel, Problem};
use ndarray::Array2;
use std::path::Path;

type R<T> = blurlab::Result<T>;

/// The cases shared with `analysis/peers`: name, image size, PSF.
pub(crate) const CASES: [(&str, usize, &str); 4] = [
    ("disc64-1024", 1024, "disc:radius=32"),
    ("line30-1024", 1024, "uniform:length=64,angle=30"),
    ("linex-512", 512, "uniform:length=33"),
    ("line45-1024", 1024, "uniform:length=512,angle=45"),
];

/// A case's image and prepared problem (its kernel the disc cropped to 64 × 64).
pub(crate) fn case(name: &str) -> R<(Array2<f64>, Problem)> {
    let &(_, size, spec) = CASES
        .iter()
        .find(|c| c.0 == name)
        .ok_or_else(|| blurlab::Error::invalid("case", name, format!("one of {}", CASES.map(|c| c.0).join(", "))))?;
    let img = image(size, size, 42);
    let mut k = kernel(spec)?;
    if name.starts_with("disc64") {
        k = Kernel {
            weights: k.weights.slice(ndarray::s![..64, ..64]).to_owned(),
            anchor: (32, 32),
        };
    }
    let p = Problem::new(&Bands::from(img.clone()), k, Boundary::Zero, None)?;
    Ok((img, p))
}

/// What `analysis/peers` times in turn with its peers, so that both sides of a ratio see the
/// same spell of a shared machine: `args` is `case NAME ENGINE THREADS` or `transform ROWS
/// COLUMNS f64|f32` (one thread); `THREADS` is `1` or `all`. Returns the median seconds of
/// `reps` runs after one warm-up.
pub fn peers_time(args: &[String], reps: usize) -> R<f64> {
    let arg = |i: usize, what: &str| -> R<&str> {
        args.get(i)
            .map(String::as_str)
            .ok_or_else(|| blurlab::Error::invalid(what, "missing", "see `peers-time`"))
    };
    let count = |i: usize, what: &str| -> R<usize> {
        let v = arg(i, what)?;
        v.parse()
            .ok()
            .filter(|n| (1..=8192).contains(n))
            .ok_or_else(|| blurlab::Error::invalid(what, v, "a whole number 1 … 8192"))
    };
    let one = || rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    match arg(0, "what")? {
        "case" => {
            let (_, p) = case(arg(1, "case")?)?;
            let e = arg(2, "engine")?;
            let engine =
                EngineKind::from_name(e).ok_or_else(|| blurlab::Error::invalid("engine", e, "an engine name"))?;
            if !engine.engine().supports(&p.kernel) {
                return Err(blurlab::Error::invalid(
                    "engine",
                    e,
                    "an engine that supports the case's kernel",
                ));
            }
            match arg(3, "threads")? {
                "1" => Ok(one().install(|| time(&p, engine, reps))),
                "all" => Ok(time(&p, engine, reps)),
                other => Err(blurlab::Error::invalid("threads", other, "1 or all")),
            }
        }
        "transform" => {
            let (n, m) = (count(1, "rows")?, count(2, "columns")?);
            let x = image(m, n, 7);
            match arg(3, "precision")? {
                "f64" => Ok(one().install(|| blurlab::convolve::time_forward_transform::<f64>(&x, reps))),
                "f32" => Ok(one().install(|| blurlab::convolve::time_forward_transform::<f32>(&x, reps))),
                other => Err(blurlab::Error::invalid("precision", other, "f64 or f32")),
            }
        }
        other => Err(blurlab::Error::invalid("what", other, "case or transform")),
    }
}

/// Cases shared with `analysis/peers`: image, kernel and blurlab's outputs and timings.
pub fn peers_data(dir: &Path) -> R<()> {
    use ndarray_npy::WriteNpyExt;
    let write = |name: String, a: &Array2<f64>| -> R<()> {
        let mut buf = vec![];
        a.write_npy(&mut buf)
            .map_err(|e| blurlab::Error::Unsupported(e.to_string()))?;
        blurlab::io::write_atomic(&dir.join(name), &buf)
    };
    let mut json = vec![];
    for (name, size, spec) in CASES {
        let (img, p) = case(name)?;
        let k = &p.kernel;
        write(format!("{name}-image.npy"), &img)?;
        write(format!("{name}-psf.npy"), &k.weights)?;
        // The direct f64 sum over the non-zero weights (bit for bit the dense sum: the zero
        // cells add exact zeros), affordable for the 363² kernel of the 512 px line.
        let reference = EngineKind::SPARSE.engine().run(&p)?;
        write(format!("{name}-blurlab.npy"), &reference[0])?;
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
        let mut timings = serde_json::Map::new();
        for e in EngineKind::all() {
            // The dense sum is left out where it has over 2000 cells (the disc: 4096; the 512 px
            // line: 131 769, minutes a run); the sparse sum gives the same numbers.
            let (kw, kh) = k.size();
            if !e.engine().supports(k) || (e == EngineKind::DIRECT && kw * kh > 2000) {
                continue;
            }
            let t1 = one.install(|| time(&p, e, 9));
            let tn = time(&p, e, 9);
            write(format!("{name}-{}.npy", e.name()), &e.engine().run(&p)?[0])?;
            timings.insert(
                e.name().into(),
                serde_json::json!({"one_thread_s": t1, "all_threads_s": tn}),
            );
        }
        // What `blurlab blur` would run: the planner at the CLI's default tolerance with the
        // shipped constants.
        let plan = planner::Planner::default().plan(&p, planner::DEFAULT_RELATIVE_ERROR);
        json.push(serde_json::json!({"name": name, "spec": spec, "size": size, "anchor": [k.anchor.0, k.anchor.1], "threads": rayon::current_num_threads(), "timings": timings, "planner": {"tolerance": planner::DEFAULT_RELATIVE_ERROR, "choice": plan.choice.name()}}));
    }
    let transforms = forward_transform_sizes();
    blurlab::io::write_atomic(
        &dir.join("cases.json"),
        serde_json::to_string_pretty(&serde_json::json!({"cases": json, "transforms": transforms}))
            .unwrap_or_default()
            .as_bytes(),
    )
}

/// The sizes the engines transform on the peers cases (overlap-save's 324² tiles for a 64² kernel,
/// 512² + 33 → 512 × 576, 1024² + 64 → 1152², and 2048² + 256 → 2304²), at which
/// `analysis/peers` times the forward 2-D real transform against FFTW through `peers-time`.
fn forward_transform_sizes() -> Vec<serde_json::Value> {
    [(324usize, 324usize), (512, 576), (1152, 1152), (2304, 2304)]
        .iter()
        .map(|&(n, m)| serde_json::json!({"rows": n, "columns": m}))
        .collect()
}
