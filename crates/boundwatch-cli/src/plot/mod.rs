//! Figures: panels of time series drawn with `plotters` as SVG (inline in the report), and the
//! PNG rasterised from that same SVG with `resvg` (`raster`). Both use the bundled font: plotters
//! measures text with it and resvg draws with it, so no system font is needed. Legends sit in a
//! strip below each plot, never over the data; tick labels have round steps and as many digits
//! as the step needs (`ticks`).

mod raster;
mod ticks;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
pub use plotters::style::RGBColor as Rgb;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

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

/// The family the SVG names; the PNG renderer resolves it to the bundled font.
const FAMILY: &str = "sans-serif";
const WIDTH: u32 = 1000;
const TITLE_SIZE: f64 = 21.0;
const CAPTION_SIZE: f64 = 16.0;
const TICK_SIZE: f64 = 14.0;
const AXIS_SIZE: f64 = 15.0;
const LEGEND_SIZE: f64 = 14.0;
const TITLE_HEIGHT: u32 = 46;
const LEFT_MARGIN: u32 = 8;
const CAPTION_HEIGHT: u32 = 27;
const PLOT_HEIGHT: u32 = 210;
const X_AREA: u32 = 48;
const LEGEND_ROW: u32 = 21;
const PANEL_GAP: u32 = 16;
const SPAN_ALPHA: f64 = 0.18;
/// Dash and gap lengths in pixels.
const DASH: (u32, u32) = (6, 4);
const MARK_LENGTH: i32 = 10;
const GRID: Rgb = Rgb(228, 228, 228);
const FRAME: Rgb = Rgb(110, 110, 110);
const INK: Rgb = Rgb(34, 34, 34);

/// The name a web page gives the bundled font (`font_css`).
const WEB_FAMILY: &str = "boundwatch figures";

/// CSS that draws the figures' text in a web page with the bundled font, the one their layout
/// was measured with and the PNG is drawn with (embedded as a data URL, so the page needs no
/// font installed); the standalone SVG files fall back to the viewer's sans-serif.
pub fn font_css() -> String {
    use base64::Engine as _;
    let data = base64::engine::general_purpose::STANDARD.encode(epaint_default_fonts::UBUNTU_LIGHT);
    format!(
        "@font-face{{font-family:\"{WEB_FAMILY}\";src:url(data:font/ttf;base64,{data}) format(\"truetype\")}}\
         figure svg text{{font-family:\"{WEB_FAMILY}\",sans-serif}}"
    )
}

/// A font of `px` pixels per em. (Plotters writes a text of size `s` as SVG font-size `s / 1.24`.)
fn font(px: f64) -> FontDesc<'static> {
    (FAMILY, px * 1.24).into_font()
}

/// Registers the bundled font with plotters, which measures text with it.
fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
            .map_err(|_| "the bundled font (Ubuntu Light) cannot be read".to_string())
    })
    .clone()
}

/// The width in pixels of `text` at `px` pixels per em.
fn text_width(text: &str, px: f64) -> Result<u32, String> {
    font(px).box_size(text).map(|(w, _)| w).map_err(|e| format!("measuring {text:?}: {e}"))
}

/// A font size at most `px` at which `text` fits in `width` pixels.
fn fitting(text: &str, px: f64, width: u32) -> Result<f64, String> {
    let w = text_width(text, px)?;
    Ok(if w > width { (px * f64::from(width) / f64::from(w)).max(8.0) } else { px })
}

/// Keeps at most `max` points, always including the first.
fn stride(len: usize, max: usize) -> usize {
    len.div_ceil(max.max(1)).max(1)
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

/// How a legend entry's sample is drawn.
#[derive(Clone, Copy)]
enum Swatch {
    Line(Rgb, u32),
    Band(Rgb, f64),
    Span(Rgb),
    Event(Rgb),
    Mark(Rgb),
    Dashed(Rgb),
}

fn legend(panel: &Panel) -> Vec<(&str, Swatch)> {
    panel
        .series
        .iter()
        .filter_map(|s| match s {
            Series::Line { name, color, width, .. } => Some((name.as_str(), Swatch::Line(*color, (*width).max(1)))),
            Series::Band { name, color, fill, .. } => Some((name.as_str(), Swatch::Band(*color, *fill))),
            Series::Spans { name, spans, color } => {
                (!spans.is_empty()).then_some((name.as_str(), Swatch::Span(*color)))
            }
            Series::Events { name, times, color } => {
                (!times.is_empty()).then_some((name.as_str(), Swatch::Event(*color)))
            }
            Series::Marks { name, times, color } => {
                (!times.is_empty()).then_some((name.as_str(), Swatch::Mark(*color)))
            }
            Series::Threshold { name, color, .. } | Series::Dashed { name, color, .. } => {
                Some((name.as_str(), Swatch::Dashed(*color)))
            }
        })
        .collect()
}

/// Legend entries placed in rows no wider than `width`: (row, x offset) per entry.
fn legend_rows(entries: &[(&str, Swatch)], width: u32) -> Result<Vec<(u32, u32)>, String> {
    let mut out = Vec::with_capacity(entries.len());
    let (mut row, mut x) = (0u32, 0u32);
    for (name, _) in entries {
        let w = 30 + text_width(name, LEGEND_SIZE)?;
        if x > 0 && x + w > width {
            row += 1;
            x = 0;
        }
        out.push((row, x));
        x += w + 24;
    }
    Ok(out)
}

/// What is decided before drawing: the shared left and right edges of the plots, each panel's
/// ticks and legend rows, and the figure's height.
struct Layout {
    left: u32,
    right_margin: u32,
    height: u32,
    panels: Vec<PanelLayout>,
}

struct PanelLayout {
    t: (f64, f64),
    v: (f64, f64),
    x_axis: ticks::Axis,
    y_axis: ticks::Axis,
    legend_rows: u32,
}

impl PanelLayout {
    fn legend_height(&self) -> u32 {
        self.legend_rows * LEGEND_ROW + 12
    }
    fn height(&self) -> u32 {
        CAPTION_HEIGHT + PLOT_HEIGHT + X_AREA + self.legend_height() + PANEL_GAP
    }
}

fn layout(fig: &Figure) -> Result<Layout, String> {
    register_font()?;
    let mut label_width = 0u32;
    let mut right_margin = 16u32;
    let mut panels = Vec::with_capacity(fig.panels.len());
    for panel in &fig.panels {
        let (lo, hi) = value_range(panel);
        let (t0, t1) = time_range(panel);
        let y_axis = ticks::Axis::new(lo, hi, 6);
        for v in y_axis.values() {
            label_width = label_width.max(text_width(&y_axis.label(*v), TICK_SIZE)?);
        }
        let x_axis = ticks::Axis::new(t0, t1, 10);
        if let Some(last) = x_axis.values().last() {
            // a label centred on a tick near the right edge needs half its width beyond it
            let half = f64::from(text_width(&x_axis.label(*last), TICK_SIZE)?) / 2.0;
            let beyond = half - (t1 - last) / (t1 - t0) * 800.0;
            right_margin = right_margin.max((beyond + 8.0).ceil() as u32);
        }
        panels.push(PanelLayout { t: (t0, t1), v: (lo, hi), x_axis, y_axis, legend_rows: 0 });
    }
    // the axis title (rotated), a gap, the labels, the tick marks
    let left = LEFT_MARGIN + 24 + 8 + label_width + 12;
    let plot_width = WIDTH - left - right_margin;
    for (pl, panel) in panels.iter_mut().zip(&fig.panels) {
        let places = legend_rows(&legend(panel), plot_width)?;
        pl.legend_rows = places.iter().map(|(row, _)| row + 1).max().unwrap_or(0);
    }
    let height = TITLE_HEIGHT + panels.iter().map(PanelLayout::height).sum::<u32>();
    Ok(Layout { left, right_margin, height, panels })
}

/// Plot rectangles in pixels, one per panel (for tests).
type Rects = Vec<(Range<i32>, Range<i32>)>;

/// Draws the figure as an SVG document; also returns each panel's plot rectangle.
fn render(fig: &Figure) -> Result<(String, Rects), String> {
    let lay = layout(fig)?;
    let mut svg = String::new();
    let rects = {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, lay.height)).into_drawing_area();
        let rects = draw(&root, fig, &lay)?;
        root.present().map_err(|e| format!("{e:?}"))?;
        rects
    };
    Ok((svg, rects))
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure, lay: &Layout) -> Result<Rects, String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the figure: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let title_px = fitting(&fig.title, TITLE_SIZE, WIDTH - 20)?;
    let centred = |px: f64| font(px).color(&INK).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw_text(&fig.title, &centred(title_px), (WIDTH as i32 / 2, 24)).map_err(err)?;
    let (_, mut rest) = root.split_vertically(TITLE_HEIGHT);
    let plot_width = WIDTH - lay.left - lay.right_margin;
    let plot_centre = (lay.left + plot_width / 2) as i32;
    let mut rects = Vec::with_capacity(fig.panels.len());
    for (panel, pl) in fig.panels.iter().zip(&lay.panels) {
        let (area, below) = rest.split_vertically(pl.height());
        rest = below;
        let (caption, area) = area.split_vertically(CAPTION_HEIGHT);
        let (chart_area, legend_area) = area.split_vertically(PLOT_HEIGHT + X_AREA);
        let caption_px = fitting(&panel.title, CAPTION_SIZE, WIDTH - 20)?;
        caption.draw_text(&panel.title, &centred(caption_px), (plot_centre, 15)).map_err(err)?;

        let mut chart = ChartBuilder::on(&chart_area)
            .margin_left(LEFT_MARGIN)
            .margin_right(lay.right_margin)
            .x_label_area_size(X_AREA)
            .y_label_area_size(lay.left - LEFT_MARGIN)
            .build_cartesian_2d(pl.x_axis.clone(), pl.y_axis.clone())
            .map_err(err)?;
        let y_label_px = fitting(&panel.y_label, AXIS_SIZE, PLOT_HEIGHT)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(panel.y_label.as_str())
            .label_style(font(TICK_SIZE).color(&INK))
            .x_label_style(font(TICK_SIZE).color(&INK))
            .y_label_style(font(TICK_SIZE).color(&INK))
            .axis_desc_style(font(y_label_px.min(AXIS_SIZE)).color(&INK))
            .bold_line_style(GRID.stroke_width(1))
            .axis_style(FRAME.stroke_width(1))
            .draw()
            .map_err(err)?;
        draw_series(&mut chart, panel, pl).map_err(err)?;
        // the frame on top of the data, its left and bottom edges on the axes (which lie one
        // pixel outside the plotting area)
        let plot = chart.plotting_area().strip_coord_spec();
        let (w, h) = plot.dim_in_pixel();
        plot.draw(&Rectangle::new([(-1, 0), (w as i32 - 1, h as i32)], FRAME.stroke_width(1))).map_err(err)?;
        rects.push(chart.plotting_area().get_pixel_range());

        let entries = legend(panel);
        let places = legend_rows(&entries, plot_width)?;
        for ((name, swatch), (row, dx)) in entries.iter().zip(&places) {
            let x = (lay.left + dx) as i32;
            let cy = 12 + (row * LEGEND_ROW) as i32;
            draw_swatch(&legend_area, *swatch, x, cy).map_err(err)?;
            let style = font(LEGEND_SIZE).color(&INK).pos(Pos::new(HPos::Left, VPos::Center));
            legend_area.draw_text(name, &style, (x + 30, cy)).map_err(err)?;
        }
    }
    Ok(rects)
}

fn draw_swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    swatch: Swatch,
    x: i32,
    cy: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let line = |a: (i32, i32), b: (i32, i32), style: ShapeStyle| area.draw(&PathElement::new(vec![a, b], style));
    match swatch {
        Swatch::Line(c, w) => line((x, cy), (x + 24, cy), c.stroke_width(w.max(2))),
        Swatch::Band(c, fill) => {
            area.draw(&Rectangle::new([(x, cy - 6), (x + 24, cy + 6)], c.mix(fill).filled()))?;
            line((x, cy - 6), (x + 24, cy - 6), c.stroke_width(1))?;
            line((x, cy + 6), (x + 24, cy + 6), c.stroke_width(1))
        }
        Swatch::Span(c) => area.draw(&Rectangle::new([(x, cy - 7), (x + 24, cy + 7)], c.mix(SPAN_ALPHA).filled())),
        Swatch::Event(c) => line((x + 12, cy - 8), (x + 12, cy + 8), c.stroke_width(2)),
        Swatch::Mark(c) => {
            for dx in [6, 12, 18] {
                line((x + dx, cy - 6), (x + dx, cy + 4), c.stroke_width(2))?;
            }
            Ok(())
        }
        Swatch::Dashed(c) => {
            area.draw(&DashedPathElement::new(vec![(x, cy), (x + 24, cy)], DASH.0, DASH.1, c.stroke_width(2)))
        }
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<ticks::Axis, ticks::Axis>>;

fn draw_series<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    pl: &PanelLayout,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ((t0, t1), (lo, hi)) = (pl.t, pl.v);
    let step = stride(panel.time.len(), 2500);
    // the points of a curve, clipped to the plot's value range (plotters draws outside it)
    let points = |v: &[f64]| -> Vec<(f64, f64)> {
        panel
            .time
            .iter()
            .zip(v)
            .step_by(step)
            .filter(|(t, y)| t.is_finite() && !y.is_nan())
            .map(|(t, y)| (*t, y.clamp(lo, hi)))
            .collect()
    };
    let in_range = |t: &&f64| **t >= t0 && **t <= t1;
    for s in &panel.series {
        match s {
            Series::Band { lower, upper, color, fill, .. } => {
                let (up, low) = (points(upper), points(lower));
                let mut poly = up.clone();
                poly.extend(low.iter().rev());
                chart.draw_series(std::iter::once(Polygon::new(poly, color.mix(*fill).filled())))?;
                chart.draw_series(LineSeries::new(up, color.stroke_width(1)))?;
                chart.draw_series(LineSeries::new(low, color.stroke_width(1)))?;
            }
            Series::Line { values, color, width, .. } => {
                chart.draw_series(LineSeries::new(points(values), color.stroke_width(*width)))?;
            }
            Series::Dashed { values, color, .. } => {
                chart.draw_series(DashedLineSeries::new(points(values), DASH.0, DASH.1, color.stroke_width(2)))?;
            }
            Series::Threshold { value, color, .. } => {
                let v = value.clamp(lo, hi);
                chart.draw_series(DashedLineSeries::new(
                    vec![(t0, v), (t1, v)],
                    DASH.0,
                    DASH.1,
                    color.stroke_width(2),
                ))?;
            }
            Series::Spans { spans, color, .. } => {
                let style = color.mix(SPAN_ALPHA).filled();
                chart.draw_series(
                    spans
                        .iter()
                        .map(|(a, b)| (a.max(t0), b.min(t1)))
                        .filter(|(a, b)| a < b)
                        .map(|(a, b)| Rectangle::new([(a, lo), (b, hi)], style)),
                )?;
            }
            Series::Events { times, color, .. } => {
                let style = color.stroke_width(2);
                chart.draw_series(
                    times.iter().filter(in_range).map(|t| PathElement::new(vec![(*t, lo), (*t, hi)], style)),
                )?;
            }
            Series::Marks { times, color, .. } => {
                let style = color.stroke_width(2);
                chart.draw_series(
                    times
                        .iter()
                        .filter(in_range)
                        .map(|t| EmptyElement::at((*t, hi)) + PathElement::new(vec![(0, 0), (0, MARK_LENGTH)], style)),
                )?;
            }
        }
    }
    Ok(())
}

/// Draws the figure once as SVG and writes `<base>.svg` and `<base>.png`, the PNG rasterised
/// from that SVG; returns the SVG text.
pub fn write(fig: &Figure, base: &Path) -> Result<String, String> {
    let (text, _) = render(fig)?;
    let svg_path = base.with_extension("svg");
    std::fs::write(&svg_path, &text).map_err(|e| format!("{}: {e}", svg_path.display()))?;
    let png_path = base.with_extension("png");
    std::fs::write(&png_path, raster::png(&text)?).map_err(|e| format!("{}: {e}", png_path.display()))?;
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

    fn attr(tag: &str, name: &str) -> Option<f64> {
        let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
        tag[start..].split('"').next()?.parse().ok()
    }

    /// The SVG's texts: (x, y, text-anchor, content).
    fn texts(svg: &str) -> Vec<(f64, f64, String, String)> {
        svg.split("<text")
            .skip(1)
            .filter_map(|chunk| {
                let (tag, rest) = chunk.split_once('>')?;
                let content = rest.split("</text>").next()?.trim();
                let anchor = tag.split("text-anchor=\"").nth(1)?.split('"').next()?.to_string();
                Some((attr(tag, "x")?, attr(tag, "y")?, anchor, content.to_string()))
            })
            .collect()
    }

    fn svg_size(svg: &str) -> (u32, u32) {
        let tag = svg.split("<svg").nth(1).and_then(|s| s.split('>').next()).expect("svg tag");
        let w = attr(tag, "width").expect("width");
        let h = attr(tag, "height").expect("height");
        (w as u32, h as u32)
    }

    #[test]
    fn legends_lie_below_the_plot_and_inside_the_figure() {
        let (svg, rects) = render(&sample()).expect("render");
        let (_, rows) = &rects[0];
        let (_, height) = svg_size(&svg);
        let all = texts(&svg);
        for name in ["excluded", "interval observer", "true value", "fault detected", "limit"] {
            let (_, y, _, _) = all.iter().find(|t| t.3 == name).unwrap_or_else(|| panic!("{name}: {all:?}"));
            // below the x-axis labels and title, not over the data
            assert!(*y > f64::from(rows.end + 40), "{name} at {y}, plot bottom {}", rows.end);
            assert!(*y < f64::from(height));
        }
    }

    #[test]
    fn tick_labels_have_no_negative_zero_and_fit_the_figure() {
        let (svg, _) = render(&sample()).expect("render");
        let all = texts(&svg);
        assert!(all.iter().any(|t| t.3 == "0"), "{all:?}");
        assert!(all.iter().any(|t| t.3 == "230"), "{all:?}");
        assert!(all.iter().any(|t| t.3 == "−0.2"), "a true minus sign: {all:?}");
        for (x, _, anchor, s) in &all {
            assert!(!matches!(s.as_str(), "−0" | "-0" | "-0.0" | "−0.0" | "0.0") && !s.starts_with('-'), "{s}");
            // every label inside the figure horizontally
            let w = f64::from(text_width(s, TICK_SIZE).expect("measure"));
            let (from, to) = match anchor.as_str() {
                "middle" => (x - w / 2.0, x + w / 2.0),
                "end" => (x - w, *x),
                _ => (*x, x + w),
            };
            if s.len() < 6 {
                assert!(from >= 0.0 && to <= f64::from(WIDTH), "{s} from {from} to {to}");
            }
        }
    }

    #[test]
    fn the_png_is_the_svg_rasterised_with_its_text() {
        let (svg, _) = render(&sample()).expect("render");
        let pixmap = raster::pixmap(&svg).expect("raster");
        assert_eq!((pixmap.width(), pixmap.height()), svg_size(&svg));
        // the title's band has ink: the font was found
        let dark =
            pixmap.pixels().iter().take((pixmap.width() * TITLE_HEIGHT) as usize).filter(|p| p.red() < 128).count();
        assert!(dark > 200, "{dark} dark pixels in the title");
        let png = raster::png(&svg).expect("png");
        assert_eq!(&png[1..4], b"PNG");
        let w = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
        let h = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
        assert_eq!((w, h), svg_size(&svg));
    }

    #[test]
    fn write_makes_both_files_from_one_svg() {
        let dir = std::env::temp_dir().join(format!("boundwatch-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let svg = write(&sample(), &dir.join("figure")).expect("write");
        let png = std::fs::read(dir.join("figure.png")).expect("png written");
        assert_eq!(std::fs::read_to_string(dir.join("figure.svg")).expect("svg written"), svg);
        assert_eq!(png, raster::png(&svg).expect("png"));
        assert!(png.len() > 10_000 && svg.len() > 10_000);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_font_has_every_character_the_figures_use() {
        let face = ttf_parser::Face::parse(epaint_default_fonts::UBUNTU_LIGHT, 0).expect("bundled font");
        for c in "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 ()[]=+−-_.,;:'/²±≤∞ρ".chars()
        {
            assert!(face.glyph_index(c).is_some(), "no glyph for {c:?}");
        }
    }

    #[test]
    fn spans_of_flags() {
        let t = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(spans(&t, [false, true, true, false], 1.0), vec![(1.0, 3.0)]);
        assert_eq!(spans(&t, [true, false, false, true], 1.0), vec![(0.0, 1.0), (3.0, 4.0)]);
    }
}
