//! A figure as a list of shapes in pixel coordinates, and its two renderings: SVG text and a
//! PNG raster (tiny-skia). Every shape is drawn the same way in both (source-over blending,
//! round joins, text as the bundled font's outlines), so the two files show the same figure.

use super::text::{font, Cmd, Font};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// A colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Where a text's anchor point lies along it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

/// One shape; coordinates are pixels from the top left.
#[derive(Clone, Debug)]
pub enum Shape {
    /// An open polyline; `dash` as (on, off) lengths.
    Line { points: Vec<(f32, f32)>, color: Rgb, width: f32, dash: Option<(f32, f32)> },
    /// A filled polygon.
    Polygon { points: Vec<(f32, f32)>, color: Rgb, alpha: f32 },
    /// A filled rectangle.
    Rect { x: f32, y: f32, w: f32, h: f32, color: Rgb, alpha: f32 },
    /// One line of text with its baseline at `y`; `vertical` reads bottom to top.
    Text { x: f32, y: f32, size: f32, text: String, anchor: Anchor, vertical: bool, color: Rgb },
}

/// A white canvas of a given size and the shapes on it, in drawing order.
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub title: String,
    pub shapes: Vec<Shape>,
}

fn num(v: f32) -> String {
    let r = (v * 10.0).round() / 10.0;
    if r == r.trunc() {
        format!("{}", r as i64)
    } else {
        format!("{r:.1}")
    }
}

fn points_d(points: &[(f32, f32)]) -> String {
    let mut d = String::with_capacity(points.len() * 12);
    for (k, (x, y)) in points.iter().enumerate() {
        let _ = write!(d, "{}{} {}", if k == 0 { 'M' } else { 'L' }, num(*x), num(*y));
    }
    d
}

/// The text's origin (pen start on the baseline), its width and its glyphs.
fn text_start(f: &Font, text: &str, size: f32, anchor: Anchor) -> (Vec<super::text::Placed>, f32) {
    let (placed, advance) = f.layout(text);
    let width = advance * size / f.units_per_em;
    let shift = match anchor {
        Anchor::Start => 0.0,
        Anchor::Middle => -width / 2.0,
        Anchor::End => -width,
    };
    (placed, shift)
}

/// A hash of the title: glyph ids of several SVGs inlined in one page must not collide.
fn id_prefix(title: &str) -> String {
    let mut h: u32 = 0x811c_9dc5;
    for b in title.bytes() {
        h = (h ^ u32::from(b)).wrapping_mul(0x0100_0193);
    }
    format!("g{h:08x}")
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

impl Canvas {
    /// The SVG document.
    pub fn svg(&self) -> Result<String, String> {
        let f = font()?;
        let prefix = id_prefix(&self.title);
        let mut used = BTreeSet::new();
        let mut body = String::new();
        for s in &self.shapes {
            match s {
                Shape::Line { points, color, width, dash } => {
                    let dash =
                        dash.map(|(a, b)| format!(" stroke-dasharray=\"{} {}\"", num(a), num(b))).unwrap_or_default();
                    let _ = writeln!(
                        body,
                        "<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"butt\"{dash}/>",
                        points_d(points),
                        color.hex(),
                        num(*width)
                    );
                }
                Shape::Polygon { points, color, alpha } => {
                    let _ = writeln!(
                        body,
                        "<path d=\"{}Z\" fill=\"{}\" fill-opacity=\"{alpha:.3}\"/>",
                        points_d(points),
                        color.hex()
                    );
                }
                Shape::Rect { x, y, w, h, color, alpha } => {
                    let _ = writeln!(
                        body,
                        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\" fill-opacity=\"{alpha:.3}\"/>",
                        num(*x),
                        num(*y),
                        num(*w),
                        num(*h),
                        color.hex()
                    );
                }
                Shape::Text { x, y, size, text, anchor, vertical, color } => {
                    let (placed, shift) = text_start(f, text, *size, *anchor);
                    let scale = size / f.units_per_em;
                    let rotate = if *vertical { " rotate(-90)" } else { "" };
                    let _ = write!(
                        body,
                        "<g fill=\"{}\" aria-label=\"{}\" transform=\"translate({} {}){rotate} translate({} 0) scale({scale:.6})\">",
                        color.hex(),
                        esc(text),
                        num(*x),
                        num(*y),
                        num(shift)
                    );
                    for p in placed.iter().filter(|p| !f.outline(p.glyph).is_empty()) {
                        used.insert(p.glyph);
                        let _ = write!(body, "<use href=\"#{prefix}-{}\" x=\"{}\"/>", p.glyph, p.x.round() as i64);
                    }
                    body.push_str("</g>\n");
                }
            }
        }
        let mut defs = String::from("<defs>");
        for g in used {
            let _ = write!(defs, "<path id=\"{prefix}-{g}\" d=\"");
            for c in f.outline(g) {
                // font units, y flipped to point down
                let _ = match c {
                    Cmd::Move(x, y) => write!(defs, "M{x} {}", -y),
                    Cmd::Line(x, y) => write!(defs, "L{x} {}", -y),
                    Cmd::Quad(x1, y1, x, y) => write!(defs, "Q{x1} {} {x} {}", -y1, -y),
                    Cmd::Cubic(x1, y1, x2, y2, x, y) => write!(defs, "C{x1} {} {x2} {} {x} {}", -y1, -y2, -y),
                    Cmd::Close => write!(defs, "Z"),
                };
            }
            defs.push_str("\"/>");
        }
        defs.push_str("</defs>\n");
        Ok(format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" role=\"img\" aria-label=\"{t}\">\n<title>{t}</title>\n{defs}<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{body}</svg>\n",
            w = self.width,
            h = self.height,
            t = esc(&self.title)
        ))
    }

    /// The PNG file's bytes.
    pub fn png(&self) -> Result<Vec<u8>, String> {
        use tiny_skia::{FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};
        let f = font()?;
        let mut pixmap = Pixmap::new(self.width, self.height)
            .ok_or_else(|| format!("a {}×{} image cannot be made", self.width, self.height))?;
        pixmap.fill(tiny_skia::Color::WHITE);
        let paint = |color: Rgb, alpha: f32| {
            let mut p = Paint::default();
            p.set_color_rgba8(color.0, color.1, color.2, (alpha.clamp(0.0, 1.0) * 255.0).round() as u8);
            p.anti_alias = true;
            p
        };
        let polyline = |points: &[(f32, f32)], close: bool| {
            let mut pb = PathBuilder::new();
            for (k, (x, y)) in points.iter().enumerate() {
                if k == 0 {
                    pb.move_to(*x, *y);
                } else {
                    pb.line_to(*x, *y);
                }
            }
            if close {
                pb.close();
            }
            pb.finish()
        };
        let mut glyphs: std::collections::HashMap<u16, Option<tiny_skia::Path>> = std::collections::HashMap::new();
        for s in &self.shapes {
            match s {
                Shape::Line { points, color, width, dash } => {
                    if let Some(path) = polyline(points, false) {
                        let stroke = Stroke {
                            width: *width,
                            line_join: LineJoin::Round,
                            line_cap: LineCap::Butt,
                            dash: dash.and_then(|(a, b)| StrokeDash::new(vec![a, b], 0.0)),
                            ..Stroke::default()
                        };
                        pixmap.stroke_path(&path, &paint(*color, 1.0), &stroke, Transform::identity(), None);
                    }
                }
                Shape::Polygon { points, color, alpha } => {
                    if let Some(path) = polyline(points, true) {
                        pixmap.fill_path(&path, &paint(*color, *alpha), FillRule::Winding, Transform::identity(), None);
                    }
                }
                Shape::Rect { x, y, w, h, color, alpha } => {
                    if let Some(r) = Rect::from_xywh(*x, *y, *w, *h) {
                        pixmap.fill_rect(r, &paint(*color, *alpha), Transform::identity(), None);
                    }
                }
                Shape::Text { x, y, size, text, anchor, vertical, color } => {
                    let (placed, shift) = text_start(f, text, *size, *anchor);
                    let scale = size / f.units_per_em;
                    let mut base = Transform::from_translate(*x, *y);
                    if *vertical {
                        base = base.pre_concat(Transform::from_rotate(-90.0));
                    }
                    base = base.pre_translate(shift, 0.0).pre_scale(scale, scale);
                    let p = paint(*color, 1.0);
                    for g in &placed {
                        let path = glyphs.entry(g.glyph).or_insert_with(|| {
                            let mut pb = PathBuilder::new();
                            for c in f.outline(g.glyph) {
                                match c {
                                    Cmd::Move(x, y) => pb.move_to(x, -y),
                                    Cmd::Line(x, y) => pb.line_to(x, -y),
                                    Cmd::Quad(x1, y1, x, y) => pb.quad_to(x1, -y1, x, -y),
                                    Cmd::Cubic(x1, y1, x2, y2, x, y) => pb.cubic_to(x1, -y1, x2, -y2, x, -y),
                                    Cmd::Close => pb.close(),
                                }
                            }
                            pb.finish()
                        });
                        if let Some(path) = path {
                            let t = base.pre_translate(g.x.round(), 0.0);
                            pixmap.fill_path(path, &p, FillRule::Winding, t, None);
                        }
                    }
                }
            }
        }
        pixmap.encode_png().map_err(|e| format!("PNG encoding: {e}"))
    }
}
