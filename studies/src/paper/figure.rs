//! Line-chart figures (PNG via plotters, text in the embedded DejaVu Sans) with the plotted
//! data beside them as CSV (`name.csv`: panel, series, x, y), so every figure can be checked
//! and re-plotted.

use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;
use vertebrox::error::{Error, Result};

/// DejaVu Sans (free license, `paper/fonts/DejaVu-LICENSE.txt`), embedded so that figures
/// have labels on any machine.
static FONT: &[u8] = include_bytes!("../../../paper/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType file (checked by the figure test); failure leaves
        // plotters without a font, which the drawing then reports as an error.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points, in the panel's units.
    pub points: Vec<(f64, f64)>,
    /// Draw markers at the points (for sparse data: sweeps).
    pub markers: bool,
    /// Join the points by a line.
    pub line: bool,
}

impl Series {
    /// A line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            markers: false,
            line: true,
        }
    }
    /// A line with markers.
    pub fn marked(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            markers: true,
            line: true,
        }
    }
    /// Markers only (data points).
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            markers: true,
            line: false,
        }
    }
}

/// One chart of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel caption.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::numerical("figure", format!("{}: {e}", path.display()))
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// The corner (of the four) whose box (40 % wide, 35 % high) holds the fewest data points.
fn legend_corner(p: &Panel, x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let corners = [
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperLeft);
    for (pos, right, upper) in corners {
        let n = p
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(a, b)| {
                let u = (a - x.0) / (x.1 - x.0);
                let v = (b - y.0) / (y.1 - y.0);
                (if right { u > 0.6 } else { u < 0.4 }) && (if upper { v > 0.65 } else { v < 0.35 })
            })
            .count();
        if n < best.0 {
            best = (n, pos);
        }
    }
    best.1
}

/// Write `dir/name.png` (panels side by side, `columns` per row) and `dir/name.csv`.
pub fn write_figure(
    dir: &Path,
    name: &str,
    title: &str,
    panels: &[Panel],
    columns: usize,
) -> Result<()> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut csv = String::from("panel,series,x,y\n");
    for p in panels {
        for s in &p.series {
            for (x, y) in &s.points {
                csv.push_str(&format!(
                    "\"{}\",\"{}\",{x:.9e},{y:.9e}\n",
                    p.title.replace('"', "'"),
                    s.label.replace('"', "'")
                ));
            }
        }
    }
    let csv_path = dir.join(format!("{name}.csv"));
    vertebrox::simulation::outputs::write_file(&csv_path, csv.as_bytes())?;

    let png = dir.join(format!("{name}.png"));
    let cols = columns.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = ((560 * cols as u32).max(900), 420 * rows as u32 + 50);
    let root = BitMapBackend::new(&png, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&png, e))?;
    let (top, body) = root.split_vertically(50);
    top.titled(title, ("sans-serif", 24))
        .map_err(|e| plot_err(&png, e))?;
    let areas = body.split_evenly((rows, cols));
    for (area, p) in areas.iter().zip(panels) {
        let (x0, x1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
        let (y0, y1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)));
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| plot_err(&png, e))?;
        chart
            .configure_mesh()
            .x_desc(p.x_label.as_str())
            .y_desc(p.y_label.as_str())
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_labels(6)
            .y_labels(6)
            .draw()
            .map_err(|e| plot_err(&png, e))?;
        for (i, s) in p.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let style = ShapeStyle {
                color: color.to_rgba(),
                filled: true,
                stroke_width: 2,
            };
            let line: Vec<(f64, f64)> = if s.line { s.points.clone() } else { vec![] };
            chart
                .draw_series(LineSeries::new(line, style))
                .map_err(|e| plot_err(&png, e))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
            if s.markers {
                chart
                    .draw_series(s.points.iter().map(|&q| Circle::new(q, 4, style)))
                    .map_err(|e| plot_err(&png, e))?;
            }
        }
        if p.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .position(legend_corner(p, (x0, x1), (y0, y1)))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| plot_err(&png, e))?;
        }
    }
    root.present().map_err(|e| plot_err(&png, e))?;
    Ok(())
}
