//! `--report DIR`: SVG plots (plotters) a person would look at, and a
//! Markdown page that ties them together.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use super::data::Measurement;
use super::diagnose::{Comparison, Diagnosis, Round};

/// At most this many points per plotted series (SVGs stay small and fast).
const MAX_POINTS: usize = 4000;

fn stride(n: usize) -> usize {
    n.div_ceil(MAX_POINTS).max(1)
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
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

type PlotResult = Result<(), String>;

/// A plotted series: name, colour, points, drawn as dots (else a line).
type Series<'a> = (&'a str, RGBColor, Vec<(f64, f64)>, bool);

/// Regime bands behind a time plot: time, per-sample regime index, regime names.
type Bands<'a> = (&'a [f64], &'a [Option<u8>], &'a [String]);

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Several (x, y) series on one chart.
fn lines(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    bands: Option<Bands>,
) -> PlotResult {
    let root = SVGBackend::new(path, (1000, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1) = range(series.iter().flat_map(|s| s.2.iter().map(|p| p.0)));
    let (y0, y1) = range(series.iter().flat_map(|s| s.2.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .draw()
        .map_err(err)?;
    // Regimes as light background bands.
    if let Some((time, index, labels)) = bands {
        let colors = [
            RGBColor(255, 230, 230),
            RGBColor(230, 255, 230),
            RGBColor(230, 230, 255),
        ];
        let mut k = 0;
        while k < time.len() {
            let mut j = k;
            while j + 1 < time.len() && index[j + 1] == index[k] {
                j += 1;
            }
            if let Some(i) = index[k] {
                let c = colors[i as usize % colors.len()];
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(time[k], y0), (time[j], y1)],
                        c.filled(),
                    )))
                    .map_err(err)?;
            }
            k = j + 1;
        }
        for (i, l) in labels.iter().enumerate() {
            let c = colors[i % colors.len()];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y0), (x0, y0)],
                    c.filled(),
                )))
                .map_err(err)?
                .label(l.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], c.filled()));
        }
    }
    for (name, color, pts, scatter) in series {
        let color = *color;
        if *scatter {
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 1, color.filled())))
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| Circle::new((x + 7, y), 3, color.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(1)))
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], color));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

fn decimated(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let s = stride(x.len());
    x.iter().zip(y).step_by(s).map(|(a, b)| (*a, *b)).collect()
}

const MEASURED: RGBColor = RGBColor(40, 40, 40);
const MODEL: RGBColor = RGBColor(220, 50, 30);

/// Writes the comparison plots; returns the Markdown section linking them.
pub fn comparison_plots(
    dir: &Path,
    prefix: &str,
    data: &Measurement,
    cmp: &Comparison,
    force_channel: &str,
    displacement_channel: &str,
    current_channel: &str,
) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let t = &data.time;
    let f = data.require(force_channel)?;
    let mut md = String::new();
    let file = |name: &str| format!("{prefix}{name}.svg");
    lines(
        &dir.join(file("force")),
        "Force: measured and model",
        "time (s)",
        "force (N)",
        &[
            ("measured", MEASURED, decimated(t, f), false),
            ("model", MODEL, decimated(t, &cmp.force_model), false),
        ],
        None,
    )?;
    let _ = writeln!(md, "![force]({})\n", file("force"));
    if let (Some(cm), Some(cy)) = (&cmp.current_model, data.channel(current_channel)) {
        lines(
            &dir.join(file("current")),
            "Coil current: measured and model",
            "time (s)",
            "current (A)",
            &[
                ("measured", MEASURED, decimated(t, cy), false),
                ("model", MODEL, decimated(t, cm), false),
            ],
            None,
        )?;
        let _ = writeln!(md, "![current]({})\n", file("current"));
    }
    let phase = cmp.families.first();
    lines(
        &dir.join(file("residual")),
        &format!(
            "Force residual (model - measured), regimes: {}",
            phase.map(|p| p.name.as_str()).unwrap_or("")
        ),
        "time (s)",
        "residual (N)",
        &[(
            "residual",
            RGBColor(30, 30, 160),
            decimated(t, &cmp.force_residual),
            false,
        )],
        phase.map(|p| (t.as_slice(), p.index.as_slice(), p.labels.as_slice())),
    )?;
    let _ = writeln!(md, "![residual]({})\n", file("residual"));
    if let Some(s) = data.channel(displacement_channel) {
        lines(
            &dir.join(file("loop")),
            "Force against displacement",
            "displacement (m)",
            "force (N)",
            &[
                ("measured", MEASURED, decimated(s, f), false),
                ("model", MODEL, decimated(s, &cmp.force_model), false),
            ],
            None,
        )?;
        lines(
            &dir.join(file("residual_vs_displacement")),
            "Residual against displacement",
            "displacement (m)",
            "residual (N)",
            &[(
                "residual",
                RGBColor(30, 30, 160),
                decimated(s, &cmp.force_residual),
                true,
            )],
            None,
        )?;
        let v = super::regimes::local_slope(t, s, 0.010);
        lines(
            &dir.join(file("residual_vs_velocity")),
            "Residual against velocity",
            "velocity (m/s)",
            "residual (N)",
            &[(
                "residual",
                RGBColor(30, 30, 160),
                decimated(&v, &cmp.force_residual),
                true,
            )],
            None,
        )?;
        lines(
            &dir.join(file("force_velocity")),
            "Force against velocity",
            "velocity (m/s)",
            "force (N)",
            &[
                ("measured", MEASURED, decimated(&v, f), true),
                ("model", MODEL, decimated(&v, &cmp.force_model), true),
            ],
            None,
        )?;
        for name in [
            "loop",
            "force_velocity",
            "residual_vs_displacement",
            "residual_vs_velocity",
        ] {
            let _ = writeln!(md, "![{name}]({})\n", file(name));
        }
    }
    Ok(md)
}

/// Markdown table of a comparison.
pub fn comparison_table(cmp: &Comparison) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Drive: {}; {} samples over {:.2} s; force MAE {:.3} N, RMSE {:.3} N, max {:.3} N; estimated force noise {:.3} N.\n",
        cmp.drive,
        cmp.samples,
        cmp.duration,
        cmp.force.mae,
        cmp.force.rmse,
        cmp.force.max_abs,
        cmp.estimated_force_noise
    );
    if let Some(c) = &cmp.current {
        let _ = writeln!(
            md,
            "Coil current MAE {:.4} A, max {:.4} A.\n",
            c.mae, c.max_abs
        );
    }
    let _ = writeln!(
        md,
        "| regime | share | MAE (N) | RMSE (N) | bias (N) |\n|---|---|---|---|---|"
    );
    for r in &cmp.regimes {
        if r.force.samples > 0 {
            let _ = writeln!(
                md,
                "| {}={} | {:.1} % | {:.3} | {:.3} | {:+.3} |",
                r.family,
                r.regime,
                100.0 * r.share,
                r.force.mae,
                r.force.rmse,
                r.force.bias
            );
        }
    }
    let _ = writeln!(md, "\nWorst windows:\n");
    for w in &cmp.worst_windows {
        let _ = writeln!(
            md,
            "- {:.3}–{:.3} s: MAE {:.3} N ({})",
            w.start,
            w.end,
            w.mae_force,
            w.regimes.join(", ")
        );
    }
    md
}

pub fn diagnosis_section(d: &Diagnosis) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "**{}**\n", d.summary);
    let _ = writeln!(
        md,
        "| effect | explained | significant | χ² / threshold | MAE after (N) | magnitude |\n|---|---|---|---|---|---|"
    );
    for c in &d.ranking {
        let mag = c
            .magnitude
            .as_ref()
            .map(|m| m.display())
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            md,
            "| {} | {:.2} % | {} | {:.1} / {:.1} | {:.3} | {} |",
            c.effect,
            100.0 * c.explained_fraction,
            if c.significant { "yes" } else { "no" },
            c.chi2,
            c.chi2_threshold,
            c.mae_force_after,
            mag
        );
    }
    let _ = writeln!(md);
    for c in &d.ranking {
        let _ = writeln!(md, "- {}", c.explanation);
    }
    md
}

/// Error per calibrate round (training and, if any, validation).
pub fn rounds_plot(dir: &Path, rounds: &[Round]) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let train: Vec<(f64, f64)> = rounds
        .iter()
        .map(|r| (r.round as f64, r.mae_force))
        .collect();
    let mut series = vec![("force MAE, fitted data", MODEL, train, false)];
    let val: Vec<(f64, f64)> = rounds
        .iter()
        .filter_map(|r| r.validation_mae_force.map(|v| (r.round as f64, v)))
        .collect();
    if !val.is_empty() {
        series.push(("force MAE, validation", RGBColor(30, 30, 160), val, false));
    }
    lines(
        &dir.join("rounds.svg"),
        "Error after each calibrate round",
        "round",
        "force MAE (N)",
        &series,
        None,
    )?;
    let mut md = String::from(
        "![rounds](rounds.svg)\n\n| round | added | force MAE (N) | force RMSE (N) | validation MAE (N) | why |\n|---|---|---|---|---|---|\n",
    );
    for r in rounds {
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.3} | {} | {} |",
            r.round,
            r.added.as_deref().unwrap_or("-"),
            r.mae_force,
            r.rmse_force,
            r.validation_mae_force
                .map(|v| format!("{v:.3}"))
                .unwrap_or_else(|| "-".into()),
            r.why
        );
    }
    Ok(md)
}

/// Writes `index.md` (refusing to replace one without `force`).
pub fn write_page(dir: &Path, title: &str, body: &str, force: bool) -> Result<(), String> {
    use std::io::Write;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join("index.md");
    let mut f = super::data::create_output(&path, force)?;
    write!(f, "# {title}\n\n{body}").map_err(|e| format!("{}: {e}", path.display()))
}
