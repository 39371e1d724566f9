//! The exact area of a pixel's square inside a convex region given as half-planes: the square
//! clipped by each half-plane in turn (Sutherland–Hodgman), then the shoelace formula. Written
//! here because the job is a dozen lines and the geometry crates that do it (`geo`'s boolean
//! operations) pull in far more than a square and a few lines need.

/// The points `p` with `normal · p ≥ offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// The direction the kept side lies in (need not be unit).
    pub normal: (f64, f64),
    /// `normal · p` on the boundary.
    pub offset: f64,
}

impl HalfPlane {
    /// The half-plane whose boundary passes through `point`, keeping the side `normal` points to.
    pub fn through(point: (f64, f64), normal: (f64, f64)) -> HalfPlane {
        HalfPlane {
            normal,
            offset: normal.0 * point.0 + normal.1 * point.1,
        }
    }

    fn side(&self, p: (f64, f64)) -> f64 {
        self.normal.0 * p.0 + self.normal.1 * p.1 - self.offset
    }
}

/// Area of the unit square with top-left corner `corner` inside every one of `planes`.
pub(crate) fn clipped_area(corner: (f64, f64), planes: &[HalfPlane]) -> f64 {
    let (x, y) = corner;
    let mut polygon = vec![(x, y), (x + 1.0, y), (x + 1.0, y + 1.0), (x, y + 1.0)];
    for plane in planes {
        polygon = clip(&polygon, plane);
        if polygon.len() < 3 {
            return 0.0;
        }
    }
    // Shoelace, about the corner (small coordinates, no cancellation against large ones).
    let n = polygon.len();
    let twice: f64 = (0..n)
        .map(|k| {
            let (a, b) = (polygon[k], polygon[(k + 1) % n]);
            (a.0 - x) * (b.1 - y) - (b.0 - x) * (a.1 - y)
        })
        .sum();
    (twice / 2.0).abs().min(1.0)
}

/// One Sutherland–Hodgman step: the part of convex `polygon` on the kept side of `plane`.
fn clip(polygon: &[(f64, f64)], plane: &HalfPlane) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for k in 0..polygon.len() {
        let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
        let (sa, sb) = (plane.side(a), plane.side(b));
        if sa >= 0.0 {
            out.push(a);
        }
        if (sa >= 0.0) != (sb >= 0.0) {
            let t = sa / (sa - sb);
            out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_diagonal_halves_the_square_and_a_far_plane_keeps_or_drops_it() {
        let diagonal = HalfPlane::through((0.0, 0.0), (1.0, -1.0));
        assert!((clipped_area((0.0, 0.0), &[diagonal]) - 0.5).abs() < 1e-15);
        let all = HalfPlane::through((-5.0, 0.0), (1.0, 0.0));
        let none = HalfPlane::through((5.0, 0.0), (1.0, 0.0));
        assert_eq!(clipped_area((0.0, 0.0), &[all]), 1.0);
        assert_eq!(clipped_area((0.0, 0.0), &[none]), 0.0);
        // A vertical line at x = 0.3 keeps 0.7 of the square.
        let line = HalfPlane::through((0.3, 0.0), (1.0, 0.0));
        assert!((clipped_area((0.0, 0.0), &[line]) - 0.7).abs() < 1e-15);
    }
}
