//! The full-frame FFT engines' time constants: one for transforms that fit the cache and one for
//! those that do not, per precision, and the constant of a transform between the two sizes.

use super::model::{Constant, Costs, Precision, LARGE_TRANSFORM, SMALL_TRANSFORM};

/// Seconds per `N log₂ N` of an f64 transform of at most [`SMALL_TRANSFORM`] cells.
pub const FFT: Constant = Constant {
    key: "fft",
    shipped: 1.52e-10,
    unit: "N log2 N of an f64 transform of at most 576² cells",
};

/// Seconds per `N log₂ N` of an f64 transform of at least [`LARGE_TRANSFORM`] cells.
pub const FFT_LARGE: Constant = Constant {
    key: "fft-large",
    shipped: 1.78e-10,
    unit: "N log2 N of an f64 transform of at least 2304² cells",
};

/// Seconds per `N log₂ N` of an f32 transform of at most [`SMALL_TRANSFORM`] cells.
pub const FFT32: Constant = Constant {
    key: "fft32",
    shipped: 1.11e-10,
    unit: "N log2 N of an f32 transform of at most 576² cells",
};

/// Seconds per `N log₂ N` of an f32 transform of at least [`LARGE_TRANSFORM`] cells.
pub const FFT32_LARGE: Constant = Constant {
    key: "fft32-large",
    shipped: 9.5e-11,
    unit: "N log2 N of an f32 transform of at least 2304² cells",
};

/// Seconds per `N log₂ N` of a full-frame transform of `cells` cells in `precision`: the small
/// constant up to [`SMALL_TRANSFORM`] cells, the large one from [`LARGE_TRANSFORM`] on,
/// interpolated in `log₂ N` between. One constant cannot serve both: a 576² f64 half spectrum
/// (2.7 MB) is about a core's L2, a 1152² one several times it (`reports/convolution.md`).
pub fn full_frame(costs: &Costs, precision: Precision, cells: usize) -> f64 {
    let (small, large) = match precision {
        Precision::F64 => (costs.get(&FFT), costs.get(&FFT_LARGE)),
        Precision::F32 => (costs.get(&FFT32), costs.get(&FFT32_LARGE)),
    };
    let lg = |n: usize| (n.max(2) as f64).log2();
    let t = ((lg(cells) - lg(SMALL_TRANSFORM)) / (lg(LARGE_TRANSFORM) - lg(SMALL_TRANSFORM))).clamp(0.0, 1.0);
    small + t * (large - small)
}
