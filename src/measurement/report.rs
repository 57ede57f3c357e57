//! `--report DIR`: one self-contained `report.html` a person reads (the
//! verdict first, warnings, the rounds, the regime table, the worst windows
//! with a plot each, the residual analysis, the charts), the SVG files it
//! inlines and an `index.md` linking them; one page per command, the same for
//! every rig.

use std::fmt::Write as _;
use std::path::Path;

use super::adequacy::Adequacy;
use super::calibrate::Round;
use super::compare::{Comparison, Validation};
use super::data::{self, Measurement};
use super::diagnose::Diagnosis;
use super::error::{MeasurementError, Result};
use super::fit::FittedParam;
use super::html;
use super::model::{Drive, ModelUnderTest, RegimeFamily};
use super::study::{CalibrateOutcome, CompareOutcome, DiagnoseOutcome, FitReport, Study};
use super::warnings::Warning;
use crate::params::significant;
use crate::plot::{Panel, Series, write_svg};

/// At most this many points per plotted series (SVGs stay small and fast).
const MAX_POINTS: usize = 4000;

fn decimated(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let stride = x.len().div_ceil(MAX_POINTS).max(1);
    x.iter()
        .zip(y)
        .step_by(stride)
        .map(|(a, b)| (*a, *b))
        .collect()
}

/// One chart of a page, in its own file.
struct Chart {
    /// File stem and image name.
    name: &'static str,
    title: String,
    axes: (&'static str, &'static str),
    series: Vec<Series>,
}

impl Chart {
    fn new(
        name: &'static str,
        title: &str,
        axes: (&'static str, &'static str),
        series: Vec<Series>,
    ) -> Self {
        Self {
            name,
            title: title.to_string(),
            axes,
            series,
        }
    }
}

/// Measured and model against the same x.
fn measured_and_model(x: &[f64], measured: &[f64], model: &[f64], dots: bool) -> Vec<Series> {
    let (a, b) = (decimated(x, measured), decimated(x, model));
    if dots {
        vec![Series::dots("measured", a), Series::dots("model", b)]
    } else {
        vec![Series::reference("measured", a), Series::new("model", b)]
    }
}

/// A regime family as background bands: one series of time spans per regime.
fn bands(time: &[f64], family: &RegimeFamily) -> Vec<Series> {
    let mut spans = vec![Vec::new(); family.labels.len()];
    let mut k = 0;
    while k < time.len() {
        let mut j = k;
        while j + 1 < time.len() && family.index[j + 1] == family.index[k] {
            j += 1;
        }
        if let Some(i) = family.index[k] {
            spans[i as usize].push((time[k], time[j]));
        }
        k = j + 1;
    }
    family
        .labels
        .iter()
        .zip(spans)
        .map(|(label, s)| Series::bands(label.as_str(), s))
        .collect()
}

/// Writes the comparison plots; returns the page part linking (Markdown) and inlining (HTML) them.
pub fn comparison_plots(
    dir: &Path,
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Part> {
    std::fs::create_dir_all(dir).map_err(|e| MeasurementError::io(dir, e))?;
    let mut charts = time_charts(model, data, cmp)?;
    charts.extend(motion_charts(model, data, cmp)?);
    let mut part = Part::default();
    for c in charts {
        let file = format!("{prefix}{}.svg", c.name);
        let panel = Panel {
            title: &c.title,
            x_label: c.axes.0,
            y_label: c.axes.1,
            series: c.series,
        };
        part.svg(dir, &file, c.name, &[panel])?;
    }
    Ok(part)
}

/// Force, current (if predicted) and the residual over the regimes, against time.
fn time_charts(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Vec<Chart>> {
    let channels = model.channels();
    let t = &data.time;
    let f = data.require(channels.force)?;
    let mut charts = vec![Chart::new(
        "force",
        "Force: measured and model",
        ("time (s)", "force (N)"),
        measured_and_model(t, f, &cmp.force_model, false),
    )];
    if let (Some(cm), Some(cy)) = (&cmp.current_model, data.channel(channels.command)) {
        charts.push(Chart::new(
            "current",
            "Coil current: measured and model",
            ("time (s)", "current (A)"),
            measured_and_model(t, cy, cm, false),
        ));
    }
    let phase = cmp.families.first();
    let mut series = phase.map(|p| bands(t, p)).unwrap_or_default();
    series.push(Series::new("residual", decimated(t, &cmp.force_residual)));
    let title = format!(
        "Force residual (model - measured), regimes: {}",
        phase.map(|p| p.name.as_str()).unwrap_or("")
    );
    charts.push(Chart::new(
        "residual",
        &title,
        ("time (s)", "residual (N)"),
        series,
    ));
    Ok(charts)
}

/// Force and residual against displacement and velocity, if the record has the motion.
fn motion_charts(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Vec<Chart>> {
    let channels = model.channels();
    let Some(s) = data.channel(channels.displacement) else {
        return Ok(Vec::new());
    };
    let f = data.require(channels.force)?;
    let v = model.velocity(data);
    let dots = |x: &[f64]| vec![Series::dots("residual", decimated(x, &cmp.force_residual))];
    Ok(vec![
        Chart::new(
            "loop",
            "Force against displacement",
            ("displacement (m)", "force (N)"),
            measured_and_model(s, f, &cmp.force_model, false),
        ),
        Chart::new(
            "force_velocity",
            "Force against velocity",
            ("velocity (m/s)", "force (N)"),
            measured_and_model(&v, f, &cmp.force_model, true),
        ),
        Chart::new(
            "residual_vs_displacement",
            "Residual against displacement",
            ("displacement (m)", "residual (N)"),
            dots(s),
        ),
        Chart::new(
            "residual_vs_velocity",
            "Residual against velocity",
            ("velocity (m/s)", "residual (N)"),
            dots(&v),
        ),
    ])
}

/// A piece of both pages: Markdown for `index.md`, HTML for `report.html`.
#[derive(Default)]
pub struct Part {
    pub md: String,
    pub html: String,
}

impl Part {
    fn push(&mut self, other: Part) {
        self.md.push_str(&other.md);
        self.html.push_str(&other.html);
    }

    /// Under a heading in both.
    fn headed(heading: &str, body: Part) -> Part {
        Part {
            md: format!("\n## {heading}\n\n{}", body.md),
            html: html::section(heading, &body.html),
        }
    }

    /// A chart file: linked in the Markdown, inlined in the HTML.
    fn svg(&mut self, dir: &Path, file: &str, name: &str, panels: &[Panel]) -> Result<()> {
        write_svg(&dir.join(file), panels)?;
        let _ = writeln!(self.md, "![{name}]({file})\n");
        self.html.push_str(&html::inline_svg(&dir.join(file))?);
        Ok(())
    }

    fn text(md: String, html: String) -> Part {
        Part { md, html }
    }

    /// A table in both, from one header row.
    fn table(headers: &[&str], rows: Vec<Vec<String>>) -> Part {
        Part {
            md: markdown_table(headers, &rows),
            html: html::table(headers, &rows),
        }
    }
}

fn markdown_table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut md = format!(
        "| {} |\n|{}\n",
        headers.join(" | "),
        "---|".repeat(headers.len())
    );
    for row in rows {
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    md
}

/// The verdict, the summary line and the warnings: what a page opens with.
fn opening(adequacy: &Adequacy, headline: &str, warnings: &[Warning]) -> Part {
    let mut md = format!(
        "**Verdict: {}** ({})\n\n**{headline}**\n\n",
        adequacy.verdict.words(),
        adequacy.message
    );
    if !warnings.is_empty() {
        md.push_str("Warnings:\n\n");
        for w in warnings {
            let _ = writeln!(md, "- {}", w.message);
        }
        md.push('\n');
    }
    let mut h = html::verdict(adequacy, headline);
    if !headline.contains(&adequacy.message) {
        h.push_str(&html::paragraph(&adequacy.message));
    }
    h.push_str(&html::warnings(warnings));
    Part::text(md, h)
}

/// A comparison's figures, regime table, worst windows (a plot each) and charts.
fn comparison_part(
    dir: &Path,
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Part> {
    let mut part = Part::text(comparison_table(cmp), comparison_html(cmp));
    part.push(worst_window_plots(dir, prefix, model, data, cmp)?);
    part.push(comparison_plots(dir, prefix, model, data, cmp)?);
    Ok(part)
}

/// One sentence on the run and its force error, for the Markdown and the HTML report.
fn comparison_summary(cmp: &Comparison) -> String {
    format!(
        "Drive: {}; {} samples over {:.2} s; force MAE {:.3} N, RMSE {:.3} N, max {:.3} N; estimated force noise {:.3} N.",
        cmp.drive,
        cmp.samples,
        cmp.duration,
        cmp.force.mae,
        cmp.force.rmse,
        cmp.force.max_abs,
        cmp.estimated_force_noise
    )
}

/// The coil current's error, when the model predicts the current.
fn current_summary(cmp: &Comparison) -> Option<String> {
    cmp.current
        .map(|c| format!("Coil current MAE {:.4} A, max {:.4} A.", c.mae, c.max_abs))
}

/// The figures and the regime table as HTML.
fn comparison_html(cmp: &Comparison) -> String {
    let mut out = html::paragraph(&format!(
        "{}{}",
        comparison_summary(cmp),
        current_summary(cmp)
            .map(|c| format!(" {c}"))
            .unwrap_or_default()
    ));
    let rows: Vec<Vec<String>> = cmp
        .regimes
        .iter()
        .filter(|r| r.force.samples > 0)
        .map(|r| {
            vec![
                format!("{}={}", r.family, r.regime),
                format!("{:.1} %", 100.0 * r.share),
                format!("{:.3}", r.force.mae),
                format!("{:.3}", r.force.rmse),
                format!("{:+.3}", r.force.bias),
            ]
        })
        .collect();
    out.push_str(&html::table(
        &["regime", "share", "MAE (N)", "RMSE (N)", "bias (N)"],
        &rows,
    ));
    out
}

/// Worst windows with a chart each: measured and model force, and the residual.
fn worst_window_plots(
    dir: &Path,
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Part> {
    let f = data.require(model.channels().force)?;
    let mut part = Part::text(
        "\nWorst windows, plotted:\n\n".into(),
        html::paragraph("The worst windows:"),
    );
    for (k, w) in cmp.worst_windows.iter().take(3).enumerate() {
        let margin = 0.5 * (w.end - w.start);
        let range: Vec<usize> = (0..data.len())
            .filter(|&i| data.time[i] >= w.start - margin && data.time[i] <= w.end + margin)
            .collect();
        let (Some(&a), Some(&b)) = (range.first(), range.last()) else {
            continue;
        };
        let t = &data.time[a..=b];
        let title = format!(
            "Worst window {}: {:.3}-{:.3} s, MAE {:.3} N ({})",
            k + 1,
            w.start,
            w.end,
            w.mae_force,
            w.regimes.join(", ")
        );
        let panels = [
            Panel {
                title: &title,
                x_label: "time (s)",
                y_label: "force (N)",
                series: measured_and_model(t, &f[a..=b], &cmp.force_model[a..=b], false),
            },
            Panel {
                title: "residual (model - measured)",
                x_label: "time (s)",
                y_label: "residual (N)",
                series: vec![Series::new(
                    "residual",
                    decimated(t, &cmp.force_residual[a..=b]),
                )],
            },
        ];
        let file = format!("{prefix}window{}.svg", k + 1);
        part.svg(dir, &file, &format!("worst window {}", k + 1), &panels)?;
    }
    Ok(part)
}

/// The residual analysis of a verdict.
fn residual_part(a: &Adequacy) -> Part {
    let r = &a.residual_analysis;
    let mut md = format!(
        "Autocorrelation at one sample {:.3} (99 % bound {:.4}): {}.\n\n| input | peak correlation | lag (ms) | bound | independent |\n|---|---|---|---|---|\n",
        r.autocorrelation.get(1).copied().unwrap_or(0.0),
        r.autocorrelation_bound,
        if r.white { "white" } else { "not white" }
    );
    for c in &r.cross {
        let _ = writeln!(
            md,
            "| {} | {:+.3} | {:+.1} | {:.3} | {} |",
            c.input,
            c.peak,
            1e3 * c.lag,
            c.bound,
            if c.independent() { "yes" } else { "no" }
        );
    }
    Part::headed(
        "Residual analysis",
        Part::text(md, html::residual_analysis(r)),
    )
}

/// Parameters with their uncertainty.
fn parameters_part(params: &[FittedParam]) -> Part {
    let rows = params
        .iter()
        .map(|p| {
            vec![
                p.name.to_string(),
                significant(p.value),
                significant(p.std_error),
                p.unit.to_string(),
                significant(p.start),
            ]
        })
        .collect();
    let table = Part::table(&["parameter", "value", "std. error", "unit", "start"], rows);
    Part::headed("Parameters", table)
}

/// `compare --report`.
pub fn compare_page(dir: &Path, study: &Study, c: &CompareOutcome, force: bool) -> Result<()> {
    let mut page = opening(&c.adequacy, &c.adequacy.message, &c.warnings);
    page.push(comparison_part(
        dir,
        "",
        study.model.as_ref(),
        &study.data,
        &c.comparison,
    )?);
    page.push(residual_part(&c.adequacy));
    write_page(dir, &format!("Compare: {}", study.data.source), page, force)
}

/// `diagnose --report`: the verdict, the ranking, then the model as given.
pub fn diagnose_page(
    dir: &Path,
    study: &Study,
    d: &DiagnoseOutcome,
    given: &Comparison,
    force: bool,
) -> Result<()> {
    let diagnosis = &d.diagnosis;
    let mut page = opening(&diagnosis.adequacy, &diagnosis.summary, &d.warnings);
    page.push(Part::headed("Diagnosis", diagnosis_part(diagnosis)));
    page.push(parameters_part(&diagnosis.reference_parameters));
    page.push(residual_part(&diagnosis.adequacy));
    page.push(Part::headed(
        "The model as given",
        comparison_part(dir, "", study.model.as_ref(), &study.data, given)?,
    ));
    write_page(
        dir,
        &format!("Diagnose: {}", study.data.source),
        page,
        force,
    )
}

/// `fit --report`: the model before and after, each under its heading.
pub fn fit_page(
    dir: &Path,
    study: &Study,
    f: &FitReport,
    stages: &[(&str, &dyn ModelUnderTest, &Comparison)],
    force: bool,
) -> Result<()> {
    let mut page = opening(&f.adequacy, &f.adequacy.message, &f.warnings);
    page.push(parameters_part(&f.outcome.params));
    for (heading, model, cmp) in stages {
        let prefix = format!("{}_", heading.to_lowercase());
        page.push(Part::headed(
            heading,
            comparison_part(dir, &prefix, *model, &study.data, cmp)?,
        ));
    }
    page.push(residual_part(&f.adequacy));
    write_page(dir, &format!("Fit: {}", study.data.source), page, force)
}

/// `calibrate --report`: the verdict, the error per round, each round's
/// force loops, the model before and after, on the validation data, and what is left.
pub fn calibrate_page(
    dir: &Path,
    study: &Study,
    outcome: &CalibrateOutcome,
    validation: Option<(&Validation, &Comparison)>,
    force: bool,
) -> Result<()> {
    let c = &outcome.calibration;
    let headline = super::study::summary(c);
    let mut page = opening(&c.adequacy, &headline, &outcome.warnings);
    page.push(Part::headed("Rounds", rounds_part(dir, &c.rounds)?));
    let last = c
        .rounds
        .last()
        .map(|r| r.parameters.as_slice())
        .unwrap_or(&[]);
    page.push(parameters_part(last));
    page.push(Part::headed(
        "After",
        comparison_part(dir, "after_", c.model.as_ref(), &study.data, &outcome.after)?,
    ));
    page.push(residual_part(&c.adequacy));
    // The loops show the validation data if there is any: what the fit never saw.
    let fitted;
    let shown = match validation {
        Some((v, _)) => v,
        None => {
            fitted = Validation::whole(study.data.clone());
            &fitted
        }
    };
    page.push(round_loops(
        dir,
        &c.rounds,
        shown,
        study.options.drive,
        study.model.report_window(),
    )?);
    let first = c.rounds[0].model.as_ref();
    page.push(Part::headed(
        "Before",
        comparison_part(dir, "before_", first, &study.data, &outcome.before)?,
    ));
    if let Some((v, cmp)) = validation {
        page.push(Part::headed(
            "Validation",
            comparison_part(dir, "validation_", c.model.as_ref(), &v.scored, cmp)?,
        ));
    }
    page.push(Part::headed(
        "What is left",
        diagnosis_part(&c.final_diagnosis),
    ));
    write_page(
        dir,
        &format!("Calibrate: {}", study.data.source),
        page,
        force,
    )
}

/// Force against velocity and against displacement, measured and each
/// round's model, over `window` s in the middle of the scored part of
/// `shown` (all of it if `None`). The model runs over the whole record, so
/// its state is right where the window starts.
fn round_loops(
    dir: &Path,
    rounds: &[Round],
    shown: &Validation,
    drive: Drive,
    window: Option<f64>,
) -> Result<Part> {
    let (data, end) = (&shown.data, shown.data.len());
    let range = match window {
        Some(w) => {
            let mid = shown.from + (end - shown.from) / 2;
            let span = data.time[mid..]
                .iter()
                .take_while(|&&t| t - data.time[mid] < w)
                .count();
            mid..(mid + span.max(2)).min(end)
        }
        None => shown.from..end,
    };
    let part_data = data.slice(range.clone());
    let intro = format!(
        "Measured and model on `{}`, {:.2}–{:.2} s.\n\n",
        shown.scored.source,
        part_data.time[0],
        part_data.time[part_data.len() - 1]
    );
    let mut part = Part::text(intro.clone(), html::paragraph(&intro));
    for round in rounds {
        let model = round.model.as_ref();
        let channels = model.channels();
        let (x, f) = (
            part_data.require(channels.displacement)?,
            part_data.require(channels.force)?,
        );
        let v = model.velocity(&part_data);
        let predicted = &model.simulate(data, drive)?.force[range.clone()];
        let title_v = format!(
            "round {}: {} - force against velocity",
            round.round,
            round.label()
        );
        let title_x = format!("round {}: force against displacement", round.round);
        let panels = [
            Panel {
                title: &title_v,
                x_label: "velocity (m/s)",
                y_label: "force (N)",
                series: measured_and_model(&v, f, predicted, false),
            },
            Panel {
                title: &title_x,
                x_label: "displacement (m)",
                y_label: "force (N)",
                series: measured_and_model(x, f, predicted, false),
            },
        ];
        let name = format!("round{}_loops.svg", round.round);
        part.svg(dir, &name, &format!("round {}", round.round), &panels)?;
    }
    Ok(Part::headed("Force loops by round", part))
}

/// Markdown table of a comparison.
pub fn comparison_table(cmp: &Comparison) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "{}\n", comparison_summary(cmp));
    if let Some(c) = current_summary(cmp) {
        let _ = writeln!(md, "{c}\n");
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

/// The ranking: a table, then each candidate's line.
fn diagnosis_part(d: &Diagnosis) -> Part {
    let md = diagnosis_section(d);
    let mut h = html::paragraph(&d.summary);
    h.push_str(&html::table(&RANKING_HEADERS, &ranking_rows(d)));
    h.push_str("<ul>");
    for c in &d.ranking {
        let _ = write!(h, "<li>{}</li>", html::escape(&c.explanation));
    }
    h.push_str("</ul>");
    Part::text(md, h)
}

const RANKING_HEADERS: [&str; 9] = [
    "change",
    "kind",
    "explained",
    "held-out",
    "of the misfit",
    "significant",
    "χ² / threshold",
    "MAE after (N)",
    "magnitude",
];

fn ranking_rows(d: &Diagnosis) -> Vec<Vec<String>> {
    d.ranking
        .iter()
        .map(|c| {
            vec![
                c.effect.clone(),
                c.kind.to_string(),
                format!("{:.2} %", 100.0 * c.evidence.explained_fraction),
                format!("{:.2} %", 100.0 * c.evidence.held_out_fraction),
                format!("{:.0} %", 100.0 * c.evidence.excess_fraction),
                if c.significant { "yes" } else { "no" }.into(),
                format!("{:.1} / {:.1}", c.evidence.chi2, c.evidence.chi2_threshold),
                format!("{:.3}", c.mae_force_after),
                c.magnitude
                    .as_ref()
                    .map(|m| m.display())
                    .unwrap_or_else(|| "-".into()),
            ]
        })
        .collect()
}

pub fn diagnosis_section(d: &Diagnosis) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "**{}**\n", d.summary);
    md.push_str(&markdown_table(&RANKING_HEADERS, &ranking_rows(d)));
    let _ = writeln!(md);
    for c in &d.ranking {
        let _ = writeln!(md, "- {}", c.explanation);
    }
    md
}

/// Error per calibrate round (fitted data and, if any, validation), each
/// round labelled by what it did: the SVG linked from the Markdown, the
/// HTML's own chart, and the table in both.
fn rounds_part(dir: &Path, rounds: &[Round]) -> Result<Part> {
    std::fs::create_dir_all(dir).map_err(|e| MeasurementError::io(dir, e))?;
    write_svg(&dir.join("rounds.svg"), &rounds_panels(rounds))?;
    let mut part = Part::text("![rounds](rounds.svg)\n\n".into(), rounds_chart(rounds));
    part.push(rounds_table(rounds));
    Ok(part)
}

/// MAE and RMSE against the round, fitted data and validation data apart.
fn rounds_panels(rounds: &[Round]) -> [Panel<'static>; 2] {
    let per_round = |f: fn(&Round) -> Option<f64>| -> Vec<(f64, f64)> {
        rounds
            .iter()
            .filter_map(|r| f(r).map(|v| (r.round as f64, v)))
            .collect()
    };
    let panel =
        |title, y_label, fitted: fn(&Round) -> Option<f64>, held: fn(&Round) -> Option<f64>| {
            let mut series = vec![Series::new("fitted data", per_round(fitted))];
            let validation = per_round(held);
            if !validation.is_empty() {
                series.push(Series::new("validation data", validation));
            }
            Panel {
                title,
                x_label: "round",
                y_label,
                series,
            }
        };
    [
        panel(
            "Force MAE after each calibrate round",
            "force MAE (N)",
            |r| Some(r.mae_force),
            |r| r.validation_mae_force,
        ),
        panel(
            "Force RMSE after each calibrate round",
            "force RMSE (N)",
            |r| Some(r.rmse_force),
            |r| r.validation_rmse_force,
        ),
    ]
}

/// The HTML page's chart: RMSE by round, each bar named by what the round did.
fn rounds_chart(rounds: &[Round]) -> String {
    let labels: Vec<String> = rounds
        .iter()
        .map(|r| format!("{} {}", r.round, r.label()))
        .collect();
    let mut series = vec![(
        "fitted data",
        rounds.iter().map(|r| Some(r.rmse_force)).collect(),
    )];
    if rounds.iter().any(|r| r.validation_rmse_force.is_some()) {
        series.push((
            "validation data",
            rounds.iter().map(|r| r.validation_rmse_force).collect(),
        ));
    }
    html::rounds_chart(&labels, &series, "force RMSE (N)")
}

fn rounds_table(rounds: &[Round]) -> Part {
    let cell = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    let rows = rounds
        .iter()
        .map(|r| {
            vec![
                r.round.to_string(),
                r.label(),
                format!("{:.3}", r.mae_force),
                format!("{:.3}", r.rmse_force),
                cell(r.validation_mae_force),
                cell(r.validation_rmse_force),
                r.why.clone(),
            ]
        })
        .collect();
    Part::table(
        &[
            "round",
            "did",
            "force MAE (N)",
            "force RMSE (N)",
            "validation MAE (N)",
            "validation RMSE (N)",
            "why",
        ],
        rows,
    )
}

fn write_page(dir: &Path, title: &str, page: Part, force: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| MeasurementError::io(dir, e))?;
    data::write_output(
        &dir.join("index.md"),
        &format!(
            "# {title}\n\nA self-contained version with the plots inline: [report.html](report.html).\n\n{}",
            page.md
        ),
        force,
    )?;
    data::write_output(
        &dir.join("report.html"),
        &html::page(title, &[page.html]),
        force,
    )
}
