//! Bands: the planes of one picture, all of one size — R, G, B of a colour image, the one band
//! of a grey one, or R, G, B and a time or coverage band that stage 2 convolves with them.
//!
//! Every stage passes images as this one type, so a function that takes a picture knows its
//! bands agree in size without checking, and none passes three arrays where another passes a
//! list. The planes stay separate arrays (not one `Array3`): each is blurred, cropped and
//! written on its own, often in parallel, and a stack would cost a copy at every stage.
//!
//! ```
//! use blurlab::bands::Bands;
//! use ndarray::Array2;
//!
//! let rgb = Bands::new(vec![Array2::zeros((4, 6)), Array2::ones((4, 6)), Array2::zeros((4, 6))])?;
//! assert_eq!((rgb.len(), rgb.dim()), (3, (4, 6)));
//! assert_eq!(rgb[1][[2, 3]], 1.0);
//! // Bands of different sizes are refused, naming the band.
//! assert!(Bands::new(vec![Array2::zeros((4, 6)), Array2::zeros((4, 5))]).is_err());
//! # Ok::<(), blurlab::error::Error>(())
//! ```

use crate::error::{Error, Result};
use ndarray::{Array2, ArrayViewMut2};

/// One or more planes `[row, column]` of one size (see the module docs). Reading goes through
/// the slice it derefs to (`bands[k]`, `.iter()`); writing through [`Bands::band_mut`] and
/// [`Bands::bands_mut`], views that cannot change a plane's size.
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    planes: Vec<Array2<f64>>,
}

impl Bands {
    /// Bands from their planes: at least one, all of the first one's size.
    pub fn new(planes: Vec<Array2<f64>>) -> Result<Bands> {
        let first = planes
            .first()
            .ok_or_else(|| Error::invalid("image", "no bands", "at least one band"))?;
        let (h, w) = first.dim();
        for (b, plane) in planes.iter().enumerate() {
            if plane.dim() != (h, w) {
                return Err(Error::invalid(
                    format!("band[{b}]"),
                    format!("{}×{}", plane.ncols(), plane.nrows()),
                    format!("the size of band 0, {w}×{h}"),
                ));
            }
        }
        Ok(Bands { planes })
    }

    /// Bands the library built itself, whose sizes agree by construction; a disagreement is a
    /// bug in the caller, so it panics rather than returning an error no user could act on.
    pub(crate) fn of(planes: Vec<Array2<f64>>) -> Bands {
        Bands::new(planes).expect("the library's own bands agree in size")
    }

    /// `count ≥ 1` planes of zeros, `dim = (rows, columns)`.
    pub fn zeros(count: usize, dim: (usize, usize)) -> Bands {
        assert!(count > 0, "bands need at least one plane");
        Bands::of((0..count).map(|_| Array2::zeros(dim)).collect())
    }

    /// `count` planes, the `k`-th made by `plane(k)`; they must agree in size.
    pub fn from_fn(count: usize, plane: impl FnMut(usize) -> Array2<f64>) -> Result<Bands> {
        Bands::new((0..count).map(plane).collect())
    }

    /// `(rows, columns)` of every plane.
    pub fn dim(&self) -> (usize, usize) {
        self.planes[0].dim()
    }

    /// Columns of every plane.
    pub fn width(&self) -> usize {
        self.dim().1
    }

    /// Rows of every plane.
    pub fn height(&self) -> usize {
        self.dim().0
    }

    /// Each plane mapped by `f`, which must give planes of one size (a crop, a scale).
    pub fn map(&self, f: impl FnMut(&Array2<f64>) -> Array2<f64>) -> Bands {
        Bands::of(self.planes.iter().map(f).collect())
    }

    /// Band `k`, writable in place.
    pub fn band_mut(&mut self, k: usize) -> ArrayViewMut2<'_, f64> {
        self.planes[k].view_mut()
    }

    /// Every band, writable in place.
    pub fn bands_mut(&mut self) -> impl Iterator<Item = ArrayViewMut2<'_, f64>> {
        self.planes.iter_mut().map(|p| p.view_mut())
    }

    /// The planes, for code that owns them from here on.
    pub fn into_planes(self) -> Vec<Array2<f64>> {
        self.planes
    }
}

/// One plane is always bands (a grey picture, one band to convolve).
impl From<Array2<f64>> for Bands {
    fn from(plane: Array2<f64>) -> Bands {
        Bands { planes: vec![plane] }
    }
}

impl std::ops::Deref for Bands {
    type Target = [Array2<f64>];

    fn deref(&self) -> &[Array2<f64>] {
        &self.planes
    }
}

impl IntoIterator for Bands {
    type Item = Array2<f64>;
    type IntoIter = std::vec::IntoIter<Array2<f64>>;

    fn into_iter(self) -> Self::IntoIter {
        self.planes.into_iter()
    }
}

impl<'a> IntoIterator for &'a Bands {
    type Item = &'a Array2<f64>;
    type IntoIter = std::slice::Iter<'a, Array2<f64>>;

    fn into_iter(self) -> Self::IntoIter {
        self.planes.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_keep_one_size() {
        let mut b = Bands::zeros(3, (2, 5));
        b.band_mut(2)[[1, 4]] = 7.0;
        for mut v in b.bands_mut() {
            v += 1.0;
        }
        assert_eq!(b[2][[1, 4]], 8.0);
        assert_eq!(b.map(|p| p.slice(ndarray::s![.., 1..3]).to_owned()).dim(), (2, 2));
        let e = Bands::new(vec![Array2::zeros((2, 5)), Array2::zeros((3, 5))]).unwrap_err();
        assert!(e.to_string().contains("band[1]"), "{e}");
        assert!(Bands::new(vec![]).is_err());
    }
}
