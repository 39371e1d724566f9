//! Text in SVG figures as the embedded font's outlines: a backend that wraps plotters' SVG
//! backend and, instead of `<text>` elements (which a viewer sets in whatever sans-serif it has,
//! so that legends sized for Noto Sans overflowed), draws each glyph once into `<defs>` and
//! places it with `<use>`. The figure then looks the same in every viewer. Written by hand: no
//! maintained crate converts plotters' text to paths, and the outline walk is a few lines.

use ab_glyph::{Font, FontRef, OutlineCurve, ScaleFont};
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, IntoDrawingArea, SVGBackend};
use plotters::style::FontTransform;
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::rc::Rc;

/// The glyphs a figure used and where: inserted into the finished document by
/// [`SvgText::insert_into`].
#[derive(Default)]
pub(crate) struct SvgText {
    /// Each glyph's outline in font units (y up), by glyph id.
    defs: BTreeMap<u16, String>,
    /// The `<use>` elements that place them.
    uses: String,
}

impl SvgText {
    /// Puts the glyph definitions and their uses at the end of `svg` (inside its root element).
    pub(crate) fn insert_into(&self, svg: &mut String) {
        let mut block = String::from("<defs>\n");
        for (id, d) in &self.defs {
            let _ = writeln!(block, "<path id=\"g{id}\" d=\"{d}\"/>");
        }
        block.push_str("</defs>\n");
        block.push_str(&self.uses);
        match svg.rfind("</svg>") {
            Some(at) => svg.insert_str(at, &block),
            None => svg.push_str(&block),
        }
    }
}

/// An SVG backend whose text becomes glyph outlines (see the module's note).
pub(crate) struct SvgGlyphs<B> {
    inner: B,
    font: FontRef<'static>,
    text: Rc<RefCell<SvgText>>,
}

impl<B: DrawingBackend> SvgGlyphs<B> {
    /// Wraps `inner`; the glyphs drawn are collected in `text`.
    pub(crate) fn new(inner: B, text: Rc<RefCell<SvgText>>) -> Option<Self> {
        let font = FontRef::try_from_slice(notosans::REGULAR_TTF).ok()?;
        Some(SvgGlyphs { inner, font, text })
    }

    /// The path data of glyph `id` in font units, y up.
    fn outline(&self, id: ab_glyph::GlyphId) -> String {
        let mut d = String::new();
        let Some(outline) = self.font.outline(id) else { return d };
        let mut end: Option<ab_glyph::Point> = None;
        for curve in &outline.curves {
            let start = match curve {
                OutlineCurve::Line(a, _) | OutlineCurve::Quad(a, _, _) | OutlineCurve::Cubic(a, _, _, _) => *a,
            };
            if end != Some(start) {
                if end.is_some() {
                    d.push('Z');
                }
                let _ = write!(d, "M{} {}", start.x, start.y);
            }
            end = Some(match curve {
                OutlineCurve::Line(_, b) => {
                    let _ = write!(d, "L{} {}", b.x, b.y);
                    *b
                }
                OutlineCurve::Quad(_, c, b) => {
                    let _ = write!(d, "Q{} {} {} {}", c.x, c.y, b.x, b.y);
                    *b
                }
                OutlineCurve::Cubic(_, c1, c2, b) => {
                    let _ = write!(d, "C{} {} {} {} {} {}", c1.x, c1.y, c2.x, c2.y, b.x, b.y);
                    *b
                }
            });
        }
        if end.is_some() {
            d.push('Z');
        }
        d
    }
}

impl<B: DrawingBackend> DrawingBackend for SvgGlyphs<B> {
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

    /// Anchored as the bitmap figures' text (`text::Glyphs`): the layout box plotters computes
    /// from the same font, the pen advanced by each glyph's advance and kerning, the baseline at
    /// half the size from the box's top.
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
        let (dx, dy) = super::text::anchor_offset(text, style)?;
        let size = style.size() as f32;
        let scaled = self.font.as_scaled(size);
        let (sx, sy) = (scaled.h_scale_factor(), scaled.v_scale_factor());
        // Screen coordinates (y down): a quarter turn clockwise takes (x, y) to (−y, x).
        let degrees: u32 = match style.transform() {
            FontTransform::Rotate90 => 90,
            FontTransform::Rotate180 => 180,
            FontTransform::Rotate270 => 270,
            _ => 0,
        };
        let rotate = |x: f32, y: f32| match degrees {
            90 => (-y, x),
            180 => (-x, -y),
            270 => (y, -x),
            _ => (x, y),
        };
        let fill = format!("#{:02x}{:02x}{:02x}", colour.rgb.0, colour.rgb.1, colour.rgb.2);
        let mut caret = 0.0f32;
        let mut previous = None;
        let mut out = self.text.borrow_mut();
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                caret += scaled.kern(p, id);
            }
            previous = Some(id);
            if let std::collections::btree_map::Entry::Vacant(slot) = out.defs.entry(id.0) {
                slot.insert(self.outline(id));
            }
            let (ox, oy) = rotate(caret + dx as f32, size / 2.0 + dy as f32);
            let _ = writeln!(
                out.uses,
                "<use href=\"#g{}\" fill=\"{fill}\" fill-opacity=\"{}\" transform=\"translate({:.2} {:.2}) rotate({degrees}) scale({sx} {})\"/>",
                id.0,
                colour.alpha,
                pos.0 as f32 + ox,
                pos.1 as f32 + oy,
                -sy
            );
            caret += scaled.h_advance(id);
        }
        Ok(())
    }
}

/// An SVG document of `size` drawn by `draw`, its text as glyph outlines.
pub(crate) fn svg_document(
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<SvgGlyphs<SVGBackend<'_>>, Shift>) -> std::result::Result<(), String>,
) -> blurlab::error::Result<String> {
    let unsupported = |m: String| blurlab::Error::Unsupported(m);
    super::register_font();
    let mut s = String::new();
    let glyphs = Rc::new(RefCell::new(SvgText::default()));
    {
        let backend = SvgGlyphs::new(SVGBackend::with_string(&mut s, size), glyphs.clone())
            .ok_or_else(|| unsupported("the embedded font does not parse".into()))?;
        draw(backend.into_drawing_area()).map_err(|e| unsupported(format!("plotting failed: {e:?}")))?;
    }
    glyphs.borrow().insert_into(&mut s);
    Ok(s)
}
