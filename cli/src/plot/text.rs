//! Text that keeps its glyph spacing: a drawing backend that wraps another and draws text itself.
//!
//! plotters 0.3.7's `ab_glyph` text path places each glyph's bitmap at the pen position without
//! its left side bearing, so narrow glyphs sit at the left of their advance and words read
//! "ana l ytic". This wrapper draws every glyph where the font puts it (pen position, kerning and
//! bearing, at sub-pixel precision) and hands all other drawing to the wrapped backend. Written
//! by hand because the fix is a few lines and no maintained crate offers a plotters text backend.

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind};

/// A backend whose text is drawn with correct glyph positions (see the module's note).
pub(crate) struct Glyphs<B> {
    inner: B,
    font: FontRef<'static>,
}

impl<B: DrawingBackend> Glyphs<B> {
    /// Wraps `inner`, drawing text with the embedded Noto Sans.
    pub(crate) fn new(inner: B) -> Option<Self> {
        let font = FontRef::try_from_slice(notosans::REGULAR_TTF).ok()?;
        Some(Glyphs { inner, font })
    }

    /// The coverage of `text` at `size` pixels: `(x, y, coverage)` in a box whose top-left is
    /// the origin and whose baseline is at `size / 2` (plotters' own convention, so layout that
    /// plotters computes from its text estimate stays where it was).
    fn coverage(&self, text: &str, size: f64) -> Vec<(i32, i32, f32)> {
        let font = self.font.as_scaled(size as f32);
        let baseline = size as f32 / 2.0;
        let mut caret = 0.0f32;
        let mut previous = None;
        let mut out = vec![];
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = previous {
                caret += font.kern(p, id);
            }
            previous = Some(id);
            let glyph = id.with_scale_and_position(size as f32, point(caret, baseline));
            if let Some(outline) = font.outline_glyph(glyph) {
                let bounds = outline.px_bounds();
                let (x0, y0) = (bounds.min.x as i32, bounds.min.y as i32);
                outline.draw(|x, y, a| out.push((x0 + x as i32, y0 + y as i32, a)));
            }
            caret += font.h_advance(id);
        }
        out
    }
}

impl<B: DrawingBackend> DrawingBackend for Glyphs<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    /// Anchors and rotates as plotters' default does, with glyphs from [`Glyphs::coverage`].
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        let (dx, dy) = anchor_offset(text, style)?;
        let transform = style.transform();
        for (x, y, a) in self.coverage(text, style.size()) {
            let (x, y) = transform.transform(x + dx, y + dy);
            let c = BackendColor {
                alpha: colour.alpha * a as f64,
                rgb: colour.rgb,
            };
            self.inner.draw_pixel((pos.0 + x, pos.1 + y), c)?;
        }
        Ok(())
    }
}

/// Where the top-left of `text`'s layout box goes relative to the anchor point, as plotters'
/// own text drawing places it (its anchor and its layout box from the same font); shared by the
/// bitmap and the SVG text backends.
pub(super) fn anchor_offset<S: BackendTextStyle, E: std::error::Error + Send + Sync>(
    text: &str,
    style: &S,
) -> Result<(i32, i32), DrawingErrorKind<E>> {
    let ((min_x, min_y), (max_x, max_y)) = style
        .layout_box(text)
        .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
    let (width, height) = (max_x - min_x, max_y - min_y);
    let dx = match style.anchor().h_pos {
        HPos::Left => 0,
        HPos::Right => -width,
        HPos::Center => -width / 2,
    };
    let dy = match style.anchor().v_pos {
        VPos::Top => 0,
        VPos::Center => -height / 2,
        VPos::Bottom => -height,
    };
    Ok((dx - min_x, dy - min_y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::BitMapBackend;

    /// The ink of each glyph starts where the font puts it: pen position plus left side bearing
    /// (the part plotters drops), to the pixel the rasteriser rounds to.
    #[test]
    fn glyphs_start_at_pen_plus_bearing() {
        let mut buf = vec![0u8; 3 * 8 * 8];
        let g = Glyphs::new(BitMapBackend::with_buffer(&mut buf, (8, 8))).unwrap();
        let size = 40.0;
        let font = g.font.as_scaled(size as f32);
        let (a, l) = (font.glyph_id('a'), font.glyph_id('l'));
        let pen = font.h_advance(a) + font.kern(a, l);
        let expected = (pen + font.h_side_bearing(l)).floor() as i32;
        let alone_a = g.coverage("a", size);
        let a_right = alone_a.iter().map(|p| p.0).max().unwrap();
        let l_left = g
            .coverage("al", size)
            .iter()
            .filter(|p| p.0 > a_right && p.2 > 0.0)
            .map(|p| p.0)
            .min()
            .unwrap();
        assert!(
            (l_left - expected).abs() <= 1,
            "`l` ink at {l_left}, font says {expected}"
        );
        // Without the bearing the ink would start at the pen: the test tells the two apart.
        assert!(font.h_side_bearing(l) >= 2.0, "the case needs a visible bearing");
    }
}
