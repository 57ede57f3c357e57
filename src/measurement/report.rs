//! `--report DIR`: one self-contained `report.html` a person reads (the
//! verdict first, warnings, the rounds, the regime table, the worst windows
//! with a plot each, the residual analysis, the charts, where it came from)
//! and an `index.md` with the same text, linking each chart in the page; one
//! page per command, the same for every rig.
//!
//! The charts are inline and nowhere else: one file to mail, archive or open
//! from a CI artifact, nothing beside it to go stale or missing. Each is
//! drawn from every sample and thinned to its pixels ([`crate::plot`]), so
//! the page's size does not grow with the record. Lengths and velocities are
//! shown in the registry's display units (mm, mm/s), as the regimes are named.

use std::fmt::Write as _;
use std::path::Path;

use super::adequacy::Adequacy;
use super::calibrate::Round;
use super::compare::{Comparison, Validation};
use super::data::{self, Measurement, Quantity};
use super::diagnose::Diagnosis;
use super::error::{MeasurementError, Result};
use super::fit::FittedParam;
use super::html;
use super::model::{Drive, ModelUnderTest};
use super::provenance::Provenance;
use super::study::{CalibrateOutcome, CompareOutcome, DiagnoseOutcome, FitReport, Study};
use super::warnings::Warning;
use crate::params::significant;
use crate::plot::{self, Panel, Series};

mod charts;
use charts::{Shown, comparison_plots, measured_and_model, parameter_unit, points};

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

    /// A chart: inline in the HTML under `id`, linked there from the Markdown.
    fn chart(&mut self, id: &str, name: &str, panels: &[Panel]) -> Result<()> {
        let svg = plot::svg(panels)?;
        let _ = writeln!(self.md, "[chart: {name}](report.html#{id})\n");
        self.html.push_str(&html::chart(id, &svg));
        Ok(())
    }

    fn text(md: String, html: String) -> Part {
        Part { md, html }
    }

    /// The same sentence in both.
    fn said(text: &str) -> Part {
        Part::text(format!("{text}\n\n"), html::paragraph(text))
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
/// The verdict's word and the box's colour are the message's ([`Adequacy::standing`]).
fn opening(adequacy: &Adequacy, headline: &str, warnings: &[Warning]) -> Part {
    let mut md = format!(
        "**Verdict: {}** ({})\n\n**{headline}**\n\n",
        adequacy.standing().words(),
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
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Part> {
    let mut part = Part::text(comparison_table(cmp), comparison_html(cmp));
    part.push(worst_window_plots(prefix, model, data, cmp)?);
    part.push(comparison_plots(prefix, model, data, cmp)?);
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
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<Part> {
    let f = data.require(model.channels().force)?;
    let force = Shown::column(model, model.channels().force);
    let time = Shown::of(Quantity::Time).axis("time");
    let (force_axis, residual_axis) = (force.axis("force"), force.axis("residual"));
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
                x_label: &time,
                y_label: &force_axis,
                series: measured_and_model(t, &f[a..=b], &cmp.force_model[a..=b], false),
            },
            Panel {
                title: "residual (model - measured)",
                x_label: &time,
                y_label: &residual_axis,
                series: vec![
                    Series::new("residual", points(t, &cmp.force_residual[a..=b]))
                        .color((40, 40, 40))
                        .width(1.0),
                ],
            },
        ];
        part.chart(
            &format!("{prefix}window{}", k + 1),
            &format!("worst window {}", k + 1),
            &panels,
        )?;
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

/// Parameters with their uncertainty (lengths, velocities and times in their
/// display units), or `none` when there are none to show.
fn parameters_part(params: &[FittedParam], none: &str) -> Part {
    let mut body = Part::default();
    if params.is_empty() {
        body.push(Part::said(none));
    } else {
        body.push(Part::table(&PARAMETER_HEADERS, parameter_rows(params)));
    }
    Part::headed("Parameters", body)
}

/// What calibrate says when it changed nothing.
const NO_CHANGE: &str = "No change: calibrate added nothing and refitted nothing; the model after is the model as given.";

/// Where the report came from: the tool, the command line, the date, the
/// input files, and how their columns and units were read.
fn provenance_part(p: &Provenance) -> Part {
    let mut rows = vec![
        vec!["tool".to_string(), p.tool.clone()],
        vec!["command".to_string(), p.command.clone()],
        vec!["rig".to_string(), p.rig.clone()],
        vec!["date".to_string(), p.date.clone()],
    ];
    for input in &p.inputs {
        let mut about = format!("{} rows over {:.3} s", input.rows, input.duration);
        if let (Some(bytes), Some(hash)) = (input.bytes, &input.hash) {
            let _ = write!(about, "; {bytes} bytes, FNV-1a 64 {hash}");
        }
        rows.push(vec![
            input.role.to_string(),
            format!("{} ({about})", input.path),
        ]);
        if !input.metadata.is_empty() {
            let meta: Vec<String> = (input.metadata.iter())
                .map(|(k, v)| format!("{k}: {v}"))
                .collect();
            rows.push(vec![format!("{} metadata", input.role), meta.join("; ")]);
        }
    }
    let columns: Vec<Vec<String>> = (p.columns.iter())
        .map(|c| {
            vec![
                c.name.clone(),
                c.column.clone(),
                if c.unit_given {
                    format!("{} (--unit)", c.unit)
                } else {
                    format!("{} (SI, the default)", c.unit)
                },
            ]
        })
        .collect();
    let headers = ["quantity", "column in the file", "unit in the file"];
    let md = format!(
        "{}\nColumns and units read:\n\n{}",
        markdown_table(&["", "what made this report"], &rows),
        markdown_table(&headers, &columns)
    );
    let h = format!(
        "<div class=\"provenance\">{}{}{}</div>",
        html::table(&["", "what made this report"], &rows),
        html::paragraph("Columns and units read (values converted to SI on reading):"),
        html::table(&headers, &columns)
    );
    Part::headed("Provenance", Part::text(md, h))
}

/// The provenance of a page on `record` (and `validation`, another file) as `study` read it.
fn provenance(study: &Study, record: &Measurement, validation: Option<&Measurement>) -> Part {
    provenance_part(&Provenance::of(
        study.model.rig(),
        record,
        validation,
        &study.read,
    ))
}

/// `compare --report`.
pub fn compare_page(dir: &Path, study: &Study, c: &CompareOutcome, force: bool) -> Result<()> {
    let mut page = opening(&c.adequacy, &c.adequacy.message, &c.warnings);
    page.push(comparison_part(
        "",
        study.model.as_ref(),
        &study.data,
        &c.comparison,
    )?);
    page.push(residual_part(&c.adequacy));
    page.push(provenance(study, &study.data, None));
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
    page.push(parameters_part(
        &diagnosis.reference_parameters,
        "No parameter was refitted: the model as given runs with its values.",
    ));
    page.push(residual_part(&diagnosis.adequacy));
    page.push(Part::headed(
        "The model as given",
        comparison_part("", study.model.as_ref(), &study.data, given)?,
    ));
    page.push(provenance(study, &study.data, None));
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
    page.push(parameters_part(
        &f.outcome.params,
        "No change: the fit had no parameter to move.",
    ));
    for (heading, model, cmp) in stages {
        let prefix = format!("{}_", heading.to_lowercase());
        page.push(Part::headed(
            heading,
            comparison_part(&prefix, *model, &study.data, cmp)?,
        ));
    }
    page.push(residual_part(&f.adequacy));
    page.push(provenance(study, &study.data, None));
    write_page(dir, &format!("Fit: {}", study.data.source), page, force)
}

/// `calibrate --report`: the verdict, the error per round, each round's
/// force loops, the model before and after, on the validation data, and what
/// is left. When no round changed the model, "before" is not drawn again: it
/// says "no change".
pub fn calibrate_page(
    dir: &Path,
    study: &Study,
    outcome: &CalibrateOutcome,
    validation: Option<(&Validation, &Comparison)>,
    force: bool,
) -> Result<()> {
    let c = &outcome.calibration;
    let headline = super::study::summary(c);
    let unchanged = c.rounds.len() <= 1;
    let mut page = opening(&c.adequacy, &headline, &outcome.warnings);
    page.push(Part::headed("Rounds", rounds_part(&c.rounds)));
    let last = c
        .rounds
        .last()
        .map(|r| r.parameters.as_slice())
        .unwrap_or(&[]);
    let mut parameters = parameters_part(last, NO_CHANGE);
    if unchanged && !last.is_empty() {
        // The start's own fit (a rig with a core to fit), and nothing after it.
        parameters = Part::headed(
            "Parameters",
            Part::said(&format!(
                "{NO_CHANGE} These are the start's values, fitted in round 0."
            )),
        );
        parameters.push(Part::table(&PARAMETER_HEADERS, parameter_rows(last)));
    }
    page.push(parameters);
    page.push(Part::headed(
        "After",
        comparison_part("after_", c.model.as_ref(), &study.data, &outcome.after)?,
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
        &c.rounds,
        shown,
        study.options.drive,
        study.model.report_window(),
    )?);
    if unchanged {
        page.push(Part::headed(
            "Before",
            Part::said(
                "No change: the model before calibrate is the model after it, shown under After.",
            ),
        ));
    } else {
        let first = c.rounds[0].model.as_ref();
        page.push(Part::headed(
            "Before",
            comparison_part("before_", first, &study.data, &outcome.before)?,
        ));
    }
    if let Some((v, cmp)) = validation {
        page.push(Part::headed(
            "Validation",
            comparison_part("validation_", c.model.as_ref(), &v.scored, cmp)?,
        ));
    }
    page.push(Part::headed(
        "What is left",
        diagnosis_part(&c.final_diagnosis),
    ));
    // A held-out end is the record's own: its whole length is what was read.
    let read = match validation {
        Some((v, _)) if v.data.source == study.data.source => &v.data,
        _ => &study.data,
    };
    let other = validation
        .map(|(v, _)| &v.scored)
        .filter(|v| v.source != study.data.source);
    page.push(provenance(study, read, other));
    write_page(
        dir,
        &format!("Calibrate: {}", study.data.source),
        page,
        force,
    )
}

const PARAMETER_HEADERS: [&str; 5] = ["parameter", "value", "std. error", "unit", "start"];

fn parameter_rows(params: &[FittedParam]) -> Vec<Vec<String>> {
    params
        .iter()
        .map(|p| {
            let (unit, k) = parameter_unit(p.unit);
            vec![
                p.name.to_string(),
                significant(k * p.value),
                significant(k * p.std_error),
                unit.to_string(),
                significant(k * p.start),
            ]
        })
        .collect()
}

/// Force against velocity and against displacement, measured and each
/// round's model, over `window` s in the middle of the scored part of
/// `shown` (all of it if `None`). The model runs over the whole record, so
/// its state is right where the window starts.
fn round_loops(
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
        let force = Shown::column(model, channels.force);
        let (xs, vs) = (
            Shown::column(model, channels.displacement),
            Shown::of(Quantity::Velocity),
        );
        let (x, f) = (
            xs.values(part_data.require(channels.displacement)?),
            part_data.require(channels.force)?,
        );
        let v = vs.values(&model.velocity(&part_data));
        let predicted = &model.simulate(data, drive)?.force[range.clone()];
        let title_v = format!(
            "round {}: {} - force against velocity",
            round.round,
            round.label()
        );
        let title_x = format!("round {}: force against displacement", round.round);
        let (v_axis, x_axis, f_axis) = (
            vs.axis("velocity"),
            xs.axis("displacement"),
            force.axis("force"),
        );
        let panels = [
            Panel {
                title: &title_v,
                x_label: &v_axis,
                y_label: &f_axis,
                series: measured_and_model(&v, f, predicted, false),
            },
            Panel {
                title: &title_x,
                x_label: &x_axis,
                y_label: &f_axis,
                series: measured_and_model(&x, f, predicted, false),
            },
        ];
        part.chart(
            &format!("round{}_loops", round.round),
            &format!("round {}", round.round),
            &panels,
        )?;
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
/// round labelled by what it did: the HTML's chart, and the table in both.
fn rounds_part(rounds: &[Round]) -> Part {
    let mut part = Part::text(String::new(), rounds_chart(rounds));
    part.push(rounds_table(rounds));
    part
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
