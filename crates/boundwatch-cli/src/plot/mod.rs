//! Figures: panels of time series, laid out once as shapes (`canvas`) and written as SVG
//! (inline in the report) and PNG from those same shapes. Text is drawn as the bundled font's
//! outlines in both formats (`text`), so no system font is needed and a browser shows what the
//! PNG shows. Legends sit below each plot, never over the data; tick labels have round steps
//! and as many digits as the step needs (`ticks`).

mod canvas;
mod text;
mod ticks;

pub use canvas::Rgb;
use canvas::{Anchor, Canvas, Shape};
use std::path::Path;

/// One curve or band of a panel.
pub enum Series {
    /// A line, e.g. the true state.
    Line { name: String, values: Vec<f64>, color: Rgb, width: u32 },
    /// A filled band between two curves with its edges drawn, e.g. an interval.
    Band { name: String, lower: Vec<f64>, upper: Vec<f64>, color: Rgb, fill: f64 },
    /// Vertical lines across the plot at given times, e.g. alerts or a collision.
    Events { name: String, times: Vec<f64>, color: Rgb },
    /// Short ticks along the top edge at given times, for events that can come at every
    /// sample (e.g. fault detections): a dense run reads as a bar, and the data stays visible.
    Marks { name: String, times: Vec<f64>, color: Rgb },
    /// Shaded time spans (start, end), e.g. an excluded sensor or the shield's interventions;
    /// list it first so that it lies behind the curves.
    Spans { name: String, spans: Vec<(f64, f64)>, color: Rgb },
    /// A dashed horizontal line at a constant value, e.g. a safety threshold.
    Threshold { name: String, value: f64, color: Rgb },
    /// A thin dashed curve, e.g. a computed bound drawn over the curves it bounds.
    Dashed { name: String, values: Vec<f64>, color: Rgb },
}

/// The spans where `flags` is true, as (first time, time after the last) with `dt` the
/// sampling period.
pub fn spans(time: &[f64], flags: impl IntoIterator<Item = bool>, dt: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<f64> = None;
    for (t, f) in time.iter().zip(flags) {
        match (f, open) {
            (true, None) => open = Some(*t),
            (false, Some(start)) => {
                out.push((start, *t));
                open = None;
            }
            _ => {}
        }
    }
    if let (Some(start), Some(last)) = (open, time.last()) {
        out.push((start, last + dt));
    }
    out
}

/// One panel: a shared time axis and a y-axis label with units.
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub time: Vec<f64>,
    pub series: Vec<Series>,
    /// Fix the y-range instead of fitting it to the data.
    pub y_range: Option<(f64, f64)>,
}

/// A figure: panels stacked vertically.
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
}

/// Column `i` of a series of rows (one row per time step): the values to plot for one channel.
pub fn column<R: AsRef<[f64]>>(rows: &[R], i: usize) -> Vec<f64> {
    rows.iter().map(|r| r.as_ref()[i]).collect()
}

pub const TRUTH: Rgb = Rgb(20, 20, 20);
pub const OBSERVER: Rgb = Rgb(31, 119, 180);
pub const COMPARISON: Rgb = Rgb(230, 120, 20);
pub const ALERT: Rgb = Rgb(200, 30, 30);
pub const OTHER: Rgb = Rgb(44, 160, 44);
pub const DETECTION: Rgb = Rgb(118, 42, 131);

const WIDTH: f32 = 1000.0;
const TITLE_SIZE: f32 = 21.0;
const CAPTION_SIZE: f32 = 16.0;
const TICK_SIZE: f32 = 14.0;
const AXIS_SIZE: f32 = 15.0;
const LEGEND_SIZE: f32 = 14.0;
const PLOT_HEIGHT: f32 = 210.0;
const LEGEND_ROW: f32 = 21.0;
const SPAN_ALPHA: f64 = 0.18;
const DASH: (f32, f32) = (6.0, 3.0);
const GRID: Rgb = Rgb(228, 228, 228);
const FRAME: Rgb = Rgb(110, 110, 110);
const INK: Rgb = Rgb(34, 34, 34);

/// Keeps at most `max` points, always including the first.
fn stride(len: usize, max: usize) -> usize {
    len.div_ceil(max.max(1)).max(1)
}

/// The plot rectangle of a panel, in pixels, and its data ranges.
#[derive(Clone, Copy, Debug)]
struct Frame {
    left: f32,
    right: f32,
    top: f32,
    bottom: f32,
    t0: f64,
    t1: f64,
    lo: f64,
    hi: f64,
}

impl Frame {
    fn x(&self, t: f64) -> f32 {
        self.left + ((t - self.t0) / (self.t1 - self.t0)) as f32 * (self.right - self.left)
    }
    fn y(&self, v: f64) -> f32 {
        self.bottom - ((v.clamp(self.lo, self.hi) - self.lo) / (self.hi - self.lo)) as f32 * (self.bottom - self.top)
    }
}

/// How a legend entry's sample is drawn.
#[derive(Clone, Copy)]
enum Swatch {
    Line(Rgb, f32),
    Band(Rgb, f64),
    Span(Rgb),
    Event(Rgb),
    Mark(Rgb),
    Dashed(Rgb),
}

fn time_range(panel: &Panel) -> (f64, f64) {
    let t0 = panel.time.first().copied().filter(|t| t.is_finite()).unwrap_or(0.0);
    let t1 = panel.time.last().copied().filter(|t| t.is_finite()).unwrap_or(1.0).max(t0 + 1e-9);
    (t0, t1)
}

fn value_range(panel: &Panel) -> (f64, f64) {
    if let Some(r) = panel.y_range.filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && hi > lo) {
        return r;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        let vals: Box<dyn Iterator<Item = &f64>> = match s {
            Series::Line { values, .. } | Series::Dashed { values, .. } => Box::new(values.iter()),
            Series::Band { lower, upper, .. } => Box::new(lower.iter().chain(upper.iter())),
            Series::Threshold { value, .. } => Box::new(std::iter::once(value)),
            Series::Events { .. } | Series::Marks { .. } | Series::Spans { .. } => Box::new(std::iter::empty()),
        };
        for v in vals.filter(|v| v.is_finite()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-6 * hi.abs().max(lo.abs()).max(1.0));
    (lo - pad, hi + pad)
}

fn legend(panel: &Panel) -> Vec<(String, Swatch)> {
    panel
        .series
        .iter()
        .filter_map(|s| match s {
            Series::Line { name, color, width, .. } => {
                Some((name.clone(), Swatch::Line(*color, (*width as f32).max(1.0))))
            }
            Series::Band { name, color, fill, .. } => Some((name.clone(), Swatch::Band(*color, *fill))),
            Series::Spans { name, spans, color } => (!spans.is_empty()).then(|| (name.clone(), Swatch::Span(*color))),
            Series::Events { name, times, color } => (!times.is_empty()).then(|| (name.clone(), Swatch::Event(*color))),
            Series::Marks { name, times, color } => (!times.is_empty()).then(|| (name.clone(), Swatch::Mark(*color))),
            Series::Threshold { name, color, .. } | Series::Dashed { name, color, .. } => {
                Some((name.clone(), Swatch::Dashed(*color)))
            }
        })
        .collect()
}

/// Legend entries placed in rows no wider than `width`: (row, x offset) per entry.
fn legend_rows(entries: &[(String, Swatch)], width: f32, f: &text::Font) -> Vec<(usize, f32)> {
    let mut out = Vec::with_capacity(entries.len());
    let (mut row, mut x) = (0usize, 0.0f32);
    for (name, _) in entries {
        let w = 30.0 + f.width(name, LEGEND_SIZE);
        if x > 0.0 && x + w > width {
            row += 1;
            x = 0.0;
        }
        out.push((row, x));
        x += w + 24.0;
    }
    out
}

fn text(x: f32, y: f32, size: f32, s: &str, anchor: Anchor) -> Shape {
    Shape::Text { x, y, size, text: s.to_string(), anchor, vertical: false, color: INK }
}

/// A font size at most `size` at which `s` fits in `width` pixels.
fn fitting(f: &text::Font, s: &str, size: f32, width: f32) -> f32 {
    let w = f.width(s, size);
    if w > width {
        (size * width / w).max(8.0)
    } else {
        size
    }
}

/// Lays the figure out as shapes; also returns each panel's plot rectangle (for tests).
fn layout(fig: &Figure) -> Result<(Canvas, Vec<[f32; 4]>), String> {
    let f = text::font()?;
    // one left and right edge for every panel, so that their time axes line up
    let mut y_ticks = Vec::new();
    let mut label_width: f32 = 0.0;
    let mut right_room: f32 = 16.0;
    for panel in &fig.panels {
        let (lo, hi) = value_range(panel);
        let (values, digits) = ticks::ticks(lo, hi, 6);
        let labels: Vec<String> = values.iter().map(|v| ticks::label(*v, digits)).collect();
        for l in &labels {
            label_width = label_width.max(f.width(l, TICK_SIZE));
        }
        let (t0, t1) = time_range(panel);
        let (tv, td) = ticks::ticks(t0, t1, 10);
        if let Some(last) = tv.last() {
            let w = f.width(&ticks::label(*last, td), TICK_SIZE);
            // a label centred on a tick near the right edge needs half its width beyond it
            let beyond = w / 2.0 - (t1 - last) as f32 / (t1 - t0) as f32 * 800.0;
            right_room = right_room.max(beyond + 8.0);
        }
        y_ticks.push((lo, hi, values, labels));
    }
    let left = 20.0 + 4.0 + 10.0 + label_width + 8.0;
    let right = WIDTH - right_room;
    let mut shapes = Vec::new();
    let title_size = fitting(f, &fig.title, TITLE_SIZE, WIDTH - 20.0);
    shapes.push(text(WIDTH / 2.0, 30.0, title_size, &fig.title, Anchor::Middle));
    let mut y = 46.0f32;
    let mut rects = Vec::new();
    for (panel, (lo, hi, y_values, y_labels)) in fig.panels.iter().zip(y_ticks) {
        let (t0, t1) = time_range(panel);
        let caption_size = fitting(f, &panel.title, CAPTION_SIZE, WIDTH - 20.0);
        shapes.push(text((left + right) / 2.0, y + 17.0, caption_size, &panel.title, Anchor::Middle));
        let top = y + 27.0;
        let fr = Frame { left, right, top, bottom: top + PLOT_HEIGHT, t0, t1, lo, hi };
        rects.push([fr.left, fr.top, fr.right, fr.bottom]);
        // grid and ticks
        let crisp = |v: f32| v.round() + 0.5;
        let (x_values, x_digits) = ticks::ticks(t0, t1, 10);
        for t in &x_values {
            let x = crisp(fr.x(*t));
            shapes.push(Shape::Line { points: vec![(x, fr.top), (x, fr.bottom)], color: GRID, width: 1.0, dash: None });
        }
        for v in &y_values {
            let yy = crisp(fr.y(*v));
            shapes.push(Shape::Line {
                points: vec![(fr.left, yy), (fr.right, yy)],
                color: GRID,
                width: 1.0,
                dash: None,
            });
        }
        draw_series(&mut shapes, panel, &fr);
        // frame, tick marks and labels on top of the data
        let (l, r, tp, b) = (crisp(fr.left), crisp(fr.right), crisp(fr.top), crisp(fr.bottom));
        shapes.push(Shape::Line {
            points: vec![(l, tp), (r, tp), (r, b), (l, b), (l, tp)],
            color: FRAME,
            width: 1.0,
            dash: None,
        });
        for t in &x_values {
            let x = crisp(fr.x(*t));
            shapes.push(Shape::Line { points: vec![(x, b), (x, b + 5.0)], color: FRAME, width: 1.0, dash: None });
            shapes.push(text(x, b + 20.0, TICK_SIZE, &ticks::label(*t, x_digits), Anchor::Middle));
        }
        for (v, label) in y_values.iter().zip(&y_labels) {
            let yy = crisp(fr.y(*v));
            shapes.push(Shape::Line { points: vec![(l - 5.0, yy), (l, yy)], color: FRAME, width: 1.0, dash: None });
            shapes.push(text(l - 8.0, yy + TICK_SIZE * 0.35, TICK_SIZE, label, Anchor::End));
        }
        shapes.push(text((fr.left + fr.right) / 2.0, b + 40.0, AXIS_SIZE, "time (s)", Anchor::Middle));
        let y_label_size = fitting(f, &panel.y_label, AXIS_SIZE, PLOT_HEIGHT);
        shapes.push(Shape::Text {
            x: 20.0,
            y: (fr.top + fr.bottom) / 2.0,
            size: y_label_size,
            text: panel.y_label.clone(),
            anchor: Anchor::Middle,
            vertical: true,
            color: INK,
        });
        // the legend, in rows below the axis title
        let entries = legend(panel);
        let places = legend_rows(&entries, fr.right - fr.left, f);
        let rows = places.iter().map(|(row, _)| row + 1).max().unwrap_or(0);
        for ((name, swatch), (row, dx)) in entries.iter().zip(&places) {
            let x = fr.left + dx;
            let cy = b + 60.0 + *row as f32 * LEGEND_ROW;
            draw_swatch(&mut shapes, *swatch, x, cy);
            shapes.push(text(x + 30.0, cy + LEGEND_SIZE * 0.35, LEGEND_SIZE, name, Anchor::Start));
        }
        y = b + 46.0 + rows as f32 * LEGEND_ROW + 18.0;
    }
    let canvas = Canvas { width: WIDTH as u32, height: y.ceil() as u32, title: fig.title.clone(), shapes };
    Ok((canvas, rects))
}

fn draw_swatch(shapes: &mut Vec<Shape>, swatch: Swatch, x: f32, cy: f32) {
    let line = |points, color, width, dash| Shape::Line { points, color, width, dash };
    match swatch {
        Swatch::Line(c, w) => shapes.push(line(vec![(x, cy), (x + 24.0, cy)], c, w.max(1.5), None)),
        Swatch::Band(c, fill) => {
            shapes.push(Shape::Rect { x, y: cy - 6.0, w: 24.0, h: 12.0, color: c, alpha: fill as f32 });
            shapes.push(line(vec![(x, cy - 6.0), (x + 24.0, cy - 6.0)], c, 1.0, None));
            shapes.push(line(vec![(x, cy + 6.0), (x + 24.0, cy + 6.0)], c, 1.0, None));
        }
        Swatch::Span(c) => {
            shapes.push(Shape::Rect { x, y: cy - 7.0, w: 24.0, h: 14.0, color: c, alpha: SPAN_ALPHA as f32 })
        }
        Swatch::Event(c) => shapes.push(line(vec![(x + 12.0, cy - 8.0), (x + 12.0, cy + 8.0)], c, 1.5, None)),
        Swatch::Mark(c) => {
            for dx in [6.0, 12.0, 18.0] {
                shapes.push(line(vec![(x + dx, cy - 6.0), (x + dx, cy + 4.0)], c, 1.5, None));
            }
        }
        Swatch::Dashed(c) => shapes.push(line(vec![(x, cy), (x + 24.0, cy)], c, 1.5, Some(DASH))),
    }
}

fn draw_series(shapes: &mut Vec<Shape>, panel: &Panel, fr: &Frame) {
    let step = stride(panel.time.len(), 2500);
    let points = |v: &[f64]| -> Vec<(f32, f32)> {
        panel
            .time
            .iter()
            .zip(v)
            .step_by(step)
            .filter(|(t, y)| t.is_finite() && !y.is_nan())
            .map(|(t, y)| (fr.x(*t), fr.y(*y)))
            .collect()
    };
    let in_range = |t: &f64| *t >= fr.t0 && *t <= fr.t1;
    for s in &panel.series {
        match s {
            Series::Band { lower, upper, color, fill, .. } => {
                let (up, low) = (points(upper), points(lower));
                let mut poly = up.clone();
                poly.extend(low.iter().rev());
                shapes.push(Shape::Polygon { points: poly, color: *color, alpha: *fill as f32 });
                shapes.push(Shape::Line { points: up, color: *color, width: 1.0, dash: None });
                shapes.push(Shape::Line { points: low, color: *color, width: 1.0, dash: None });
            }
            Series::Line { values, color, width, .. } => {
                shapes.push(Shape::Line { points: points(values), color: *color, width: *width as f32, dash: None });
            }
            Series::Dashed { values, color, .. } => {
                shapes.push(Shape::Line { points: points(values), color: *color, width: 1.5, dash: Some(DASH) });
            }
            Series::Threshold { value, color, .. } => {
                let y = fr.y(*value);
                shapes.push(Shape::Line {
                    points: vec![(fr.left, y), (fr.right, y)],
                    color: *color,
                    width: 1.5,
                    dash: Some(DASH),
                });
            }
            Series::Spans { spans, color, .. } => {
                for (a, b) in spans {
                    let (a, b) = (a.max(fr.t0), b.min(fr.t1));
                    if a < b {
                        let (xa, xb) = (fr.x(a), fr.x(b));
                        shapes.push(Shape::Rect {
                            x: xa,
                            y: fr.top,
                            w: xb - xa,
                            h: fr.bottom - fr.top,
                            color: *color,
                            alpha: SPAN_ALPHA as f32,
                        });
                    }
                }
            }
            Series::Events { times, color, .. } => {
                for t in times.iter().filter(|t| in_range(t)) {
                    let x = fr.x(*t);
                    shapes.push(Shape::Line {
                        points: vec![(x, fr.top), (x, fr.bottom)],
                        color: *color,
                        width: 1.5,
                        dash: None,
                    });
                }
            }
            Series::Marks { times, color, .. } => {
                for t in times.iter().filter(|t| in_range(t)) {
                    let x = fr.x(*t);
                    shapes.push(Shape::Line {
                        points: vec![(x, fr.top), (x, fr.top + 10.0)],
                        color: *color,
                        width: 1.5,
                        dash: None,
                    });
                }
            }
        }
    }
}

/// Writes `<base>.svg` and `<base>.png`, both from one layout; returns the SVG text.
pub fn write(fig: &Figure, base: &Path) -> Result<String, String> {
    let (canvas, _) = layout(fig)?;
    let text = canvas.svg()?;
    let svg_path = base.with_extension("svg");
    std::fs::write(&svg_path, &text).map_err(|e| format!("{}: {e}", svg_path.display()))?;
    let png_path = base.with_extension("png");
    std::fs::write(&png_path, canvas.png()?).map_err(|e| format!("{}: {e}", png_path.display()))?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Figure {
        let time: Vec<f64> = (0..=700).map(|k| 195.0 + k as f64 * 0.05).collect();
        let wave: Vec<f64> = time.iter().map(|t| 0.2 * (t * 0.7).sin()).collect();
        Figure {
            title: "Test figure".into(),
            panels: vec![Panel {
                title: "a panel".into(),
                y_label: "p_l − midpoint (m)".into(),
                time: time.clone(),
                series: vec![
                    Series::Spans { name: "excluded".into(), spans: vec![(200.0, 201.0)], color: ALERT },
                    Series::Band {
                        name: "interval observer".into(),
                        lower: wave.iter().map(|v| v - 0.05).collect(),
                        upper: wave.iter().map(|v| v + 0.05).collect(),
                        color: OBSERVER,
                        fill: 0.35,
                    },
                    Series::Line { name: "true value".into(), values: wave, color: TRUTH, width: 1 },
                    Series::Marks { name: "fault detected".into(), times: vec![200.0, 200.05], color: DETECTION },
                    Series::Threshold { name: "limit".into(), value: 0.1, color: ALERT },
                ],
                y_range: None,
            }],
        }
    }

    fn texts(c: &Canvas) -> Vec<(f32, f32, String)> {
        c.shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Text { x, y, text, .. } => Some((*x, *y, text.clone())),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn legends_lie_outside_the_plot_rectangle() {
        let fig = sample();
        let (canvas, rects) = layout(&fig).expect("layout");
        let [_, _, _, bottom] = rects[0];
        for name in ["excluded", "interval observer", "true value", "fault detected", "limit"] {
            let (_, y, _) = texts(&canvas).into_iter().find(|t| t.2 == name).expect(name);
            assert!(y > bottom + 30.0, "{name} at {y}, plot bottom {bottom}");
            assert!((y as u32) < canvas.height);
        }
        // the SVG names its text, and its legend glyphs lie below the plot too
        let svg = canvas.svg().expect("svg");
        assert!(svg.contains("aria-label=\"interval observer\""));
    }

    #[test]
    fn tick_labels_have_no_negative_zero_and_fit_the_canvas() {
        let (canvas, _) = layout(&sample()).expect("layout");
        let f = text::font().expect("font");
        let all = texts(&canvas);
        assert!(all.iter().any(|t| t.2 == "0"), "{all:?}");
        assert!(all.iter().any(|t| t.2 == "230"));
        for (x, _, s) in &all {
            assert!(!matches!(s.as_str(), "−0" | "-0" | "-0.0" | "−0.0" | "0.0"), "{s}");
            // every label inside the canvas horizontally (centred labels: half each side)
            let w = f.width(s, TICK_SIZE);
            assert!(*x - w / 2.0 >= 0.0 || s.starts_with("p_l"), "{s} at {x}");
            assert!(*x + w / 2.0 <= WIDTH, "{s} at {x}, width {w}");
        }
    }

    #[test]
    fn png_and_svg_are_written_with_the_figure_size() {
        let fig = sample();
        let (canvas, _) = layout(&fig).expect("layout");
        let png = canvas.png().expect("png");
        assert_eq!(&png[1..4], b"PNG");
        let w = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
        let h = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
        assert_eq!((w, h), (canvas.width, canvas.height));
        assert!(png.len() > 10_000, "{} bytes", png.len());
        let svg = canvas.svg().expect("svg");
        assert!(svg.contains(&format!("width=\"{w}\" height=\"{h}\"")));
    }

    #[test]
    fn write_makes_both_files_from_one_layout() {
        let dir = std::env::temp_dir().join(format!("boundwatch-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let svg = write(&sample(), &dir.join("figure")).expect("write");
        let png = std::fs::read(dir.join("figure.png")).expect("png written");
        assert_eq!(std::fs::read_to_string(dir.join("figure.svg")).expect("svg written"), svg);
        assert!(png.len() > 10_000 && svg.len() > 10_000);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn spans_of_flags() {
        let t = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(spans(&t, [false, true, true, false], 1.0), vec![(1.0, 3.0)]);
        assert_eq!(spans(&t, [true, false, false, true], 1.0), vec![(0.0, 1.0), (3.0, 4.0)]);
    }
}
