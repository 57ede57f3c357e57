//! Line charts as SVG files (plotters): the paper's figures and the
//! measurement reports both draw with this one module.

use std::path::Path;

use plotters::prelude::*;

/// A chart could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot draw the chart: {message}")]
pub struct PlotError {
    pub path: String,
    pub message: String,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Style {
    Line,
    /// Thin and lighter, to mark a reference (a target, a measurement).
    Reference,
    /// Dots: a cloud where a line would zigzag.
    Dots,
    /// Light background bands over x intervals (`points` are (start, end)),
    /// e.g. the regimes of a record.
    Bands,
}

/// One curve of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    style: Style,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: Style::Line,
        }
    }

    pub fn reference(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            style: Style::Reference,
            ..Self::new(label, points)
        }
    }

    pub fn dots(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            style: Style::Dots,
            ..Self::new(label, points)
        }
    }

    /// Background bands over the x intervals `spans` (start, end).
    pub fn bands(label: impl Into<String>, spans: Vec<(f64, f64)>) -> Self {
        Self {
            style: Style::Bands,
            ..Self::new(label, spans)
        }
    }
}

/// One chart; a file holds several stacked vertically.
pub struct Panel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

const BAND_COLORS: [RGBColor; 4] = [
    RGBColor(255, 230, 230),
    RGBColor(230, 255, 230),
    RGBColor(230, 230, 255),
    RGBColor(245, 240, 220),
];

fn bounds(series: &[Series]) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    // Bands span whatever the curves span; they do not set the range.
    for s in series.iter().filter(|s| s.style != Style::Bands) {
        for &(a, b) in &s.points {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    let pad = |(lo, hi): (f64, f64)| {
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 0.5, hi + 0.5)
        } else {
            let m = 0.05 * (hi - lo);
            (lo - m, hi + m)
        }
    };
    (pad(x), pad(y))
}

/// Writes the panels, one above the other, to an SVG file.
pub fn write_svg(path: &Path, panels: &[Panel]) -> Result<(), PlotError> {
    let error = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let height = 360 * panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(&e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(areas) {
        draw_panel(&area, panel).map_err(|e| error(&e))?;
    }
    root.present().map_err(|e| error(&e))
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ((x0, x1), (y0, y1)) = bounds(&panel.series);
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label)
        .y_desc(panel.y_label)
        .draw()?;
    // Bands first, behind the curves; each has its own colour sequence.
    let (bands, curves): (Vec<&Series>, Vec<&Series>) =
        panel.series.iter().partition(|s| s.style == Style::Bands);
    for (k, s) in bands.into_iter().enumerate() {
        let fill = BAND_COLORS[k % BAND_COLORS.len()].filled();
        chart
            .draw_series(
                s.points
                    .iter()
                    .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], fill)),
            )?
            .label(s.label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], fill));
    }
    for (k, s) in curves.into_iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let legend =
            move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2));
        let drawn = match s.style {
            Style::Dots => chart.draw_series(
                s.points
                    .iter()
                    .map(|&p| Circle::new(p, 1, color.mix(0.7).filled())),
            )?,
            Style::Reference => chart.draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.mix(0.6).stroke_width(1),
            ))?,
            Style::Line | Style::Bands => chart.draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(2),
            ))?,
        };
        drawn.label(s.label.as_str()).legend(legend);
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    Ok(())
}
