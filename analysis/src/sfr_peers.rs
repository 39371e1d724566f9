//! blurlab's slanted-edge SFR against the ISO 12233 reference implementation (sfrmat5, run under
//! Octave) and MTF Mapper, on the same picture files: area-sampled edges of known closed-form
//! SFR ([`blurlab::chart::SlantedEdge`]), clean and with seeded Gaussian noise, stored as linear
//! 8- or 16-bit grey PNGs that every tool reads as they are (`codes / max`: blurlab and sfrmat5 get
//! those values from this program, MTF Mapper reads 16-bit PNGs as linear and is told `--linear`
//! for 8-bit ones). Each tool's error is the RMS of its curve against the truth at its own
//! frequencies up to 0.5 cycles per pixel (along the edge normal, as all three report).
//!
//! The peers are found at `$SFRMAT5_DIR` (a checkout of `danieleceUL/nssfr_sfrmat5`, with
//! `octave` on the PATH and its `signal` and `image` packages) and `$MTF_MAPPER` (the built
//! `mtf_mapper` program); a peer that is absent is named as absent in the report.

use blurlab::chart::{EdgeBlur, SlantedEdge};
use blurlab::sfr::{measure, Roi, SfrOptions};
use blurlab::{Error, Result};
use ndarray::Array2;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One synthetic edge and how it is stored.
#[derive(Debug, Clone)]
pub struct Case {
    /// What the report calls it.
    pub label: String,
    /// The blur across the edge.
    pub blur: EdgeBlur,
    /// Angle from the vertical, degrees.
    pub angle_deg: f64,
    /// Dark and bright levels, linear.
    pub levels: (f64, f64),
    /// Gaussian noise's standard deviation, linear units (0: clean).
    pub noise: f64,
    /// Bits per sample of the stored PNG (8 or 16).
    pub bits: u8,
    /// Picture size, pixels (`w`, `h`).
    pub size: (usize, usize),
    /// A flare tail: the share of the step blurred by this second, broad LSF instead (a lens's
    /// veiling glare, as on sfrmat5's captured edges); `None` for a single blur.
    pub flare: Option<(EdgeBlur, f64)>,
}

impl Case {
    /// The stored picture of seed `seed`, as the codes' values `code / max` (what every tool
    /// reads), and the codes.
    pub fn picture(&self, seed: u64) -> Result<(Array2<f64>, Vec<u16>)> {
        let (w, h) = self.size;
        let picture = |blur: EdgeBlur| -> Result<Array2<f64>> {
            let mut edge = SlantedEdge::centred(w, h, self.angle_deg, blur);
            (edge.dark, edge.bright) = self.levels;
            edge.picture(w, h)
        };
        // Every pixel is exact for each blur, so the blend of the two pictures is exact for the
        // blended LSF.
        let clean = match self.flare {
            None => picture(self.blur)?,
            Some((tail, share)) => picture(self.blur)? * (1.0 - share) + picture(tail)? * share,
        };
        let mut rng = Rng(0x5EED_0000 + seed * 7919 + (self.noise * 1e6) as u64);
        let max = ((1u32 << self.bits) - 1) as f64;
        let codes: Vec<u16> = clean
            .iter()
            .map(|&v| ((v + self.noise * rng.normal()).clamp(0.0, 1.0) * max).round() as u16)
            .collect();
        let values = Array2::from_shape_vec((h, w), codes.iter().map(|&c| c as f64 / max).collect())
            .map_err(|e| msg(e.to_string()))?;
        Ok((values, codes))
    }

    /// The true SFR at `f` cycles per pixel along the normal.
    pub fn truth(&self, f: f64) -> f64 {
        let core = self.blur.truth(f, self.angle_deg);
        match self.flare {
            None => core,
            Some((tail, share)) => (1.0 - share) * core + share * tail.truth(f, self.angle_deg),
        }
    }
}

/// The report's cases: three blurs (uniform motion, Gaussian, acceleration) at two angles, noisy
/// at two levels on a 0.5-contrast edge in 16 bits, then clean in 16 and 8 bits; then two edges
/// with a faint flare tail (3 % of the step through a Gaussian of σ 12 px, about what sfrmat5's
/// captured edges show), noisy as those are and clean.
pub fn cases() -> Vec<Case> {
    let blurs = [
        ("box 3 px", EdgeBlur::BSpline { order: 1, width: 3.0 }),
        ("Gaussian σ 1 px", EdgeBlur::Gaussian { sigma: 1.0 }),
        ("acceleration 6 px", EdgeBlur::Accel { length: 6.0 }),
    ];
    let mut out = vec![];
    for (name, blur) in blurs {
        for angle in [5.0, 12.0] {
            for (noise, bits) in [(0.004, 16), (0.01, 16), (0.0, 16), (0.0, 8)] {
                out.push(case(name, blur, angle, (noise, bits), None));
            }
        }
    }
    let flare = Some((EdgeBlur::Gaussian { sigma: 12.0 }, 0.03));
    for (name, blur, angle) in [
        (
            "box 3 px + 3 % flare (Gaussian σ 12 px)",
            EdgeBlur::BSpline { order: 1, width: 3.0 },
            5.0,
        ),
        (
            "Gaussian σ 1 px + 3 % flare (Gaussian σ 12 px)",
            EdgeBlur::Gaussian { sigma: 1.0 },
            12.0,
        ),
    ] {
        for noise in [0.005, 0.0] {
            out.push(case(name, blur, angle, (noise, 16), flare));
        }
    }
    out
}

/// One case of the report's picture (100 × 128 px, levels 0.25 and 0.75), labelled by its blur,
/// angle, noise and bits.
fn case(name: &str, blur: EdgeBlur, angle: f64, (noise, bits): (f64, u8), flare: Option<(EdgeBlur, f64)>) -> Case {
    let what = if noise > 0.0 {
        format!("noise σ {noise}")
    } else {
        "clean".into()
    };
    Case {
        label: format!("{name}, {angle}°, {what}, {bits}-bit"),
        blur,
        angle_deg: angle,
        levels: (0.25, 0.75),
        noise,
        bits,
        size: (100, 128),
        flare,
    }
}

/// A measured curve: `(frequency along the normal, SFR)`.
pub type Curve = Vec<(f64, f64)>;

/// RMS of `curve − truth` over the curve's points up to `limit` cycles per pixel.
pub fn rms_error(curve: &Curve, truth: impl Fn(f64) -> f64, limit: f64) -> f64 {
    let errors: Vec<f64> = curve
        .iter()
        .filter(|p| p.0 <= limit)
        .map(|&(f, v)| (v - truth(f)).powi(2))
        .collect();
    (errors.iter().sum::<f64>() / errors.len().max(1) as f64).sqrt()
}

/// blurlab's SFR of `values` (the whole picture as the ROI).
pub fn blurlab_curve(values: &Array2<f64>) -> Result<Curve> {
    let (h, w) = values.dim();
    let sfr = measure(values, Roi::whole(w, h), SfrOptions::default())?;
    Ok(sfr.points.iter().map(|p| (p.frequency, p.sfr)).collect())
}

/// Writes `codes` as a `w × h` grey PNG of `bits` per sample, with no colour chunks.
pub fn write_png(path: &Path, (w, h): (usize, usize), bits: u8, codes: &[u16]) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| io_error(path, e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w as u32, h as u32);
    encoder.set_color(png::ColorType::Grayscale);
    let bytes: Vec<u8> = if bits == 8 {
        encoder.set_depth(png::BitDepth::Eight);
        codes.iter().map(|&c| c as u8).collect()
    } else {
        encoder.set_depth(png::BitDepth::Sixteen);
        codes.iter().flat_map(|c| c.to_be_bytes()).collect()
    };
    let mut writer = encoder.write_header().map_err(|e| msg(e.to_string()))?;
    writer.write_image_data(&bytes).map_err(|e| msg(e.to_string()))
}

/// The peers this machine has.
#[derive(Debug, Clone, Default)]
pub struct Peers {
    /// The sfrmat5 checkout, when `octave` and it are present.
    pub sfrmat5: Option<PathBuf>,
    /// The `mtf_mapper` program.
    pub mtf_mapper: Option<PathBuf>,
}

impl Peers {
    /// From `$SFRMAT5_DIR` and `$MTF_MAPPER`, each kept only if it is there (and, for sfrmat5,
    /// `octave` runs).
    pub fn from_env() -> Peers {
        let sfrmat5 = std::env::var_os("SFRMAT5_DIR")
            .map(PathBuf::from)
            .filter(|d| d.join("sfrmat5.m").is_file())
            .filter(|_| {
                Command::new("octave")
                    .arg("--version")
                    .output()
                    .is_ok_and(|o| o.status.success())
            });
        let mtf_mapper = std::env::var_os("MTF_MAPPER")
            .map(PathBuf::from)
            .filter(|p| p.is_file());
        Peers { sfrmat5, mtf_mapper }
    }
}

/// sfrmat5's curves for every file in `files` (one Octave run): the picture's values
/// `code / max`, a linear (first-order) edge fit and the default Tukey window, as the report's
/// other tools use.
pub fn sfrmat5_curves(dir: &Path, files: &[PathBuf], scratch: &Path) -> Result<Vec<Result<Curve>>> {
    let mut script = String::from("pkg load signal; pkg load image; warning('off', 'all');\n");
    script.push_str(&format!("addpath('{}');\n", dir.display()));
    for (k, f) in files.iter().enumerate() {
        let out = scratch.join(format!("sfrmat5-{k}.csv"));
        script.push_str(&format!(
            "try\n a = double(imread('{}')); a = a / double(intmax(class(imread('{}'))));\n \
             [status, dat] = sfrmat5(1, 1, a, ones(size(a(:, :, 1))), 1, 0, [0.213 0.715 0.072]');\n \
             dlmwrite('{}', dat(:, 1:2), 'precision', '%.9g');\ncatch err\n disp(err.message);\nend\n",
            f.display(),
            f.display(),
            out.display()
        ));
    }
    let path = scratch.join("sfrmat5_batch.m");
    std::fs::write(&path, script).map_err(|e| io_error(&path, e))?;
    let o = Command::new("octave")
        .args(["--no-gui", "--quiet", "--no-window-system"])
        .arg(&path)
        .output()
        .map_err(|e| msg(format!("octave: {e}")))?;
    let log = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    Ok((0..files.len())
        .map(|k| {
            let out = scratch.join(format!("sfrmat5-{k}.csv"));
            read_pairs(&out, ',').map_err(|_| msg(format!("sfrmat5 wrote no curve: {}", log.trim())))
        })
        .collect())
}

/// MTF Mapper's curve of one edge picture: `mtf_mapper FILE OUT --single-roi -f` (`--linear`
/// for 8-bit), its `raw_sfr_values.txt` rows holding the SFR at `i/64` cycles per pixel.
pub fn mtf_mapper_curve(program: &Path, file: &Path, bits: u8, scratch: &Path) -> Result<Curve> {
    let out = scratch.join(file.file_stem().unwrap_or_default());
    std::fs::create_dir_all(&out).map_err(|e| io_error(&out, e))?;
    let mut cmd = Command::new(program);
    cmd.arg(file).arg(&out).args(["--single-roi", "-f"]);
    if bits == 8 {
        cmd.arg("--linear");
    }
    let o = cmd.output().map_err(|e| msg(format!("mtf_mapper: {e}")))?;
    let path = out.join("raw_sfr_values.txt");
    let text = std::fs::read_to_string(&path).map_err(|_| {
        msg(format!(
            "mtf_mapper wrote no curve: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ))
    })?;
    // Each line: the edge's angle, then its SFR at 0, 1/64, 2/64, … cycles per pixel.
    let values: Vec<f64> = text
        .lines()
        .map(|l| {
            l.split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect::<Vec<f64>>()
        })
        .find(|v| v.len() > 16)
        .ok_or_else(|| msg("mtf_mapper: no edge"))?;
    Ok(values[1..]
        .iter()
        .enumerate()
        .map(|(i, &v)| (i as f64 / 64.0, v))
        .collect())
}

/// Rows of two numbers separated by `sep`.
fn read_pairs(path: &Path, sep: char) -> std::io::Result<Curve> {
    let text = std::fs::read_to_string(path)?;
    Ok(text
        .lines()
        .filter_map(|l| {
            let mut it = l.split(sep).map(|v| v.trim().parse::<f64>());
            Some((it.next()?.ok()?, it.next()?.ok()?))
        })
        .collect())
}

/// SplitMix64 with Box–Muller: the report's own seeded noise, the same on every platform.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (a, b) = (self.next().max(1e-300), self.next());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

fn msg(text: impl Into<String>) -> Error {
    Error::Unsupported(text.into())
}

fn io_error(path: &Path, e: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// One case's errors over its seeds: blurlab's, sfrmat5's and MTF Mapper's (empty where the
/// peer is absent or failed on every seed), and how many seeds each tool measured.
#[derive(Debug, Clone)]
pub struct Row {
    /// The case.
    pub case: Case,
    /// RMS errors below 0.5 cycles per pixel, one per seed measured.
    pub blurlab: Vec<f64>,
    /// sfrmat5's.
    pub sfrmat5: Vec<f64>,
    /// MTF Mapper's.
    pub mtf_mapper: Vec<f64>,
}

/// The mean of `v`, `None` when empty.
pub fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The standard error of the mean of `v` (0 for fewer than two values).
pub fn standard_error(v: &[f64]) -> f64 {
    match (mean(v), v.len()) {
        (Some(m), n) if n > 1 => {
            let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            (var / n as f64).sqrt()
        }
        _ => 0.0,
    }
}

/// blurlab's mean error over the best peer's, with the 95 % range of that ratio from the two
/// means' standard errors (to first order: the relative errors add in quadrature). `None` where
/// no peer measured the case.
pub fn ratio_to_best(row: &Row) -> Option<(f64, f64, f64)> {
    let (peer, peer_se) = [&row.sfrmat5, &row.mtf_mapper]
        .into_iter()
        .filter_map(|v| Some((mean(v)?, standard_error(v))))
        .min_by(|a, b| a.0.total_cmp(&b.0))?;
    let ours = mean(&row.blurlab)?;
    let ratio = ours / peer;
    let relative = ((standard_error(&row.blurlab) / ours).powi(2) + (peer_se / peer).powi(2)).sqrt();
    Some((ratio, ratio * (1.0 - 1.96 * relative), ratio * (1.0 + 1.96 * relative)))
}

/// Measures every case over `seeds` seeds with every tool present, writing the pictures into
/// `scratch`.
pub fn measure_all(peers: &Peers, seeds: u64, scratch: &Path) -> Result<Vec<Row>> {
    let mut rows = vec![];
    for (index, case) in cases().into_iter().enumerate() {
        let (mut files, mut blurlab) = (vec![], vec![]);
        for seed in 0..seeds {
            let (values, codes) = case.picture(seed)?;
            let path = scratch.join(format!("case{index}-seed{seed}.png"));
            write_png(&path, case.size, case.bits, &codes)?;
            files.push(path);
            blurlab.push(rms_error(&blurlab_curve(&values)?, |f| case.truth(f), 0.5));
        }
        let error = |c: &Curve| rms_error(c, |f| case.truth(f), 0.5);
        let mtf_mapper = match &peers.mtf_mapper {
            Some(p) => files
                .iter()
                .filter_map(|f| mtf_mapper_curve(p, f, case.bits, scratch).ok())
                .map(|c| error(&c))
                .collect(),
            None => vec![],
        };
        let sfrmat5 = match &peers.sfrmat5 {
            Some(d) => sfrmat5_curves(d, &files, scratch)?
                .into_iter()
                .filter_map(|c| c.ok())
                .map(|c| error(&c))
                .collect(),
            None => vec![],
        };
        rows.push(Row {
            case,
            blurlab,
            sfrmat5,
            mtf_mapper,
        });
    }
    Ok(rows)
}

/// The report's Markdown: the method, which peers ran, and one row per case.
pub fn page(rows: &[Row], peers: &Peers, seeds: u64, command: &str) -> String {
    let present = |p: bool, name: &str| {
        if p {
            format!("{name}: ran")
        } else {
            format!("{name}: **absent** (not measured)")
        }
    };
    let mut s = format!(
        "# Slanted-edge SFR against the ISO 12233 reference (sfrmat5) and MTF Mapper\n\n\
         Written by `{command}`. Every picture is an area-sampled straight edge 100 × 128 px, levels \
         0.25 and 0.75 (contrast 0.5), blurred across by a closed-form LSF (`blurlab::chart`), with \
         seeded Gaussian noise, stored as a linear grey PNG that all three tools read as it is; the \
         flare rows blend two such pictures, 3 % of the step through a Gaussian of σ 12 px (a faint, \
         broad tail, like a lens's veiling glare on sfrmat5's captured edges below). The \
         figure is the RMS of each tool's curve against the closed form (blur × pixel aperture \
         along the normal) at its own frequencies up to 0.5 cycles per pixel, the mean over {seeds} \
         seeds (clean rows: the same picture each seed), and the ratio's 95 % range from the two means' \
         standard errors. sfrmat5 runs with a first-order edge fit and \
         its default Tukey window; MTF Mapper with `--single-roi -f` (and `--linear` for 8-bit).\n\n\
         {}; {}.\n\n\
         | case | blurlab | sfrmat5 | MTF Mapper | blurlab ÷ best peer (95 % range) |\n|---|---|---|---|---|\n",
        present(peers.sfrmat5.is_some(), "sfrmat5"),
        present(peers.mtf_mapper.is_some(), "MTF Mapper"),
    );
    let show = |v: &[f64]| mean(v).map_or("—".into(), |m| format!("{m:.2e}"));
    // The verdict, from every row: noisy cases where blurlab is at or below the best peer, the
    // largest ratio among them (and how many of those above 1 the seeds' noise cannot tell
    // from 1), and the clean 16-bit edges' largest error.
    let ratios: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter(|r| r.case.noise > 0.0)
        .filter_map(ratio_to_best)
        .collect();
    let clean = rows
        .iter()
        .filter(|r| r.case.noise == 0.0 && r.case.bits == 16)
        .filter_map(|r| mean(&r.blurlab))
        .fold(0.0, f64::max);
    // The clean 8-bit edges: quantisation is their only noise, and no bar is set for them, but
    // the table prints them, so the verdict says where blurlab stands there too.
    let eight: Vec<f64> = rows
        .iter()
        .filter(|r| r.case.noise == 0.0 && r.case.bits == 8)
        .filter_map(|r| ratio_to_best(r).map(|q| q.0))
        .collect();
    if !ratios.is_empty() {
        let above: Vec<&(f64, f64, f64)> = ratios.iter().filter(|r| r.0 > 1.0).collect();
        let ties = above.iter().filter(|r| r.1 <= 1.0).count();
        let tie_note = match (above.len(), ties) {
            (0, _) => String::new(),
            (1, 1) => {
                " (the one case above 1 has a 95 % range that reaches below 1: the seeds cannot tell it from a tie)"
                    .into()
            }
            (1, _) => " (the one case above 1 is above it beyond the seeds' noise)".into(),
            (n, k) => format!(" (of the {n} cases above 1, {k} have a 95 % range that reaches below 1)"),
        };
        let eight_note = if eight.is_empty() {
            String::new()
        } else {
            format!(
                " On the clean 8-bit edges, where quantisation is the only noise, blurlab is at or below the best \
                 peer in {} of {}, its ratio {:.2}–{:.2}.",
                eight.iter().filter(|&&q| q <= 1.0).count(),
                eight.len(),
                eight.iter().cloned().fold(f64::INFINITY, f64::min),
                eight.iter().cloned().fold(0.0, f64::max),
            )
        };
        s = s.replacen(
            "| case |",
            &format!(
                "**Verdict:** on the noisy edges blurlab is at or below the best peer in {} of {} cases; its \
                 largest ratio to the best peer is {:.2} (the issue's bar is ≤ 1 on every case, aim 0.8), \
                 so the bar is {}{tie_note}. On the clean 16-bit edges its largest RMS error is {clean:.1e} \
                 (bar 5·10⁻⁴: {}).{eight_note}\n\n| case |",
                ratios.len() - above.len(),
                ratios.len(),
                ratios.iter().map(|r| r.0).fold(0.0, f64::max),
                if above.is_empty() { "met" } else { "**not met**" },
                if clean <= 5e-4 { "met" } else { "**not met**" },
            ),
            1,
        );
    }
    for r in rows {
        let ratio = ratio_to_best(r).map_or("—".into(), |(q, lo, hi)| {
            // Clean rows measure one picture each seed: no spread to show.
            if r.case.noise > 0.0 {
                format!("{q:.2} ({lo:.2}–{hi:.2})")
            } else {
                format!("{q:.2}")
            }
        });
        s.push_str(&format!(
            "| {} | {} | {} | {} | {ratio} |\n",
            r.case.label,
            show(&r.blurlab),
            show(&r.sfrmat5),
            show(&r.mtf_mapper)
        ));
    }
    s
}

/// Seeds per case in the report: 30. A seed's RMS error varies by about a third, so at 6 seeds
/// the means moved by up to a quarter (one case's MTF Mapper mean was 4.5·10⁻³ at 6 seeds and 5.9·10⁻³
/// at 30); at 30 the ratios' 95 % ranges are ±15–20 %.
pub const SEEDS: u64 = 30;
