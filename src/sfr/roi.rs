//! The rectangle of a picture an SFR is measured in.

/// Fewest rows and columns an ROI may have.
pub const MIN_ROI: usize = 16;

/// A rectangle of a picture, pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Roi {
    /// Left column.
    pub x: usize,
    /// Top row.
    pub y: usize,
    /// Width.
    pub w: usize,
    /// Height.
    pub h: usize,
}

impl Roi {
    /// The whole of a `w × h` picture.
    pub fn whole(w: usize, h: usize) -> Roi {
        Roi { x: 0, y: 0, w, h }
    }
}
