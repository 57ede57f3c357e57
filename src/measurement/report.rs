//! `--report DIR`: the SVG plots a person would look at and the Markdown
//! page that ties them together, one page per command, the same for every rig.

use std::fmt::Write as _;
use std::path::Path;

use super::calibrate::{Calibration, Round};
use super::data::{self, Measurement};
use super::diagnose::{Comparison, Diagnosis, Validation};
use super::error::{MeasurementError, Result};
use super::model::{Drive, ModelUnderTest, RegimeFamily};
use super::workflow::Study;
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

/// Writes the comparison plots; returns the Markdown section linking them.
pub fn comparison_plots(
    dir: &Path,
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<String> {
    std::fs::create_dir_all(dir).map_err(|e| MeasurementError::io(dir, e))?;
    let mut charts = time_charts(model, data, cmp)?;
    charts.extend(motion_charts(model, data, cmp)?);
    let mut md = String::new();
    for c in charts {
        let file = format!("{prefix}{}.svg", c.name);
        let panel = Panel {
            title: &c.title,
            x_label: c.axes.0,
            y_label: c.axes.1,
            series: c.series,
        };
        write_svg(&dir.join(&file), &[panel])?;
        let _ = writeln!(md, "![{}]({file})\n", c.name);
    }
    Ok(md)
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

/// A comparison's table and plots under a heading.
fn comparison_section(
    dir: &Path,
    heading: &str,
    prefix: &str,
    model: &dyn ModelUnderTest,
    data: &Measurement,
    cmp: &Comparison,
) -> Result<String> {
    let mut md = format!("\n## {heading}\n\n");
    md.push_str(&comparison_table(cmp));
    md.push_str(&comparison_plots(dir, prefix, model, data, cmp)?);
    Ok(md)
}

/// `compare --report`.
pub fn compare_page(dir: &Path, study: &Study, cmp: &Comparison, force: bool) -> Result<()> {
    let mut body = comparison_table(cmp);
    body.push_str(&comparison_plots(
        dir,
        "",
        study.model.as_ref(),
        &study.data,
        cmp,
    )?);
    write_page(
        dir,
        &format!("Compare: {}", study.data.source),
        &body,
        force,
    )
}

/// `diagnose --report`: the ranking, then the model as given.
pub fn diagnose_page(
    dir: &Path,
    study: &Study,
    d: &Diagnosis,
    given: &Comparison,
    force: bool,
) -> Result<()> {
    let mut body = diagnosis_section(d);
    body.push_str(&comparison_section(
        dir,
        "The model as given",
        "",
        study.model.as_ref(),
        &study.data,
        given,
    )?);
    write_page(
        dir,
        &format!("Diagnose: {}", study.data.source),
        &body,
        force,
    )
}

/// `fit --report`: the model before and after, each under its heading.
pub fn fit_page(
    dir: &Path,
    study: &Study,
    stages: &[(&str, &dyn ModelUnderTest, &Comparison)],
    force: bool,
) -> Result<()> {
    let mut body = String::new();
    for (heading, model, cmp) in stages {
        let prefix = format!("{}_", heading.to_lowercase());
        body.push_str(&comparison_section(
            dir,
            heading,
            &prefix,
            *model,
            &study.data,
            cmp,
        )?);
    }
    write_page(dir, &format!("Fit: {}", study.data.source), &body, force)
}

/// `calibrate --report`: the error per round, each round's force loops, the
/// model before and after, on the validation data, and what is left.
pub fn calibrate_page(
    dir: &Path,
    study: &Study,
    c: &Calibration,
    [before, after]: [&Comparison; 2],
    validation: Option<(&Validation, &Comparison)>,
    force: bool,
) -> Result<()> {
    let mut body = rounds_plot(dir, &c.rounds)?;
    // The loops show the validation data if there is any: what the fit never saw.
    let fitted;
    let shown = match validation {
        Some((v, _)) => v,
        None => {
            fitted = Validation::whole(study.data.clone());
            &fitted
        }
    };
    body.push_str(&round_loops(
        dir,
        &c.rounds,
        shown,
        study.options.drive,
        study.model.report_window(),
    )?);
    let first = c.rounds[0].model.as_ref();
    body.push_str(&comparison_section(
        dir,
        "Before",
        "before_",
        first,
        &study.data,
        before,
    )?);
    body.push_str(&comparison_section(
        dir,
        "After",
        "after_",
        c.model.as_ref(),
        &study.data,
        after,
    )?);
    if let Some((v, cmp)) = validation {
        body.push_str(&comparison_section(
            dir,
            "Validation",
            "validation_",
            c.model.as_ref(),
            &v.scored,
            cmp,
        )?);
    }
    body.push_str("\n## What is left\n\n");
    body.push_str(&diagnosis_section(&c.final_diagnosis));
    write_page(
        dir,
        &format!("Calibrate: {}", study.data.source),
        &body,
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
) -> Result<String> {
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
    let part = data.slice(range.clone());
    let mut md = format!(
        "\n## Force loops by round\n\nMeasured and model on `{}`, {:.2}–{:.2} s.\n\n",
        shown.scored.source,
        part.time[0],
        part.time[part.len() - 1]
    );
    for round in rounds {
        let model = round.model.as_ref();
        let channels = model.channels();
        let (x, f) = (
            part.require(channels.displacement)?,
            part.require(channels.force)?,
        );
        let v = model.velocity(&part);
        let predicted: Vec<f64> = model.simulate(data, drive)?.force[range.clone()]
            .iter()
            .map(|p| p + round.offset)
            .collect();
        let title_v = format!(
            "round {}: {} - force against velocity",
            round.round,
            round.label()
        );
        let title_x = format!("round {}: force against displacement", round.round);
        let name = format!("round{}_loops.svg", round.round);
        let panels = [
            Panel {
                title: &title_v,
                x_label: "velocity (m/s)",
                y_label: "force (N)",
                series: measured_and_model(&v, f, &predicted, false),
            },
            Panel {
                title: &title_x,
                x_label: "displacement (m)",
                y_label: "force (N)",
                series: measured_and_model(x, f, &predicted, false),
            },
        ];
        write_svg(&dir.join(&name), &panels)?;
        let _ = writeln!(md, "![round {}]({name})\n", round.round);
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

/// Error per calibrate round (fitted data and, if any, validation): plot and table.
pub fn rounds_plot(dir: &Path, rounds: &[Round]) -> Result<String> {
    std::fs::create_dir_all(dir).map_err(|e| MeasurementError::io(dir, e))?;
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
    write_svg(
        &dir.join("rounds.svg"),
        &[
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
        ],
    )?;
    let mut md = String::from(
        "![rounds](rounds.svg)\n\n| round | added | force MAE (N) | force RMSE (N) | validation MAE (N) | validation RMSE (N) | why |\n|---|---|---|---|---|---|---|\n",
    );
    let cell = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    for r in rounds {
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.3} | {} | {} | {} |",
            r.round,
            r.label(),
            r.mae_force,
            r.rmse_force,
            cell(r.validation_mae_force),
            cell(r.validation_rmse_force),
            r.why
        );
    }
    Ok(md)
}

/// Writes `index.md` (refusing to replace one without `force`).
pub fn write_page(dir: &Path, title: &str, body: &str, force: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| MeasurementError::io(dir, e))?;
    data::write_output(
        &dir.join("index.md"),
        &format!("# {title}\n\n{body}"),
        force,
    )
}
