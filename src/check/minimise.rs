//! The minimisers the kernel fit uses, for a handful of parameters: Nelder–Mead to get near a
//! minimum from a rough start, and Levenberg–Marquardt to finish it in a few Gauss–Newton steps
//! (with `numeric::invert` for the normal equations). Written here: no maintained pure-Rust crate
//! on the design card does these without bringing a linear-algebra stack, and the problems have
//! at most four unknowns.

use crate::numeric::invert;

/// Residuals of a least-squares problem at a parameter vector (`None` outside its domain).
pub(super) type Residuals<'a> = dyn Fn(&[f64]) -> Option<Vec<f64>> + 'a;

/// `Σ r²` at `p` (∞ outside the domain).
pub(super) fn cost(r: &Residuals, p: &[f64]) -> f64 {
    r(p).map_or(f64::INFINITY, |r| r.iter().map(|x| x * x).sum())
}

/// Minimises `f` by Nelder–Mead (reflection 1, expansion 2, contraction ½, shrink ½) from
/// `start` with initial steps `steps`, for at most `rounds` iterations or until the simplex's
/// values agree to 1e-15 relative.
pub(super) fn nelder_mead(f: &dyn Fn(&[f64]) -> f64, start: &[f64], steps: &[f64], rounds: usize) -> Vec<f64> {
    let n = start.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = (0..=n)
        .map(|i| {
            let mut p = start.to_vec();
            if i > 0 {
                p[i - 1] += steps[i - 1];
            }
            let v = f(&p);
            (p, v)
        })
        .collect();
    for _ in 0..rounds {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (lo, hi) = (simplex[0].1, simplex[n].1);
        if (hi - lo).abs() <= 1e-15 * (lo.abs() + 1e-300) {
            break;
        }
        let mut centre = vec![0.0; n];
        for (p, _) in &simplex[..n] {
            for k in 0..n {
                centre[k] += p[k] / n as f64;
            }
        }
        let towards = |t: f64| -> Vec<f64> { (0..n).map(|k| centre[k] + t * (simplex[n].0[k] - centre[k])).collect() };
        let r = towards(-1.0);
        let fr = f(&r);
        if fr < simplex[0].1 {
            let e = towards(-2.0);
            let fe = f(&e);
            simplex[n] = if fe < fr { (e, fe) } else { (r, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (r, fr);
        } else {
            let c = towards(if fr < simplex[n].1 { -0.5 } else { 0.5 });
            let fc = f(&c);
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (c, fc);
            } else {
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    for (x, b) in s.0.iter_mut().zip(&best) {
                        *x = b + 0.5 * (*x - b);
                    }
                    s.1 = f(&s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex.swap_remove(0).0
}

/// The residuals' Jacobian at `p` by central differences of `deltas`, as `JᵀJ` and `Jᵀr`.
pub(super) fn normal_equations(r: &Residuals, p: &[f64], deltas: &[f64]) -> Option<(Vec<Vec<f64>>, Vec<f64>)> {
    let n = p.len();
    let at = r(p)?;
    let mut columns = vec![];
    for k in 0..n {
        let (mut hi, mut lo) = (p.to_vec(), p.to_vec());
        hi[k] += deltas[k];
        lo[k] -= deltas[k];
        let (a, b) = (r(&hi)?, r(&lo)?);
        columns.push(
            a.iter()
                .zip(&b)
                .map(|(x, y)| (x - y) / (2.0 * deltas[k]))
                .collect::<Vec<f64>>(),
        );
    }
    let jtj = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| columns[a].iter().zip(&columns[b]).map(|(x, y)| x * y).sum())
                .collect()
        })
        .collect();
    let jtr = columns
        .iter()
        .map(|c| c.iter().zip(&at).map(|(x, y)| x * y).sum())
        .collect();
    Some((jtj, jtr))
}

/// Levenberg–Marquardt from `start` (at most 60 steps, until the cost stops falling by more than
/// 1e-14 relative); returns the minimum.
pub(super) fn levenberg_marquardt(r: &Residuals, start: Vec<f64>, deltas: &[f64]) -> Vec<f64> {
    let n = start.len();
    let (mut c, mut p, mut lambda) = (cost(r, &start), start, 1e-3);
    for _ in 0..60 {
        let Some((jtj, jtr)) = normal_equations(r, &p, deltas) else {
            break;
        };
        let mut improved = false;
        // Marquardt's scaling, floored so a parameter the residuals do not see (a zero column)
        // keeps the system invertible and is simply not moved.
        let top = (0..n).map(|k| jtj[k][k]).fold(0.0f64, f64::max);
        for _ in 0..10 {
            let mut a = jtj.clone();
            for (k, row) in a.iter_mut().enumerate() {
                row[k] += lambda * jtj[k][k].max(1e-9 * top).max(1e-300);
            }
            let Some(inv) = invert(&a) else {
                lambda *= 10.0;
                continue;
            };
            let q: Vec<f64> = (0..n)
                .map(|k| p[k] - (0..n).map(|b| inv[k][b] * jtr[b]).sum::<f64>())
                .collect();
            let cq = cost(r, &q);
            if cq < c {
                let done = c - cq <= 1e-14 * c;
                (p, c, lambda) = (q, cq, lambda / 3.0);
                improved = !done;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve fit with a known answer: both minimisers land on it, and the inverse inverts.
    #[test]
    fn fits_an_exponential_and_inverts() {
        let xs: Vec<f64> = (0..20).map(|i| i as f64 / 4.0).collect();
        let r = |p: &[f64]| -> Option<Vec<f64>> {
            Some(
                xs.iter()
                    .map(|x| 2.0 * (-0.7 * x).exp() - p[0] * (-p[1] * x).exp())
                    .collect(),
            )
        };
        let near = nelder_mead(&|p| cost(&r, p), &[1.0, 0.3], &[0.5, 0.2], 400);
        let p = levenberg_marquardt(&r, near, &[1e-6, 1e-6]);
        assert!((p[0] - 2.0).abs() < 1e-9 && (p[1] - 0.7).abs() < 1e-9, "{p:?}");
        let m = vec![vec![4.0, 1.0, 0.0], vec![1.0, 3.0, 1.0], vec![0.0, 1.0, 2.0]];
        let inv = invert(&m).unwrap();
        for (i, row) in m.iter().enumerate() {
            for j in 0..3 {
                let e: f64 = row.iter().zip(&inv).map(|(a, r)| a * r[j]).sum();
                assert!((e - f64::from(u8::from(i == j))).abs() < 1e-14);
            }
        }
        assert!(invert(&[vec![1.0, 2.0], vec![2.0, 4.0]]).is_none());
    }
}
