//! Line charts as SVG: the paper's figures and the measurement reports both
//! draw with this one module. plotters draws the axes, the grid and the tick
//! labels; the title, the legend and the data are written here, so that
//!
//! - a chart's size is bounded by its pixels, not by its samples: a line
//!   keeps, per pixel column it crosses, where it enters, its lowest and its
//!   highest pixel and where it leaves (a one-sample spike stays drawn), as
//!   one `<path>`; a cloud of dots keeps one dot per 2 × 2 pixels;
//! - titles and legend entries are measured ([`text_width`]: DejaVu Sans'
//!   advance widths, the widest of the usual sans-serif fonts, the one
//!   Debian's browsers use) and wrapped, or shortened, to the chart's width;
//! - the legend sits above the plot, never over the curves;
//! - series are drawn in the order given, each over the ones before.

use std::collections::HashSet;
use std::fmt::Write as _;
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

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// One curve of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    style: Style,
    color: Option<Rgb>,
    width: Option<f64>,
    opacity: Option<f64>,
    dashed: bool,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: Style::Line,
            color: None,
            width: None,
            opacity: None,
            dashed: false,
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

    /// Drawn in this colour (the fill of bands) instead of the next of the palette.
    pub fn color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// Line width (dot diameter), px.
    pub fn width(mut self, px: f64) -> Self {
        self.width = Some(px);
        self
    }

    /// 0 (invisible) to 1 (opaque): a wide translucent line under a thin one shows both.
    pub fn opacity(mut self, opacity: f64) -> Self {
        self.opacity = Some(opacity);
        self
    }

    /// A dashed line: a curve on top of one it may coincide with leaves it visible.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One chart; a file holds several stacked vertically.
pub struct Panel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
}

const COLORS: [Rgb; 6] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (255, 127, 14),
    (148, 103, 189),
    (140, 86, 75),
];

/// Regime `k`'s colour, strong (dots, lines) and light (bands): the same hue both.
const REGIMES: [(Rgb, Rgb); 6] = [
    ((214, 39, 40), (255, 228, 228)),
    ((44, 160, 44), (228, 250, 228)),
    ((31, 119, 180), (226, 236, 255)),
    ((181, 134, 0), (247, 240, 214)),
    ((148, 103, 189), (240, 230, 250)),
    ((23, 190, 207), (222, 246, 250)),
];

/// The colour regime `k` of a family is drawn in (dots, lines).
pub fn regime_color(k: usize) -> Rgb {
    REGIMES[k % REGIMES.len()].0
}

/// The light colour of regime `k`'s background bands (the hue of [`regime_color`]).
pub fn regime_band(k: usize) -> Rgb {
    REGIMES[k % REGIMES.len()].1
}

/// What samples belonging to no regime are drawn in.
pub const UNCLASSIFIED: Rgb = (150, 150, 150);

/// Advance widths of DejaVu Sans, ASCII 32..=126, in thousandths of an em.
const ADVANCE: [u16; 95] = [
    318, 401, 460, 838, 636, 950, 780, 275, 390, 390, 500, 838, 318, 361, 318, 337, 636, 636, 636,
    636, 636, 636, 636, 636, 636, 636, 337, 337, 838, 838, 838, 531, 1000, 684, 686, 698, 770, 632,
    575, 775, 752, 295, 295, 656, 557, 863, 748, 787, 603, 787, 695, 635, 611, 732, 684, 989, 685,
    611, 685, 390, 337, 390, 838, 500, 500, 613, 635, 550, 635, 615, 352, 635, 634, 278, 278, 579,
    278, 974, 634, 612, 635, 635, 411, 521, 392, 634, 592, 818, 592, 592, 525, 636, 337, 636, 838,
];

fn advance(c: char) -> u16 {
    match c {
        ' '..='~' => ADVANCE[c as usize - 32],
        '–' | '°' => 500,
        '·' => 318,
        '²' | '³' => 401,
        'µ' | 'σ' | 'χ' | '√' | 'Δ' => 700,
        '−' | '±' | '×' | '→' | '←' | '≤' | '≥' => 838,
        // Anything else: an em, more than any glyph of the fonts a browser picks for sans-serif.
        _ => 1000,
    }
}

/// Width of `text` in DejaVu Sans at `font_px`, px: what a browser draws, or
/// more in a narrower sans-serif font.
pub fn text_width(text: &str, font_px: f64) -> f64 {
    text.chars().map(|c| f64::from(advance(c))).sum::<f64>() * font_px / 1000.0
}

/// `text` shortened to `max_width` px at `font_px`, ending in "…" if cut.
fn shortened(text: &str, font_px: f64, max_width: f64) -> String {
    if text_width(text, font_px) <= max_width {
        return text.to_string();
    }
    let room = max_width - text_width("…", font_px);
    let mut out = String::new();
    let mut width = 0.0;
    for c in text.chars() {
        width += f64::from(advance(c)) * font_px / 1000.0;
        if width > room {
            break;
        }
        out.push(c);
    }
    format!("{}…", out.trim_end())
}

/// `text` in lines of at most `max_width` px at `font_px`, broken after
/// commas where that fits (a list's items stay whole), else at spaces; at
/// most `max_lines` of them (the last shortened with "…" if the text goes on).
pub fn wrap(text: &str, font_px: f64, max_width: f64, max_lines: usize) -> Vec<String> {
    let items: Vec<&str> = text.split(", ").collect();
    let mut pieces: Vec<String> = Vec::new();
    for (k, item) in items.iter().enumerate() {
        let piece = if k + 1 < items.len() {
            format!("{item},")
        } else {
            item.to_string()
        };
        if text_width(&piece, font_px) <= max_width {
            pieces.push(piece);
        } else {
            pieces.extend(piece.split(' ').map(str::to_string));
        }
    }
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in pieces.iter().filter(|w| !w.is_empty()) {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || text_width(&candidate, font_px) <= max_width {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        }
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    if lines.len() > max_lines.max(1) {
        let rest = lines.split_off(max_lines.max(1) - 1).join(" ");
        lines.push(rest);
    }
    // The last line, if the text goes on, and a single over-long word are cut to the width.
    lines
        .into_iter()
        .map(|l| shortened(&l, font_px, max_width))
        .collect()
}

/// Text made safe for SVG and HTML.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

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

/// Chart geometry, px.
pub const WIDTH: u32 = 960;
const PLOT_HEIGHT: u32 = 300;
const PAD: f64 = 8.0;
const TITLE_PX: f64 = 17.0;
const TITLE_LINE: f64 = 22.0;
const TITLE_LINES: usize = 3;
const LEGEND_PX: f64 = 13.0;
const LEGEND_LINE: f64 = 19.0;
/// Where the legend starts: over the plot's left edge.
const LEGEND_LEFT: f64 = 80.0;
const SWATCH: f64 = 24.0;

/// How one series is drawn: resolved once for its legend entry and its data.
#[derive(Clone, Copy)]
struct Look {
    color: Rgb,
    width: f64,
    opacity: f64,
    dashed: bool,
}

impl Look {
    fn stroke(&self) -> String {
        let (r, g, b) = self.color;
        let mut s = format!(
            "fill=\"none\" stroke=\"#{r:02x}{g:02x}{b:02x}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"",
            self.width
        );
        if self.opacity < 1.0 {
            let _ = write!(s, " stroke-opacity=\"{}\"", self.opacity);
        }
        if self.dashed {
            let _ = write!(
                s,
                " stroke-dasharray=\"{} {}\"",
                4.0 * self.width,
                3.0 * self.width
            );
        }
        s
    }

    fn fill(&self) -> String {
        let (r, g, b) = self.color;
        format!("fill=\"#{r:02x}{g:02x}{b:02x}\"")
    }
}

fn looks(series: &[Series]) -> Vec<Look> {
    let (mut curve, mut band) = (0, 0);
    series
        .iter()
        .map(|s| {
            let (default, width, opacity) = match s.style {
                Style::Bands => {
                    band += 1;
                    (regime_band(band - 1), 0.0, 1.0)
                }
                style => {
                    curve += 1;
                    let c = COLORS[(curve - 1) % COLORS.len()];
                    match style {
                        Style::Reference => (c, 1.0, 0.6),
                        Style::Dots => (c, 2.6, 0.7),
                        _ => (c, 2.0, 1.0),
                    }
                }
            };
            Look {
                color: s.color.unwrap_or(default),
                width: s.width.unwrap_or(width),
                opacity: s.opacity.unwrap_or(opacity),
                dashed: s.dashed,
            }
        })
        .collect()
}

/// A panel's header: the title's lines and the legend's rows.
struct Layout {
    title: Vec<String>,
    /// Per row: (series index, x, shown label).
    legend: Vec<Vec<(usize, f64, String)>>,
    header: f64,
}

impl Layout {
    fn height(&self) -> u32 {
        (self.header + f64::from(PLOT_HEIGHT)).ceil() as u32
    }
}

fn layout(panel: &Panel) -> Layout {
    let width = f64::from(WIDTH);
    let title = if panel.title.is_empty() {
        Vec::new()
    } else {
        wrap(panel.title, TITLE_PX, width - 2.0 * PAD, TITLE_LINES)
    };
    let right = width - PAD;
    let mut legend: Vec<Vec<(usize, f64, String)>> = Vec::new();
    let mut x = LEGEND_LEFT;
    let mut row = Vec::new();
    for (k, s) in panel.series.iter().enumerate() {
        if s.label.is_empty() || s.points.is_empty() {
            continue;
        }
        let label = shortened(&s.label, LEGEND_PX, right - LEGEND_LEFT - SWATCH - 6.0);
        let w = SWATCH + 6.0 + text_width(&label, LEGEND_PX) + 18.0;
        if !row.is_empty() && x + w - 18.0 > right {
            legend.push(std::mem::take(&mut row));
            x = LEGEND_LEFT;
        }
        row.push((k, x, label));
        x += w;
    }
    if !row.is_empty() {
        legend.push(row);
    }
    let header =
        PAD + TITLE_LINE * title.len() as f64 + LEGEND_LINE * legend.len() as f64 + PAD / 2.0;
    Layout {
        title,
        legend,
        header,
    }
}

/// The panels, one above the other, as one SVG document.
pub fn svg(panels: &[Panel]) -> Result<String, PlotError> {
    render(panels, "chart")
}

/// Writes the panels, one above the other, to an SVG file.
pub fn write_svg(path: &Path, panels: &[Panel]) -> Result<(), PlotError> {
    let shown = path.display().to_string();
    let text = render(panels, &shown)?;
    std::fs::write(path, text).map_err(|e| PlotError {
        path: shown,
        message: e.to_string(),
    })
}

fn render(panels: &[Panel], what: &str) -> Result<String, PlotError> {
    let error = |e: &dyn std::fmt::Display| PlotError {
        path: what.to_string(),
        message: e.to_string(),
    };
    let layouts: Vec<Layout> = panels.iter().map(layout).collect();
    let height = layouts.iter().map(Layout::height).sum::<u32>().max(1);
    let mut axes = String::new();
    // What goes under plotters' grid (the background, bands) and over it (text, data).
    let (mut under, mut over) = (
        format!("<rect width=\"{WIDTH}\" height=\"{height}\" fill=\"#fff\"/>"),
        String::new(),
    );
    {
        let root = SVGBackend::with_string(&mut axes, (WIDTH, height)).into_drawing_area();
        let mut top = 0;
        for (panel, lay) in panels.iter().zip(&layouts) {
            draw_panel(&root, top, panel, lay, &mut under, &mut over).map_err(|e| error(&e))?;
            top += lay.height();
        }
        root.present().map_err(|e| error(&e))?;
    }
    let open = axes
        .find("<svg")
        .and_then(|s| axes[s..].find('>').map(|e| s + e + 1))
        .ok_or_else(|| error(&"no <svg> element"))?;
    let close = axes.rfind("</svg>").unwrap_or(axes.len());
    Ok(format!(
        "{}\n{under}{}{over}\n{}",
        &axes[..open],
        &axes[open..close],
        &axes[close..]
    ))
}

fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    top: u32,
    panel: &Panel,
    lay: &Layout,
    under: &mut String,
    over: &mut String,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut looks = looks(&panel.series);
    let plot_top = top + lay.header.ceil() as u32;
    let area = root.clone().shrink((0, plot_top), (WIDTH, PLOT_HEIGHT));
    let ((x0, x1), (y0, y1)) = bounds(&panel.series);
    let mut chart = ChartBuilder::on(&area)
        .margin_left(10)
        .margin_right(30)
        .margin_top(4)
        .margin_bottom(4)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        // plotters draws text at 1/1.24 of the size asked: 12 and 13 px.
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .x_desc(panel.x_label)
        .y_desc(panel.y_label)
        .draw()?;
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let to_pixels = |s: &Series| -> Vec<(i32, i32)> {
        (s.points.iter())
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|p| chart.backend_coord(p))
            .collect()
    };
    // Each series' path, and whether it is drawn as dots (a line too dense
    // to follow, a scribble, is drawn as its cloud).
    let mut drawn = Vec::with_capacity(panel.series.len());
    for (s, look) in panel.series.iter().zip(looks.iter_mut()) {
        let dots = |pixels: &[(i32, i32)], look: &mut Look| {
            let (dots, grid) = dot_cells(pixels);
            // On a coarser grid, dots as large as its cells: a dense cloud stays dense.
            look.width = look.width.max(0.9 * f64::from(grid));
            (dot_path(&dots), true)
        };
        drawn.push(match s.style {
            Style::Bands => {
                let spans = s.points.iter().map(|&(a, b)| {
                    let (pa, pb) = (
                        chart.backend_coord(&(a, y0)).0,
                        chart.backend_coord(&(b, y0)).0,
                    );
                    (pa.max(xs.start), pb.min(xs.end))
                });
                (band_path(spans, ys.start, ys.end - ys.start), false)
            }
            Style::Dots => dots(&to_pixels(s), look),
            Style::Line | Style::Reference => {
                let pixels = to_pixels(s);
                let line = thinned(&pixels);
                if line.len() > LINE_BUDGET {
                    look.width = look.width.max(2.0);
                    dots(&pixels, look)
                } else {
                    (line_path(&line), false)
                }
            }
        });
    }
    let dotted: Vec<bool> = drawn.iter().map(|d| d.1).collect();
    header(top, panel, lay, &looks, &dotted, over);
    for ((s, look), (d, _)) in panel.series.iter().zip(&looks).zip(&drawn) {
        if d.is_empty() {
            continue;
        }
        let title = escape(&s.label);
        if s.style == Style::Bands {
            let _ = write!(
                under,
                "<path {} d=\"{d}\"><title>{title}</title></path>",
                look.fill()
            );
        } else {
            let _ = write!(
                over,
                "\n<path {} d=\"{d}\"><title>{title}</title></path>",
                look.stroke()
            );
        }
    }
    Ok(())
}

/// The title's lines, centred, and the legend's rows under them.
fn header(
    top: u32,
    panel: &Panel,
    lay: &Layout,
    looks: &[Look],
    dotted: &[bool],
    out: &mut String,
) {
    let mut y = f64::from(top) + PAD;
    for line in &lay.title {
        y += TITLE_LINE;
        let _ = write!(
            out,
            "\n<text class=\"title\" x=\"{}\" y=\"{:.0}\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"{TITLE_PX}\">{}</text>",
            WIDTH / 2,
            y - 6.0,
            escape(line)
        );
    }
    for row in &lay.legend {
        y += LEGEND_LINE;
        let mid = y - 9.0;
        for (k, x, label) in row {
            let (s, look) = (&panel.series[*k], looks[*k]);
            let swatch = match (s.style, dotted[*k]) {
                (Style::Bands, _) => format!(
                    "<rect x=\"{x:.0}\" y=\"{:.0}\" width=\"{SWATCH}\" height=\"12\" {} stroke=\"#999\"/>",
                    mid - 6.0,
                    look.fill()
                ),
                (_, true) => format!(
                    "<path {} d=\"M{:.0} {mid:.0}h0M{:.0} {mid:.0}h0\"/>",
                    Look {
                        width: look.width.clamp(4.0, 8.0),
                        ..look
                    }
                    .stroke(),
                    x + 6.0,
                    x + 18.0
                ),
                _ => format!(
                    "<path {} d=\"M{x:.0} {mid:.0}h{SWATCH}\"/>",
                    Look {
                        width: look.width.max(1.5),
                        ..look
                    }
                    .stroke()
                ),
            };
            let _ = write!(
                out,
                "\n{swatch}<text class=\"legend\" x=\"{:.0}\" y=\"{:.0}\" font-family=\"sans-serif\" font-size=\"{LEGEND_PX}\">{}</text>",
                x + SWATCH + 6.0,
                mid + 4.5,
                escape(label)
            );
        }
    }
}

/// A line's pixels thinned to what it draws: of each run of consecutive
/// points in one pixel column, where it enters, its lowest and highest
/// pixel and where it leaves, in their order; repeated pixels once.
fn thinned(pixels: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::new();
    let mut i = 0;
    while i < pixels.len() {
        let mut j = i;
        while j + 1 < pixels.len() && pixels[j + 1].0 == pixels[i].0 {
            j += 1;
        }
        let run = &pixels[i..=j];
        let low = (0..run.len()).min_by_key(|&k| run[k].1).unwrap_or(0);
        let high = (0..run.len()).max_by_key(|&k| run[k].1).unwrap_or(0);
        let mut picks = [0, low, high, run.len() - 1];
        picks.sort_unstable();
        for k in picks {
            if out.last() != Some(&run[k]) {
                out.push(run[k]);
            }
        }
        i = j + 1;
    }
    out
}

/// `n` after `prev` in a path: a space unless the minus sign separates them.
fn number(d: &mut String, n: i32, separated: bool) {
    if separated || n < 0 {
        let _ = write!(d, "{n}");
    } else {
        let _ = write!(d, " {n}");
    }
}

/// A polyline as a path: the first point absolute, the rest relative.
fn line_path(points: &[(i32, i32)]) -> String {
    let Some(&(x, y)) = points.first() else {
        return String::new();
    };
    let mut d = format!("M{x} {y}");
    if points.len() == 1 {
        d.push_str("h0");
        return d;
    }
    d.push('l');
    let mut first = true;
    for w in points.windows(2) {
        number(&mut d, w[1].0 - w[0].0, first);
        number(&mut d, w[1].1 - w[0].1, false);
        first = false;
    }
    d
}

/// At most about this many points make a line's path, dots a cloud's: a
/// chart's size is bounded whatever the record's length or spread. A line
/// over x (four points per pixel column at most) never has more; one that
/// does goes back and forth, a scribble, and is drawn as its dots.
const LINE_BUDGET: usize = 4 * WIDTH as usize;
const DOT_BUDGET: usize = 4000;

/// A cloud's dots: one per cell of the finest grid (2, 3, … px) that keeps
/// at most [`DOT_BUDGET`] of them (an outlier keeps its own cell), and the
/// grid; row by row, so that each dot is a short step from the one before.
fn dot_cells(pixels: &[(i32, i32)]) -> (Vec<(i32, i32)>, i32) {
    let mut grid = 2;
    loop {
        let mut seen = HashSet::new();
        let mut dots: Vec<(i32, i32)> = (pixels.iter())
            .filter(|&&(x, y)| seen.insert((x.div_euclid(grid), y.div_euclid(grid))))
            .copied()
            .collect();
        if dots.len() <= DOT_BUDGET || grid >= 12 {
            dots.sort_unstable_by_key(|&(x, y)| (y, x));
            return (dots, grid);
        }
        grid += 1;
    }
}

/// Dots as zero-length strokes with round caps: the first absolute, each next a relative move.
fn dot_path(dots: &[(i32, i32)]) -> String {
    let mut d = String::new();
    let mut last: Option<(i32, i32)> = None;
    for &(x, y) in dots {
        match last {
            None => {
                let _ = write!(d, "M{x} {y}h0");
            }
            Some((px, py)) => {
                d.push('m');
                number(&mut d, x - px, true);
                number(&mut d, y - py, false);
                d.push_str("h0");
            }
        }
        last = Some((x, y));
    }
    d
}

/// Bands over pixel columns `spans` (from, to), `height` px from `top`;
/// spans that touch or overlap are merged, the narrowest still one pixel wide.
fn band_path(spans: impl Iterator<Item = (i32, i32)>, top: i32, height: i32) -> String {
    let mut merged: Vec<(i32, i32)> = Vec::new();
    let mut all: Vec<(i32, i32)> = spans.filter(|(a, b)| b >= a).collect();
    all.sort_unstable();
    for (a, b) in all {
        match merged.last_mut() {
            Some(last) if a <= last.1 + 1 => last.1 = last.1.max(b),
            _ => merged.push((a, b)),
        }
    }
    let mut d = String::new();
    for (a, b) in merged {
        let _ = write!(
            d,
            "M{a} {top}h{}v{height}h{}z",
            (b - a).max(1),
            -(b - a).max(1)
        );
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spike_survives_thinning_and_a_column_keeps_four_points() {
        // 1000 samples over 10 pixel columns, one spike.
        let mut px: Vec<(i32, i32)> = (0..1000).map(|k| (k / 100, 50 + (k % 7))).collect();
        px[537].1 = 3;
        let t = thinned(&px);
        assert!(t.len() <= 40, "{}", t.len());
        assert!(t.contains(&(5, 3)), "the spike is kept");
    }

    #[test]
    fn long_titles_wrap_within_the_width_and_short_ones_stay() {
        let title = "Worst window 1: 8.250-8.499 s, MAE 1.345 N (phase=releasing, velocity=high (>65 mm/s), bpcc_stage=OA (0-20 mm), current=steady)";
        let lines = wrap(title, 17.0, 600.0, 3);
        assert!(lines.len() >= 2);
        for l in &lines {
            assert!(text_width(l, 17.0) <= 600.0, "{l}");
        }
        assert!(lines[0].starts_with("Worst window 1:"));
        // Broken after a comma: each regime whole on its line.
        assert!(lines.iter().all(|l| !l.starts_with('(')), "{lines:?}");
        assert!(
            lines[..lines.len() - 1].iter().all(|l| l.ends_with(',')),
            "{lines:?}"
        );
        assert!(
            lines.iter().any(|l| l.contains("bpcc_stage=OA (0-20 mm)")),
            "{lines:?}"
        );
        assert_eq!(wrap("Force", 17.0, 600.0, 3), vec!["Force".to_string()]);
        let cut = wrap(&"long ".repeat(200), 17.0, 300.0, 2);
        assert_eq!(cut.len(), 2);
        assert!(cut[1].ends_with('…'));
    }

    #[test]
    fn paths_are_relative_and_bands_merge() {
        assert_eq!(line_path(&[(10, 20), (11, 18), (12, 25)]), "M10 20l1-2 1 7");
        let (dots, grid) = dot_cells(&[(10, 20), (11, 21), (14, 20)]);
        assert_eq!((dots.as_slice(), grid), (&[(10, 20), (14, 20)][..], 2));
        assert_eq!(dot_path(&dots), "M10 20h0m4 0h0");
        assert_eq!(dot_path(&[(10, 20), (7, 25)]), "M10 20h0m-3 5h0");
        let d = band_path([(5, 9), (10, 20), (40, 41)].into_iter(), 0, 100);
        assert_eq!(d, "M5 0h15v100h-15zM40 0h1v100h-1z");
    }
}
