//! 3-D vectors and rigid transforms: the only geometry the scene, the renderer and stage 2
//! share. Plain `[f64; 3]` arrays (no SIMD type), so scene files, samples and tests read the
//! same numbers the tracer uses, and every operation rounds exactly as written.

/// A 3-vector (a point or a direction) in scene units.
pub type V3 = [f64; 3];

/// `a + b`.
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s a`.
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Component-wise product (colours).
pub fn mul(a: V3, b: V3) -> V3 {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

/// Dot product.
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean norm.
pub fn norm(a: V3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// `a / |a|`.
pub fn normalise(a: V3) -> V3 {
    scale(a, 1.0 / norm(a))
}

/// A rigid transform `x ↦ R x + d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    /// Rotation (orthonormal rows).
    pub r: [[f64; 3]; 3],
    /// Translation.
    pub d: V3,
}

impl Rigid {
    /// The identity.
    pub const IDENTITY: Rigid = Rigid {
        r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        d: [0.0; 3],
    };

    /// A pure translation by `d`.
    pub fn translation(d: V3) -> Rigid {
        Rigid { d, ..Rigid::IDENTITY }
    }

    /// Rotation by `degrees` (right-handed) about the line through `centre` along `axis`
    /// (non-zero), by Rodrigues' formula `R = cos θ I + sin θ [k]× + (1 − cos θ) k kᵀ`.
    pub fn rotation(axis: V3, centre: V3, degrees: f64) -> Rigid {
        let n = norm(axis);
        let k = axis.map(|x| x / n);
        let th = degrees.to_radians();
        let (c, s) = (th.cos(), th.sin());
        let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
        let r = [0, 1, 2]
            .map(|i| [0, 1, 2].map(|j| (if i == j { c } else { 0.0 }) + s * kx[i][j] + (1.0 - c) * k[i] * k[j]));
        let rc = Rigid { r, d: [0.0; 3] }.rotate(centre);
        Rigid {
            r,
            d: [centre[0] - rc[0], centre[1] - rc[1], centre[2] - rc[2]],
        }
    }

    /// `R x + d`.
    pub fn apply(&self, x: V3) -> V3 {
        let r = self.rotate(x);
        [r[0] + self.d[0], r[1] + self.d[1], r[2] + self.d[2]]
    }

    /// The inverse, `Rᵀ (x − d)`: a world point in the transform's own (body) frame.
    pub fn to_local(&self, x: V3) -> V3 {
        self.unrotate(sub(x, self.d))
    }

    /// `R x`.
    pub(crate) fn rotate(&self, x: V3) -> V3 {
        let m = &self.r;
        [0, 1, 2].map(|i| m[i][0] * x[0] + m[i][1] * x[1] + m[i][2] * x[2])
    }

    /// `Rᵀ x` (the inverse rotation).
    pub(crate) fn unrotate(&self, x: V3) -> V3 {
        let m = &self.r;
        [0, 1, 2].map(|i| m[0][i] * x[0] + m[1][i] * x[1] + m[2][i] * x[2])
    }

    /// `self ∘ other`: `other` first.
    pub fn after(&self, other: &Rigid) -> Rigid {
        let a = &self.r;
        let b = &other.r;
        let r = [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j]));
        let d = self.apply(other.d);
        Rigid { r, d }
    }
}

/// RMS over the three components (over R, G, B for a colour).
pub fn rms(v: V3) -> f64 {
    ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) / 3.0).sqrt()
}
