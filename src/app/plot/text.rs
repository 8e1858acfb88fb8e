//! Text: glyph metrics, kerning and outlines from [`ab_glyph`], glyphs placed one by one here.
//!
//! The font is the bundled DejaVu Sans (`assets/fonts/DejaVuSans.ttf`, licence in
//! `assets/fonts/LICENSE-DejaVu.txt`), read by ab_glyph from the bytes compiled into the crate, so no
//! system font library is needed.
//!
//! Why glyphs are placed here and not by plotters: plotters 0.3.7's ab_glyph text path starts every
//! glyph's ink at its pen position, dropping the glyph's left side bearing, which spaces letters
//! unevenly ("Relat ive"). Here each glyph's pen position is the sum of the advance widths before it
//! plus the pair kerning, and its outline is rasterised by ab_glyph at that (sub-pixel) position, so
//! the side bearings are kept. The baseline is snapped to a whole pixel row (column for vertical
//! text), which keeps horizontal strokes sharp.
//!
//! Kerning is what ab_glyph's `kern` gives: the pairs of the font's legacy `kern` table. ab_glyph
//! does not read the OpenType `GPOS` table, so pairs kerned only there (DejaVu Sans has both tables)
//! are set without kerning; no text shaping (ligatures, contextual forms) is done either, which plain
//! Latin labels do not need.

use ab_glyph::{point, Font, FontRef, GlyphId, PxScale};
use plotters::style::FontStyle;
use std::sync::OnceLock;

use super::raster::{Coverage, Pt};
use super::PlotError;

/// The bundled DejaVu Sans font (see `assets/fonts/LICENSE-DejaVu.txt`).
pub(super) static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Font family name under which the bundled font is registered with plotters (whose mesh is drawn
/// with empty labels, but still looks the label font up).
const FONT_FAMILY: &str = "sans-serif";

/// The bundled font with the metrics the layout needs.
pub(super) struct TextFont {
    font: FontRef<'static>,
    /// Height of capitals (the top of "H") above the baseline, font units.
    cap_height: f64,
}

/// Horizontal placement of a text run relative to its anchor (along the run for vertical text).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum HAlign {
    Left,
    Center,
    Right,
}

/// Placement across a text run: the top of capitals, the middle of capitals (which centres digits
/// and most words visually), or the bottom of descenders at the anchor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum VAlign {
    CapTop,
    CapMiddle,
    Bottom,
}

/// How to draw one text run (always black).
#[derive(Clone, Copy, Debug)]
pub(super) struct TextSpec {
    /// Font size in px (ab_glyph's scale: ascender minus descender).
    pub size: f64,
    pub h: HAlign,
    pub v: VAlign,
    /// Rotated to read upwards (for a y-axis description); `v` then places the run horizontally,
    /// with the tops of the letters towards smaller x.
    pub vertical: bool,
}

impl TextSpec {
    /// Horizontal text of `size` px.
    pub fn new(size: f64, h: HAlign, v: VAlign) -> Self {
        TextSpec {
            size,
            h,
            v,
            vertical: false,
        }
    }
}

impl TextFont {
    fn load() -> Result<TextFont, String> {
        let font = FontRef::try_from_slice(FONT_BYTES)
            .map_err(|e| format!("the bundled DejaVu Sans font could not be read: {e}"))?;
        // Outline bounds are in font units with `min.y` the top of the ink.
        let cap_height = font
            .outline(font.glyph_id('H'))
            .map(|o| f64::from(o.bounds.min.y))
            .ok_or("the bundled font has no outline for 'H'")?;
        Ok(TextFont { font, cap_height })
    }

    /// Pixels per font unit at `size` px.
    fn scale(&self, size: f64) -> f64 {
        size / f64::from(self.font.height_unscaled())
    }

    /// The glyphs of `text` with their pen positions along the run (px from its start) at `size`
    /// px, and the run's advance width: advances plus pair kerning.
    fn layout(&self, text: &str, size: f64) -> (Vec<(GlyphId, f64, bool)>, f64) {
        let s = self.scale(size);
        let mut pen = 0.0;
        let mut prev: Option<GlyphId> = None;
        let mut glyphs = Vec::with_capacity(text.len());
        for c in text.chars() {
            let g = self.font.glyph_id(c);
            if let Some(p) = prev {
                pen += f64::from(self.font.kern_unscaled(p, g)) * s;
            }
            glyphs.push((g, pen, c.is_whitespace()));
            pen += f64::from(self.font.h_advance_unscaled(g)) * s;
            prev = Some(g);
        }
        (glyphs, pen)
    }

    /// Advance width of `text` at `size` px.
    pub fn width(&self, text: &str, size: f64) -> f64 {
        self.layout(text, size).1
    }

    /// The widest of `texts` at `size` px.
    pub fn max_width(&self, texts: &[String], size: f64) -> f64 {
        texts
            .iter()
            .map(|t| self.width(t, size))
            .fold(0.0, f64::max)
    }

    /// Height of capitals and digits at `size` px.
    pub fn cap(&self, size: f64) -> f64 {
        self.cap_height * self.scale(size)
    }

    /// Depth of descenders below the baseline at `size` px.
    pub fn descent(&self, size: f64) -> f64 {
        -f64::from(self.font.descent_unscaled()) * self.scale(size)
    }

    /// Height of a line of text (capitals plus descenders) at `size` px.
    pub fn line_height(&self, size: f64) -> f64 {
        self.cap(size) + self.descent(size)
    }

    /// Adds the coverage of `text` at `anchor` (pixel coordinates of `layer`, pixel `(i, j)` centred
    /// at `(i, j)`) to `layer`.
    pub fn rasterise(&self, layer: &mut Coverage, text: &str, anchor: Pt, spec: TextSpec) {
        let size = spec.size;
        let (glyphs, width) = self.layout(text, size);
        let start = match spec.h {
            HAlign::Left => 0.0,
            HAlign::Center => -0.5 * width,
            HAlign::Right => -width,
        };
        // From the anchor to the baseline, across the run (downwards for horizontal text).
        let across = match spec.v {
            VAlign::CapTop => self.cap(size),
            VAlign::CapMiddle => 0.5 * self.cap(size),
            VAlign::Bottom => -self.descent(size),
        };
        let scale = PxScale::from(size as f32);
        for (id, pen, blank) in glyphs {
            if blank {
                continue;
            }
            let along = start + pen;
            // ab_glyph's pixel (c, r) covers [c, c + 1] x [r, r + 1] of its coordinates; the
            // offsets of 0.5 make those cells this layer's pixels.
            let position = if spec.vertical {
                // Text coordinates (u along the run, v across it) = (0.5 - y, x + 0.5).
                let base_x = (anchor.0 + across).round();
                point((0.5 - (anchor.1 - along)) as f32, (base_x + 0.5) as f32)
            } else {
                let base_y = (anchor.1 + across).round();
                point((anchor.0 + along + 0.5) as f32, (base_y + 0.5) as f32)
            };
            let Some(outlined) = self
                .font
                .outline_glyph(id.with_scale_and_position(scale, position))
            else {
                continue;
            };
            let min = outlined.px_bounds().min;
            let (c0, r0) = (min.x as i64, min.y as i64);
            outlined.draw(|c, r, cov| {
                let (u, v) = (c0 + i64::from(c), r0 + i64::from(r));
                let (i, j) = if spec.vertical { (v, -u) } else { (u, v) };
                layer.put(i, j, cov.min(1.0));
            });
        }
    }
}

/// The bundled font, read once per process; the first call also registers it with plotters.
pub(super) fn font() -> Result<&'static TextFont, PlotError> {
    static FONT: OnceLock<Result<TextFont, String>> = OnceLock::new();
    FONT.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "plotters could not register the bundled DejaVu Sans font".to_string())?;
        TextFont::load()
    })
    .as_ref()
    .map_err(|e| PlotError::Backend(e.clone()))
}
