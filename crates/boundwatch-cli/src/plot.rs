//! Figures as SVG (inline in the report) and PNG (bundled font, no system font needed).

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// One curve or band of a panel.
pub enum Series {
    /// A line, e.g. the true state.
    Line { name: String, values: Vec<f64>, color: RGBColor, width: u32 },
    /// A filled band between two curves with its edges drawn, e.g. an interval.
    Band { name: String, lower: Vec<f64>, upper: Vec<f64>, color: RGBColor, fill: f64 },
    /// Vertical markers at given times, e.g. alerts or fault onsets.
    Events { name: String, times: Vec<f64>, color: RGBColor },
    /// Shaded time spans (start, end), e.g. an excluded sensor or the shield's interventions;
    /// list it first so that it lies behind the curves.
    Spans { name: String, spans: Vec<(f64, f64)>, color: RGBColor },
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

pub const TRUTH: RGBColor = RGBColor(20, 20, 20);
pub const OBSERVER: RGBColor = RGBColor(31, 119, 180);
pub const COMPARISON: RGBColor = RGBColor(230, 120, 20);
pub const ALERT: RGBColor = RGBColor(200, 30, 30);
pub const OTHER: RGBColor = RGBColor(44, 160, 44);

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // Ubuntu Light from epaint_default_fonts: the PNG backend renders text with it.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

/// Keeps at most `max` points, always including the first and last.
fn stride(len: usize, max: usize) -> usize {
    len.div_ceil(max.max(1)).max(1)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (root, _) = (root.titled(&fig.title, ("sans-serif", 22)).map_err(err)?, ());
    let areas = root.split_evenly((fig.panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        let t0 = panel.time.first().copied().unwrap_or(0.0);
        let t1 = panel.time.last().copied().unwrap_or(1.0).max(t0 + 1e-9);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &panel.series {
            let vals: Box<dyn Iterator<Item = &f64>> = match s {
                Series::Line { values, .. } => Box::new(values.iter()),
                Series::Band { lower, upper, .. } => Box::new(lower.iter().chain(upper.iter())),
                Series::Events { .. } | Series::Spans { .. } => Box::new(std::iter::empty()),
            };
            for v in vals.filter(|v| v.is_finite()) {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        let (lo, hi) = match panel.y_range {
            Some(r) => r,
            None if lo.is_finite() => {
                let pad = ((hi - lo) * 0.08).max(1e-6);
                (lo - pad, hi + pad)
            }
            None => (0.0, 1.0),
        };
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(38)
            .y_label_area_size(64)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        let step = stride(panel.time.len(), 2500);
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            panel.time.iter().zip(v).step_by(step).map(|(t, y)| (*t, y.clamp(lo, hi))).collect()
        };
        for s in &panel.series {
            match s {
                Series::Band { name, lower, upper, color, fill } => {
                    let mut poly = pts(upper);
                    poly.extend(pts(lower).into_iter().rev());
                    chart.draw_series(std::iter::once(Polygon::new(poly, color.mix(*fill).filled()))).map_err(err)?;
                    let c = *color;
                    chart
                        .draw_series(LineSeries::new(pts(upper), c.stroke_width(1)))
                        .map_err(err)?
                        .label(name.as_str())
                        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.mix(0.5).filled()));
                    chart.draw_series(LineSeries::new(pts(lower), c.stroke_width(1))).map_err(err)?;
                }
                Series::Line { name, values, color, width } => {
                    let c = *color;
                    chart
                        .draw_series(LineSeries::new(pts(values), c.stroke_width(*width)))
                        .map_err(err)?
                        .label(name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                }
                Series::Spans { name, spans, color } => {
                    let c = *color;
                    let mut first = true;
                    for (a, b) in spans {
                        let (a, b) = (a.max(t0), b.min(t1));
                        if a >= b {
                            continue;
                        }
                        let ann = chart
                            .draw_series(std::iter::once(Rectangle::new([(a, lo), (b, hi)], c.mix(0.18).filled())))
                            .map_err(err)?;
                        if first {
                            ann.label(name.as_str()).legend(move |(x, y)| {
                                Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.mix(0.3).filled())
                            });
                            first = false;
                        }
                    }
                }
                Series::Events { name, times, color } => {
                    let c = *color;
                    let mut first = true;
                    for t in times {
                        let ann = chart
                            .draw_series(std::iter::once(PathElement::new(vec![(*t, lo), (*t, hi)], c.stroke_width(1))))
                            .map_err(err)?;
                        if first {
                            ann.label(name.as_str()).legend(move |(x, y)| {
                                PathElement::new(vec![(x + 10, y - 6), (x + 10, y + 6)], c.stroke_width(2))
                            });
                            first = false;
                        }
                    }
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Size in pixels for a figure with `panels` panels.
fn size(panels: usize) -> (u32, u32) {
    (1000, 60 + 300 * panels.max(1) as u32)
}

/// Renders the figure as an SVG document.
pub fn svg(fig: &Figure) -> Result<String, String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size(fig.panels.len())).into_drawing_area();
        draw(root, fig)?;
    }
    Ok(out)
}

/// Writes `<base>.svg` and `<base>.png`; returns the SVG text.
pub fn write(fig: &Figure, base: &Path) -> Result<String, String> {
    register_font();
    let text = svg(fig)?;
    let svg_path = base.with_extension("svg");
    std::fs::write(&svg_path, &text).map_err(|e| format!("{}: {e}", svg_path.display()))?;
    let png_path = base.with_extension("png");
    {
        let root = BitMapBackend::new(&png_path, size(fig.panels.len())).into_drawing_area();
        draw(root, fig)?;
    }
    Ok(text)
}
