//! The building blocks of `report.html`: one self-contained page (styles and
//! charts inline, no script, no network) that any browser opens. Charts drawn
//! here are plain SVG (the rounds chart labelled by what each round did, the
//! residual's correlations with their bounds); the time plots are drawn by
//! [`crate::plot`] and inlined, each under an `id` that `index.md` links to.

use std::fmt::Write as _;

use super::adequacy::{Adequacy, ResidualAnalysis};
use super::warnings::Warning;

/// Text made safe for HTML (and SVG: one escaping for both).
pub use crate::plot::escape;

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}\
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;margin-top:1.6em}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.2em .5em;text-align:left;font-size:.9em}\
th{background:#f3f3f3}.verdict{padding:.8em 1em;border-radius:6px;margin:1em 0;font-size:1.05em}\
.at-noise{background:#e6f4e6;border:2px solid #3a3}.unexplained{background:#fdecea;border:2px solid #c33}\
.shape-left{background:#fff3d6;border:2px solid #d98c00}.not-excited{background:#eef0f3;border:2px solid #778}\
.provenance td:first-child{white-space:nowrap}code{font-size:.9em}\
.warnings{background:#fff6e0;border:1px solid #e0b000;padding:.5em 1em;border-radius:6px}\
.warnings li{margin:.3em 0}svg{max-width:100%;height:auto}.chart{margin:.5em 0}";

/// A whole page: title, then the sections in order.
pub fn page(title: &str, sections: &[String]) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n<h1>{}</h1>\n",
        escape(title),
        escape(title)
    );
    for s in sections {
        out.push_str(s);
        out.push('\n');
    }
    out.push_str("</body></html>\n");
    out
}

/// A section with a heading.
pub fn section(heading: &str, body: &str) -> String {
    format!("<h2>{}</h2>\n{body}", escape(heading))
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

pub fn paragraph(text: &str) -> String {
    format!("<p>{}</p>", escape(text))
}

/// The verdict box the page opens with: its colour and its word from the
/// verdict with the residual analysis taken in ([`Adequacy::standing`]), as the message's.
pub fn verdict(a: &Adequacy, headline: &str) -> String {
    let standing = a.standing();
    let (class, word) = (standing.name(), capitalised(standing.words()));
    format!(
        "<div class=\"verdict {class}\"><b>{word}</b>: force RMSE {:.3} N against a noise floor of {:.3} N (ratio {:.2}).<br>{}</div>",
        a.residual_rmse,
        a.noise_floor_rmse,
        a.ratio,
        escape(headline)
    )
}

/// The warnings, or nothing when there are none.
pub fn warnings(list: &[Warning]) -> String {
    if list.is_empty() {
        return String::new();
    }
    let mut out = String::from("<div class=\"warnings\"><b>Warnings</b><ul>");
    for w in list {
        let kind = serde_json::to_value(w.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let _ = write!(out, "<li><code>{kind}</code> {}</li>", escape(&w.message));
    }
    out.push_str("</ul></div>");
    out
}

/// A table; cells are escaped.
pub fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = String::from("<table><tr>");
    for h in headers {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr>");
    for row in rows {
        out.push_str("<tr>");
        for cell in row {
            let _ = write!(out, "<td>{}</td>", escape(cell));
        }
        out.push_str("</tr>");
    }
    out.push_str("</table>");
    out
}

/// A chart of the report, inline under `id` (its XML prologue, if any, dropped).
pub fn chart(id: &str, svg: &str) -> String {
    let start = svg.find("<svg").unwrap_or(0);
    format!(
        "<div class=\"chart\" id=\"{}\">{}</div>",
        escape(id),
        &svg[start..]
    )
}

/// Plot geometry of the charts drawn here.
const W: f64 = 900.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 30.0;

/// Nice tick values over [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * span {
        out.push(t);
        t += step;
    }
    out
}

fn tick_text(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The y axis with its ticks, grid and label; returns the map value → pixel.
fn y_axis(
    out: &mut String,
    (lo, hi): (f64, f64),
    height: f64,
    label: &str,
) -> impl Fn(f64) -> f64 + use<> {
    let bottom = height - 90.0;
    let y = move |v: f64| bottom - (v - lo) / (hi - lo).max(1e-300) * (bottom - TOP);
    for t in ticks(lo, hi) {
        let py = y(t);
        let _ = write!(
            out,
            "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"{py:.1}\" y2=\"{py:.1}\" stroke=\"#e5e5e5\"/><text x=\"{}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            W - RIGHT,
            LEFT - 6.0,
            py + 4.0,
            tick_text(t)
        );
    }
    let _ = write!(
        out,
        "<text transform=\"translate(16,{:.1}) rotate(-90)\" font-size=\"13\" text-anchor=\"middle\">{}</text>",
        (TOP + bottom) / 2.0,
        escape(label)
    );
    y
}

/// Bars per round, each labelled by what the round did; a second series (validation) beside.
pub fn rounds_chart(
    labels: &[String],
    series: &[(&str, Vec<Option<f64>>)],
    y_label: &str,
) -> String {
    let height = 380.0;
    let values: Vec<f64> = series
        .iter()
        .flat_map(|(_, v)| v.iter().flatten().copied())
        .collect();
    let hi = values.iter().copied().fold(0.0f64, f64::max).max(1e-9) * 1.1;
    let mut out = format!(
        "<div class=\"chart\"><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{height}\" viewBox=\"0 0 {W} {height}\">"
    );
    let y = y_axis(&mut out, (0.0, hi), height, y_label);
    let n = labels.len().max(1) as f64;
    let slot = (W - LEFT - RIGHT) / n;
    let bar = slot * 0.7 / series.len().max(1) as f64;
    let colors = ["#1f77b4", "#d62728"];
    for (k, label) in labels.iter().enumerate() {
        let x0 = LEFT + k as f64 * slot + slot * 0.15;
        for (s, (_, v)) in series.iter().enumerate() {
            if let Some(Some(value)) = v.get(k) {
                let (top, bottom) = (y(*value), y(0.0));
                let _ = write!(
                    out,
                    "<rect x=\"{:.1}\" y=\"{top:.1}\" width=\"{bar:.1}\" height=\"{:.1}\" fill=\"{}\"><title>{:.3}</title></rect><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{:.1}</text>",
                    x0 + s as f64 * bar,
                    (bottom - top).max(0.0),
                    colors[s % colors.len()],
                    value,
                    x0 + (s as f64 + 0.5) * bar,
                    top - 3.0,
                    value
                );
            }
        }
        let (cx, cy) = (LEFT + (k as f64 + 0.5) * slot, height - 82.0);
        let _ = write!(
            out,
            "<text transform=\"translate({cx:.1},{cy:.1}) rotate(-25)\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            escape(label)
        );
    }
    for (s, (name, _)) in series.iter().enumerate() {
        let x = LEFT + 10.0 + 160.0 * s as f64;
        let _ = write!(
            out,
            "<rect x=\"{x}\" y=\"8\" width=\"12\" height=\"12\" fill=\"{}\"/><text x=\"{}\" y=\"19\" font-size=\"12\">{}</text>",
            colors[s % colors.len()],
            x + 16.0,
            escape(name)
        );
    }
    out.push_str("</svg></div>");
    out
}

/// A line chart over `x` with horizontal bound lines at ±`bound` (dashed).
fn correlation_chart(title: &str, x: &[f64], y: &[f64], bound: f64, x_label: &str) -> String {
    let height = 260.0;
    let peak = y.iter().fold(bound, |m, v| m.max(v.abs())).max(1e-6) * 1.1;
    let (x0, x1) = (
        x.first().copied().unwrap_or(0.0),
        x.last().copied().unwrap_or(1.0),
    );
    let px = |v: f64| LEFT + (v - x0) / (x1 - x0).max(1e-300) * (W - LEFT - RIGHT);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{height}\" viewBox=\"0 0 {W} {height}\"><text x=\"{}\" y=\"18\" font-size=\"14\" text-anchor=\"middle\">{}</text>",
        W / 2.0,
        escape(title)
    );
    let yy = y_axis(&mut out, (-peak, peak), height + 50.0, "correlation");
    for b in [bound, -bound] {
        let _ = write!(
            out,
            "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#d62728\" stroke-dasharray=\"6,4\"/>",
            W - RIGHT,
            yy(b),
            yy(b)
        );
    }
    let points: Vec<String> = x
        .iter()
        .zip(y)
        .map(|(a, b)| format!("{:.1},{:.1}", px(*a), yy(*b)))
        .collect();
    let _ = write!(
        out,
        "<polyline fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"2\" points=\"{}\"/>",
        points.join(" ")
    );
    let base = height - 40.0;
    for t in ticks(x0, x1) {
        let _ = write!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
            px(t),
            base + 14.0,
            tick_text(t)
        );
    }
    let _ = write!(
        out,
        "<text x=\"{}\" y=\"{:.1}\" font-size=\"13\" text-anchor=\"middle\">{}</text></svg>",
        W / 2.0,
        base + 32.0,
        escape(x_label)
    );
    format!("<div class=\"chart\">{out}</div>")
}

/// The residual analysis: whiteness and independence with their bounds, a chart each.
pub fn residual_analysis(a: &ResidualAnalysis) -> String {
    let dt = a.max_lag_time / a.max_lag.max(1) as f64;
    let mut out = paragraph(&format!(
        "Autocorrelation of the force residual up to {:.0} ms ({} samples), 99 % bound ±{:.4} for a white residual: {}.",
        1e3 * a.max_lag_time,
        a.max_lag,
        a.autocorrelation_bound,
        if a.white { "white" } else { "not white" }
    ));
    let lags: Vec<f64> = (0..a.autocorrelation.len())
        .map(|k| 1e3 * k as f64 * dt)
        .collect();
    out.push_str(&correlation_chart(
        "Autocorrelation of the residual",
        &lags,
        &a.autocorrelation,
        a.autocorrelation_bound,
        "lag (ms)",
    ));
    let rows: Vec<Vec<String>> = a
        .cross
        .iter()
        .map(|c| {
            vec![
                c.input.clone(),
                format!("{:+.3}", c.peak),
                format!("{:+.1}", 1e3 * c.lag),
                format!("{:.3}", c.bound),
                if c.independent() { "yes" } else { "no" }.into(),
            ]
        })
        .collect();
    out.push_str(&paragraph(
        "Cross-correlation of the residual with each input (positive lags: the input leads), 99 % bound from both autocorrelations (Bartlett):",
    ));
    out.push_str(&table(
        &[
            "input",
            "peak correlation",
            "at lag (ms)",
            "99 % bound",
            "independent",
        ],
        &rows,
    ));
    for c in &a.cross {
        let m = a.max_lag as f64;
        let lags: Vec<f64> = (0..c.values.len())
            .map(|k| 1e3 * (k as f64 - m) * dt)
            .collect();
        out.push_str(&correlation_chart(
            &format!("Residual against {}", c.input),
            &lags,
            &c.values,
            c.bound,
            "lag (ms)",
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_ticks_are_round() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let chart = rounds_chart(
            &["0 start".into(), "1 + command_lag".into()],
            &[("fitted", vec![Some(300.0), Some(260.0)])],
            "RMSE (N)",
        );
        assert!(chart.contains("1 + command_lag") && chart.starts_with("<div"));
    }
}
