//! What the exact motion rasteriser needs to know of a path beyond its position: where it stops
//! being smooth (breakpoints), where an axis turns (critical times), and bounds on its second
//! and third derivatives per axis, which prove each axis monotone on a piece (THEORY §2.2).

use super::path::{segment, Path};
use std::f64::consts::PI;

impl Path {
    /// Times in `(a, b)` where the path is not twice differentiable (keyframes), appended to `out`.
    pub(crate) fn breakpoints(&self, a: f64, b: f64, out: &mut Vec<f64>) {
        match self {
            Path::Keyframed { times, .. } => {
                let lo = times.partition_point(|&k| k <= a);
                out.extend(times[lo..].iter().copied().take_while(|&k| k < b));
            }
            Path::Sum(ps) => ps.iter().for_each(|p| p.breakpoints(a, b, out)),
            _ => {}
        }
    }

    /// An upper bound on the distance (px, both axes added) the path travels in `[a, b]`:
    /// ∫ |vₓ| + |v_y| dt, from the largest speed of each kind of path.
    pub(crate) fn travel_bound(&self, a: f64, b: f64) -> f64 {
        let t = (b - a).abs();
        let l1 = |v: [f64; 2]| v[0].abs() + v[1].abs();
        match self {
            Path::Polynomial { v0, a: acc } => (l1(*v0) + l1(*acc) * a.abs().max(b.abs())) * t,
            Path::Harmonic { amp, omega, .. } => l1(*amp) * omega.abs() * t,
            Path::Arc { radius, omega, .. } => 2.0 * radius * omega.abs() * t,
            Path::Keyframed { points, .. } => {
                // Cubic Hermite segments with monotone slopes stay within their keyframes' box.
                points
                    .windows(2)
                    .map(|w| (w[1][0] - w[0][0]).abs() + (w[1][1] - w[0][1]).abs())
                    .sum::<f64>()
                    * 2.0
            }
            Path::Sum(ps) => ps.iter().map(|p| p.travel_bound(a, b)).sum(),
        }
    }

    /// An upper bound on how many times in `(a, b)` a velocity component changes sign (what
    /// [`Path::critical_times`] would list), computed without listing them.
    pub(crate) fn turning_count(&self, a: f64, b: f64) -> f64 {
        match self {
            Path::Harmonic { omega, .. } => 2.0 * (omega.abs() * (b - a) / PI + 1.0),
            Path::Arc { omega, .. } => 2.0 * (omega.abs() * (b - a) / (PI / 2.0) + 1.0),
            Path::Sum(ps) => ps.iter().map(|p| p.turning_count(a, b)).sum(),
            Path::Keyframed { times, .. } => 2.0 * times.len() as f64 + 2.0,
            _ => 2.0,
        }
    }

    /// Times in `(a, b)` where a velocity component changes sign, in closed form, appended to
    /// `out`. Returns `false` for sums, whose velocity zeros have no closed form (the rasteriser
    /// then proves monotonicity with [`Path::accel_bound`] instead). Between breakpoints and these
    /// times every axis is monotone.
    pub(crate) fn critical_times(&self, a: f64, b: f64, out: &mut Vec<f64>) -> bool {
        let mut push = |t: f64| {
            if t > a && t < b {
                out.push(t);
            }
        };
        match self {
            Path::Polynomial { v0, a: acc } => {
                for k in 0..2 {
                    if acc[k] != 0.0 {
                        push(-v0[k] / acc[k]);
                    }
                }
            }
            Path::Harmonic { omega, phase, .. } => {
                // cos(ωt + φ) = 0 at ωt + φ = π/2 + nπ.
                let (lo, hi) = ((omega * a + phase) / PI - 0.5, (omega * b + phase) / PI - 0.5);
                let (lo, hi) = (lo.min(hi).ceil() as i64, lo.max(hi).floor() as i64);
                for n in lo..=hi {
                    push(((n as f64 + 0.5) * PI - phase) / omega);
                }
            }
            Path::Arc { omega, theta0, .. } => {
                // vₓ ∝ sin θ, v_y ∝ cos θ: zeros at θ = nπ/2.
                let (lo, hi) = ((theta0 + omega * a) / (PI / 2.0), (theta0 + omega * b) / (PI / 2.0));
                let (lo, hi) = (lo.min(hi).ceil() as i64, lo.max(hi).floor() as i64);
                for n in lo..=hi {
                    push((n as f64 * PI / 2.0 - theta0) / omega);
                }
            }
            Path::Keyframed { times, points, slopes } => {
                if let Some(m) = slopes {
                    // Per segment the velocity is quadratic in s ∈ [0, 1]: solve it exactly.
                    let lo = times.partition_point(|&k| k <= a).saturating_sub(1);
                    for i in lo..times.len().saturating_sub(1) {
                        if times[i] >= b {
                            break;
                        }
                        let h = times[i + 1] - times[i];
                        for k in 0..2 {
                            let (p0, p1, m0, m1) = (points[i][k], points[i + 1][k], m[i][k] * h, m[i + 1][k] * h);
                            // dp/ds = A s² + B s + C
                            let qa = 6.0 * p0 - 6.0 * p1 + 3.0 * m0 + 3.0 * m1;
                            let qb = -6.0 * p0 + 6.0 * p1 - 4.0 * m0 - 2.0 * m1;
                            let qc = m0;
                            for s in quadratic_roots(qa, qb, qc) {
                                if s > 0.0 && s < 1.0 {
                                    push(times[i] + s * h);
                                }
                            }
                        }
                    }
                }
            }
            Path::Sum(_) => return false,
        }
        true
    }

    /// Acceleration `p''(t)` in pixels per time unit² (right-sided at keyframes).
    pub fn acceleration(&self, t: f64) -> [f64; 2] {
        match self {
            Path::Polynomial { a, .. } => *a,
            Path::Harmonic { amp, omega, phase } => {
                let c = -omega * omega * (omega * t + phase).sin();
                [amp[0] * c, amp[1] * c]
            }
            Path::Arc { radius, omega, theta0 } => {
                let th = theta0 + omega * t;
                let w2 = radius * omega * omega;
                [-w2 * th.cos(), -w2 * th.sin()]
            }
            Path::Keyframed { times, points, slopes } => match (slopes, segment(times, t)) {
                (Some(m), Some(i)) => {
                    let h = times[i + 1] - times[i];
                    let s = (t - times[i]) / h;
                    let c = |k: usize| {
                        let (p0, p1, m0, m1) = (points[i][k], points[i + 1][k], m[i][k] * h, m[i + 1][k] * h);
                        let d2 = (12.0 * s - 6.0) * (p0 - p1) + (6.0 * s - 4.0) * m0 + (6.0 * s - 2.0) * m1;
                        d2 / (h * h)
                    };
                    [c(0), c(1)]
                }
                _ => [0.0; 2],
            },
            Path::Sum(ps) => ps.iter().fold([0.0; 2], |acc, p| {
                let q = p.acceleration(t);
                [acc[0] + q[0], acc[1] + q[1]]
            }),
        }
    }

    /// Per-axis bound `J` with `|p_axis'''(t)| ≤ J` on `(a, b)` (no breakpoint inside).
    pub(crate) fn jerk_bound(&self, a: f64, b: f64) -> [f64; 2] {
        match self {
            Path::Polynomial { .. } => [0.0; 2],
            Path::Harmonic { amp, omega, .. } => [amp[0].abs() * omega.powi(3), amp[1].abs() * omega.powi(3)],
            Path::Arc { radius, omega, .. } => [radius * omega.abs().powi(3); 2],
            Path::Keyframed { times, points, slopes } => match (slopes, segment(times, 0.5 * (a + b))) {
                (Some(m), Some(i)) => {
                    let h = times[i + 1] - times[i];
                    [0, 1].map(|k| {
                        let (p0, p1, m0, m1) = (points[i][k], points[i + 1][k], m[i][k] * h, m[i + 1][k] * h);
                        (12.0 * (p0 - p1) + 6.0 * (m0 + m1)).abs() / (h * h * h)
                    })
                }
                _ => [0.0; 2],
            },
            Path::Sum(ps) => ps.iter().fold([0.0; 2], |acc, p| {
                let q = p.jerk_bound(a, b);
                [acc[0] + q[0], acc[1] + q[1]]
            }),
        }
    }

    /// Per-axis bound `M` with `|p_axis''(t)| ≤ M` on `(a, b)`, which must hold no breakpoint.
    /// `0` means the axis is exactly linear in `t` there.
    pub(crate) fn accel_bound(&self, a: f64, b: f64) -> [f64; 2] {
        match self {
            Path::Polynomial { a: acc, .. } => [acc[0].abs(), acc[1].abs()],
            Path::Harmonic { amp, omega, .. } => [amp[0].abs() * omega * omega, amp[1].abs() * omega * omega],
            Path::Arc { radius, omega, .. } => [radius * omega * omega; 2],
            Path::Keyframed { times, points, slopes } => match slopes {
                None => [0.0; 2],
                Some(m) => {
                    // p'' is linear inside a segment: its extreme is at a segment end.
                    let mut bound = [0.0f64; 2];
                    let mid = 0.5 * (a + b);
                    if let Some(i) = segment(times, mid) {
                        let h = times[i + 1] - times[i];
                        for k in 0..2 {
                            let (p0, p1) = (points[i][k], points[i + 1][k]);
                            let (m0, m1) = (m[i][k] * h, m[i + 1][k] * h);
                            // second derivative (per s²) at s = 0 and s = 1
                            let d0 = -6.0 * p0 + 6.0 * p1 - 4.0 * m0 - 2.0 * m1;
                            let d1 = 6.0 * p0 - 6.0 * p1 + 2.0 * m0 + 4.0 * m1;
                            bound[k] = d0.abs().max(d1.abs()) / (h * h);
                        }
                    }
                    bound
                }
            },
            Path::Sum(ps) => ps.iter().fold([0.0; 2], |acc, p| {
                let q = p.accel_bound(a, b);
                [acc[0] + q[0], acc[1] + q[1]]
            }),
        }
    }
}

/// Real roots of `a s² + b s + c` (numerically stable form; degenerate cases handled).
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return vec![];
    }
    if a.abs() <= 1e-14 * scale {
        return if b != 0.0 { vec![-c / b] } else { vec![] };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return vec![];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}
