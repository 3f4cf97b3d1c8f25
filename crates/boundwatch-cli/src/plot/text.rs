//! Text of the figures: the bundled font (Ubuntu Light from `epaint_default_fonts`), glyph
//! advances and kerning for measuring and placing, glyph outlines for drawing.
//!
//! Both formats draw text as the font's glyph outlines (the SVG as paths, the PNG filled by
//! the rasteriser), so a figure looks the same in a browser and in the PNG file and neither
//! needs a system font.

use std::sync::OnceLock;
use ttf_parser::{Face, GlyphId, OutlineBuilder};

/// The bundled font, parsed once.
pub struct Font {
    face: Face<'static>,
    /// Font units per em: a glyph of size `s` pixels is the outline scaled by `s / units_per_em`.
    pub units_per_em: f32,
}

/// One drawing command of a glyph outline, in font units with y pointing up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cmd {
    Move(f32, f32),
    Line(f32, f32),
    Quad(f32, f32, f32, f32),
    Cubic(f32, f32, f32, f32, f32, f32),
    Close,
}

/// A glyph placed on a line of text: its id and the pen position in font units.
#[derive(Clone, Copy, Debug)]
pub struct Placed {
    pub glyph: u16,
    pub x: f32,
}

struct Collect(Vec<Cmd>);

impl OutlineBuilder for Collect {
    fn move_to(&mut self, x: f32, y: f32) {
        self.0.push(Cmd::Move(x, y));
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.0.push(Cmd::Line(x, y));
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        self.0.push(Cmd::Quad(x1, y1, x, y));
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        self.0.push(Cmd::Cubic(x1, y1, x2, y2, x, y));
    }
    fn close(&mut self) {
        self.0.push(Cmd::Close);
    }
}

static FONT: OnceLock<Result<Font, String>> = OnceLock::new();

/// The bundled font, or why it could not be read.
pub fn font() -> Result<&'static Font, String> {
    FONT.get_or_init(|| {
        let face = Face::parse(epaint_default_fonts::UBUNTU_LIGHT, 0)
            .map_err(|e| format!("the bundled font (Ubuntu Light) cannot be read: {e}"))?;
        let units_per_em = f32::from(face.units_per_em().max(1));
        Ok(Font { face, units_per_em })
    })
    .as_ref()
    .map_err(Clone::clone)
}

impl Font {
    /// The glyph of `c`, or the font's missing-glyph box (id 0) when it has none.
    pub fn glyph(&self, c: char) -> GlyphId {
        self.face.glyph_index(c).unwrap_or(GlyphId(0))
    }

    /// Whether the font has a glyph for `c`.
    #[cfg(test)]
    pub fn has(&self, c: char) -> bool {
        self.face.glyph_index(c).is_some()
    }

    fn kerning(&self, left: GlyphId, right: GlyphId) -> f32 {
        let Some(kern) = self.face.tables().kern else { return 0.0 };
        kern.subtables
            .into_iter()
            .filter(|s| s.horizontal && !s.variable && !s.has_cross_stream)
            .find_map(|s| s.glyphs_kerning(left, right))
            .map_or(0.0, f32::from)
    }

    /// Lays out one line: each glyph at its pen position (advance plus kerning), and the
    /// line's total advance, in font units.
    pub fn layout(&self, text: &str) -> (Vec<Placed>, f32) {
        let mut placed = Vec::with_capacity(text.len());
        let mut pen = 0.0f32;
        let mut previous: Option<GlyphId> = None;
        for c in text.chars() {
            let g = self.glyph(c);
            if let Some(p) = previous {
                pen += self.kerning(p, g);
            }
            placed.push(Placed { glyph: g.0, x: pen });
            pen += f32::from(self.face.glyph_hor_advance(g).unwrap_or(0));
            previous = Some(g);
        }
        (placed, pen)
    }

    /// The width in pixels of `text` at `size` pixels per em.
    pub fn width(&self, text: &str, size: f32) -> f32 {
        self.layout(text).1 * size / self.units_per_em
    }

    /// The outline of a glyph in font units (y up); empty for a blank glyph such as a space.
    pub fn outline(&self, glyph: u16) -> Vec<Cmd> {
        let mut collect = Collect(Vec::new());
        let _ = self.face.outline_glyph(GlyphId(glyph), &mut collect);
        collect.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_font_has_every_character_the_figures_use() {
        let f = font().expect("bundled font");
        for c in "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 ()[]=+−-_.,;:'/²±≤∞ρ".chars()
        {
            assert!(f.has(c), "no glyph for {c:?}");
        }
    }

    #[test]
    fn text_advances_and_a_letter_has_an_outline() {
        let f = font().expect("bundled font");
        let (placed, width) = f.layout("p_l");
        assert_eq!(placed.len(), 3);
        assert!(placed.windows(2).all(|w| w[1].x > w[0].x), "{placed:?}");
        assert!(width > placed[2].x);
        // "m o" is wider than "mo" by about a space, not by a glyph
        let gap = f.width("m o", 13.0) - f.width("mo", 13.0);
        assert!(gap > 1.0 && gap < 6.0, "{gap}");
        assert!(f.outline(f.glyph('o').0).iter().filter(|c| matches!(c, Cmd::Move(..))).count() == 2);
        assert!(f.outline(f.glyph(' ').0).is_empty());
    }
}
