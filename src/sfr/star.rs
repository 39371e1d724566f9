//! The MTF against direction from a Siemens star (ISO 12233's s-SFR, for a star of bright and
//! dark sectors): along each circle about the star's centre, the pattern is a grating of `N`
//! cycles per turn, so of `N/(2πr)` cycles per pixel at radius `r`, running along the circle's
//! tangent. Each ring of pixels (1 px wide) in each angular segment is fitted with
//! `a + b·cos Nθ + c·sin Nθ`; its amplitude over the outer rings' is the MTF at that frequency in
//! the tangent's direction (THEORY §9.7).

use crate::error::{Error, Result};
use ndarray::Array2;

/// Fewest pixels a ring's segment is fitted over.
pub const MIN_SAMPLES: usize = 12;

/// Smallest star radius measured, pixels.
pub const MIN_RADIUS: f64 = 16.0;

/// Most cycles a turn the detection considers (the chart's limit too).
pub const MAX_CYCLES: usize = crate::chart::MAX_STAR_CYCLES;

/// How the star is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StarOptions {
    /// The star's centre, pixels (`x`, `y`; a pixel's centre is at `i + ½`): a first guess,
    /// refined from the picture.
    pub centre: (f64, f64),
    /// Radius of the star's sectors, pixels.
    pub radius: f64,
    /// Bright–dark cycles per turn (half the sectors); `None` to find them from the outer ring.
    pub cycles: Option<usize>,
    /// Angular segments, each measured on its own (8: 45° each).
    pub segments: usize,
}

/// One ring of one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StarPoint {
    /// Frequency along the tangent, cycles per pixel: `N/(2π r̄)`, `r̄` the ring's mean radius.
    pub frequency: f64,
    /// The fundamental's amplitude over the reference's (1 at the reference's frequency).
    pub mtf: f64,
    /// Pixels in the fit.
    pub samples: usize,
}

/// One angular segment's curve.
#[derive(Debug, Clone, PartialEq)]
pub struct StarSegment {
    /// The segment's middle, degrees counter-clockwise from the +x axis (y up on the picture).
    pub angle_deg: f64,
    /// The direction the frequencies run along there (the tangent), degrees, 0–180.
    pub direction_deg: f64,
    /// From the lowest frequency (outer rings) up.
    pub points: Vec<StarPoint>,
}

impl StarSegment {
    /// The lowest frequency at which the MTF falls to `level` (linear interpolation), if it
    /// does within the curve.
    pub fn crossing(&self, level: f64) -> Option<f64> {
        self.points.windows(2).find_map(|w| {
            let (p, q) = (w[0], w[1]);
            (p.mtf >= level && q.mtf < level)
                .then(|| p.frequency + (p.mtf - level) / (p.mtf - q.mtf) * (q.frequency - p.frequency))
        })
    }

    /// The MTF at frequency `f` (linear interpolation), if the curve reaches it.
    pub fn at(&self, f: f64) -> Option<f64> {
        self.points.windows(2).find_map(|w| {
            let (p, q) = (w[0], w[1]);
            (p.frequency <= f && f <= q.frequency)
                .then(|| p.mtf + (f - p.frequency) / (q.frequency - p.frequency) * (q.mtf - p.mtf))
        })
    }
}

/// A measured star.
#[derive(Debug, Clone, PartialEq)]
pub struct StarMtf {
    /// The refined centre, pixels.
    pub centre: (f64, f64),
    /// Cycles per turn.
    pub cycles: usize,
    /// The reference: the frequency of the outer rings the curves are normalised at (the MTF
    /// there is taken as 1, as ISO 12233's s-SFR does).
    pub reference_frequency: f64,
    /// Each segment's curve.
    pub segments: Vec<StarSegment>,
}

/// One pixel of the star: angle (radians, counter-clockwise, y up), radius, value.
#[derive(Clone, Copy)]
struct Sample {
    angle: f64,
    radius: f64,
    value: f64,
}

/// Measures the star in `image` (linear light, one channel).
pub fn measure_star(image: &Array2<f64>, options: StarOptions) -> Result<StarMtf> {
    check(image, &options)?;
    let cycles = match options.cycles {
        Some(n) => n,
        None => detect_cycles(image, options.centre, options.radius)?,
    };
    let centre = refine_centre(image, options.centre, options.radius, cycles);
    let samples = annulus(image, centre, (0.0, options.radius));
    let (outer, inner) = (0.95 * options.radius, 0.8 * options.radius);
    let reference = fit(samples.iter().filter(|s| (inner..outer).contains(&s.radius)), cycles)
        .ok_or_else(|| Error::invalid("star", options.radius, "a star whose outer ring holds its sectors"))?;
    let reference_frequency = cycles as f64 / (std::f64::consts::TAU * 0.5 * (inner + outer));
    let width = std::f64::consts::TAU / options.segments as f64;
    // Each pixel's segment (the nearest middle) and ring (its radius rounded).
    let rings = outer.floor() as usize;
    let mut buckets: Vec<Vec<Vec<Sample>>> = vec![vec![vec![]; rings]; options.segments];
    for s in &samples {
        let segment = ((s.angle / width).round() as i64).rem_euclid(options.segments as i64) as usize;
        let ring = s.radius.round() as usize;
        if (1..rings).contains(&ring) {
            buckets[segment][ring].push(*s);
        }
    }
    let segments = buckets
        .iter()
        .enumerate()
        .map(|(k, rings)| {
            let middle = k as f64 * width;
            let points = rings
                .iter()
                .rev()
                .filter(|ring| ring.len() >= MIN_SAMPLES)
                .filter_map(|ring| {
                    let amplitude = fit(ring, cycles)?;
                    let mean_radius = ring.iter().map(|s| s.radius).sum::<f64>() / ring.len() as f64;
                    Some(StarPoint {
                        frequency: cycles as f64 / (std::f64::consts::TAU * mean_radius),
                        mtf: amplitude / reference,
                        samples: ring.len(),
                    })
                })
                .take_while(|p| p.frequency <= 0.55)
                .collect();
            StarSegment {
                angle_deg: middle.to_degrees(),
                direction_deg: (middle.to_degrees() + 90.0).rem_euclid(180.0),
                points,
            }
        })
        .collect();
    Ok(StarMtf {
        centre,
        cycles,
        reference_frequency,
        segments,
    })
}

/// Refuses what cannot be measured: a star off the picture, too small, or non-finite values.
fn check(image: &Array2<f64>, o: &StarOptions) -> Result<()> {
    let (h, w) = image.dim();
    let (cx, cy) = o.centre;
    let spec = format!("{cx},{cy},{}", o.radius);
    if !(cx.is_finite() && cy.is_finite() && o.radius.is_finite()) || o.radius < MIN_RADIUS {
        return Err(Error::invalid(
            "star",
            spec,
            format!("a centre X,Y and a radius of at least {MIN_RADIUS} px"),
        ));
    }
    if cx - o.radius < 0.0 || cy - o.radius < 0.0 || cx + o.radius > w as f64 || cy + o.radius > h as f64 {
        return Err(Error::invalid(
            "star",
            spec,
            format!("a star whose circle lies inside the {w}×{h} picture"),
        ));
    }
    if !(1..=36).contains(&o.segments) {
        return Err(Error::invalid("segments", o.segments, "1 to 36 angular segments"));
    }
    if let Some(n) = o.cycles {
        if !(2..=MAX_CYCLES).contains(&n) {
            return Err(Error::invalid("cycles", n, format!("2 to {MAX_CYCLES} cycles a turn")));
        }
    }
    if let Some(v) = image.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid("image", v, "finite pixel values"));
    }
    Ok(())
}

/// The pixels whose centres lie between radii `lo` and `hi` of `centre`.
fn annulus(image: &Array2<f64>, centre: (f64, f64), (lo, hi): (f64, f64)) -> Vec<Sample> {
    let (h, w) = image.dim();
    let (x0, x1) = (
        (centre.0 - hi).floor().max(0.0) as usize,
        ((centre.0 + hi).ceil() as usize).min(w),
    );
    let (y0, y1) = (
        (centre.1 - hi).floor().max(0.0) as usize,
        ((centre.1 + hi).ceil() as usize).min(h),
    );
    let mut out = vec![];
    for y in y0..y1 {
        for x in x0..x1 {
            let (dx, dy) = (x as f64 + 0.5 - centre.0, centre.1 - (y as f64 + 0.5));
            let radius = dx.hypot(dy);
            if radius >= lo && radius < hi {
                out.push(Sample {
                    angle: dy.atan2(dx),
                    radius,
                    value: image[[y, x]],
                });
            }
        }
    }
    out
}

/// The amplitude of harmonic `n` of the angle in a least-squares fit of `a + b cos nθ + c sin nθ`
/// to the samples' values (in the picture's units: the caller takes ratios); `None` when the fit
/// is singular.
fn fit<'a>(samples: impl IntoIterator<Item = &'a Sample>, n: usize) -> Option<f64> {
    let (mut m, mut r) = ([[0.0; 3]; 3], [0.0; 3]);
    for s in samples {
        let basis = [1.0, (n as f64 * s.angle).cos(), (n as f64 * s.angle).sin()];
        for i in 0..3 {
            r[i] += basis[i] * s.value;
            for j in 0..3 {
                m[i][j] += basis[i] * basis[j];
            }
        }
    }
    let inverse = inverse3(m)?;
    let [b, c] = [1, 2].map(|i| (0..3).map(|j| inverse[i][j] * r[j]).sum::<f64>());
    Some(b.hypot(c))
}

/// The inverse of a symmetric 3 × 3 matrix by cofactors (no crate needed for three unknowns),
/// `None` when it is singular to rounding.
fn inverse3(m: [[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let cof = |i: usize, j: usize| {
        let (a, b) = ((i + 1) % 3, (i + 2) % 3);
        let (c, d) = ((j + 1) % 3, (j + 2) % 3);
        m[a][c] * m[b][d] - m[a][d] * m[b][c]
    };
    let det: f64 = (0..3).map(|j| m[0][j] * cof(0, j)).sum();
    let scale = m.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max).powi(3);
    if det.is_nan() || det.abs() <= 1e-12 * scale {
        return None;
    }
    let mut inv = [[0.0; 3]; 3];
    for (i, row) in inv.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = cof(j, i) / det;
        }
    }
    Some(inv)
}

/// The cycles a turn: the strongest angular harmonic of the ring between 80 and 95 % of the
/// radius.
fn detect_cycles(image: &Array2<f64>, centre: (f64, f64), radius: f64) -> Result<usize> {
    let ring = annulus(image, centre, (0.8 * radius, 0.95 * radius));
    let most = ((std::f64::consts::TAU * 0.8 * radius / 4.0) as usize).min(MAX_CYCLES);
    // About the ring's mean, so that a flat ring has no harmonic at all.
    let mean = ring.iter().map(|p| p.value).sum::<f64>() / ring.len().max(1) as f64;
    let spread = ring.iter().map(|p| (p.value - mean).powi(2)).sum::<f64>() / ring.len().max(1) as f64;
    let power = |k: usize| {
        let (c, s) = ring.iter().fold((0.0, 0.0), |(c, s), p| {
            let v = p.value - mean;
            (c + v * (k as f64 * p.angle).cos(), s + v * (k as f64 * p.angle).sin())
        });
        c * c + s * s
    };
    let powers: Vec<(usize, f64)> = (2..=most).map(|k| (k, power(k))).collect();
    let (best, strength) = powers
        .iter()
        .fold((0, 0.0), |b, &(k, p)| if p > b.1 { (k, p) } else { b });
    let total: f64 = powers.iter().map(|p| p.1).sum();
    if best == 0 || strength < 0.2 * total || spread.sqrt() < 1e-6 * mean.abs().max(1e-6) {
        return Err(Error::invalid(
            "star",
            format!("{},{},{}", centre.0, centre.1, radius),
            "a Siemens star there (no angular pattern stands out on its outer ring; give --cycles)",
        ));
    }
    Ok(best)
}

/// The centre that makes the star's fundamental strongest over its middle rings: a mis-placed
/// centre shifts each ring's phase with the angle, which weakens the fit. Grids of ±1.5 px at
/// 0.5 px, ±0.5 px at 0.1 px and ±0.1 px at 0.02 px, each about the best so far.
fn refine_centre(image: &Array2<f64>, guess: (f64, f64), radius: f64, n: usize) -> (f64, f64) {
    let pixels = annulus(image, guess, (0.3 * radius - 2.0, 0.7 * radius + 2.0));
    let (lo, hi) = (0.3 * radius, 0.7 * radius);
    let strength = |c: (f64, f64)| -> f64 {
        let rings = (hi - lo).ceil() as usize + 1;
        let mut sums = vec![(0.0, 0.0); rings];
        for p in &pixels {
            // The pixel again about the candidate centre.
            let (dx, dy) = (
                p.radius * p.angle.cos() + guess.0 - c.0,
                p.radius * p.angle.sin() - guess.1 + c.1,
            );
            let r = dx.hypot(dy);
            if r < lo || r >= hi {
                continue;
            }
            let a = n as f64 * dy.atan2(dx);
            let ring = &mut sums[(r - lo) as usize];
            ring.0 += p.value * a.cos();
            ring.1 += p.value * a.sin();
        }
        sums.iter().map(|(c, s)| c * c + s * s).sum()
    };
    let mut best = (guess, strength(guess));
    for (reach, step) in [(1.5f64, 0.5f64), (0.5, 0.1), (0.1, 0.02)] {
        let around = best.0;
        let steps = (reach / step).round() as i32;
        for i in -steps..=steps {
            for j in -steps..=steps {
                let c = (around.0 + i as f64 * step, around.1 + j as f64 * step);
                let value = strength(c);
                if value > best.1 {
                    best = (c, value);
                }
            }
        }
    }
    best.0
}
