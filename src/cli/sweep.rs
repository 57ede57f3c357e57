//! `mrpedal sweep`: a design table of cases through the batch engine, one
//! result row per case, written as it completes.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::batch::{self, Case};
use crate::sim::Figures;

use super::SweepArgs;

pub fn run(args: SweepArgs) -> Result<()> {
    let Design {
        columns,
        cases,
        lines,
    } = read_design(&args.design)?;
    let runs = batch::prepare_all(&cases).map_err(|e| {
        anyhow::anyhow!(
            "{}: line {}: {}",
            args.design.display(),
            lines[e.index],
            e.reason
        )
    })?;
    if args.out.exists() && !args.force {
        bail!(
            "{}: already exists; pass --force to overwrite it",
            args.out.display()
        );
    }
    // Straight into the file, each row flushed: what was written before a
    // Ctrl-C stays there (no temporary file that an interrupt would leave behind).
    let file = std::fs::File::create(&args.out)
        .with_context(|| format!("{}: cannot write it", args.out.display()))?;
    let mut out = std::io::BufWriter::new(file);
    let header: Vec<&str> = std::iter::once("case")
        .chain(columns.iter().map(|(name, _)| name.as_str()))
        .chain(Figures::NAMES)
        .collect();
    writeln!(out, "{}", header.join(","))?;
    out.flush()?;
    let bar = indicatif::ProgressBar::new(runs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases [{elapsed} < {eta}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut failed = None;
    batch::evaluate_in_order(&runs, args.workers, |k, figures| {
        let row = result_row(k, &columns, &figures);
        match writeln!(out, "{row}").and_then(|()| out.flush()) {
            Ok(()) => {
                bar.inc(1);
                true
            }
            Err(e) => {
                failed = Some(e);
                false
            }
        }
    });
    bar.finish_and_clear();
    if let Some(e) = failed {
        bail!("{}: writing stopped: {e}", args.out.display());
    }
    eprintln!("{}: {} cases", args.out.display(), runs.len());
    Ok(())
}

/// A design table read.
struct Design {
    /// Name and every row's cell, as given.
    columns: Vec<(String, Vec<String>)>,
    cases: Vec<Case>,
    /// Each case's line in the file, for messages.
    lines: Vec<u64>,
}

/// Reads a design: a header of case fields (`scenario` required) and
/// parameter names, one case per row; `#` starts a comment line.
fn read_design(path: &Path) -> Result<Design> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("{}: cannot read it", path.display()))?;
    let names: Vec<String> = reader.headers()?.iter().map(str::to_string).collect();
    if !names.iter().any(|n| n == "scenario") {
        bail!(
            "{}: no `scenario` column; a design has one case per row, columns {} and parameters by name (`mrpedal params`)",
            path.display(),
            batch::FIELDS.join(", ")
        );
    }
    for (k, name) in names.iter().enumerate() {
        if names[..k].contains(name) {
            bail!("{}: column `{name}` twice", path.display());
        }
    }
    let mut columns: Vec<(String, Vec<String>)> =
        names.iter().map(|n| (n.clone(), Vec::new())).collect();
    let (mut cases, mut lines) = (Vec::new(), Vec::new());
    for record in reader.records() {
        let record = record.with_context(|| format!("{}", path.display()))?;
        let line = record.position().map_or(0, |p| p.line());
        let mut case = Case::new("");
        for ((name, cells), text) in columns.iter_mut().zip(record.iter()) {
            case.set_text(name, text)
                .map_err(|e| anyhow::anyhow!("{}: line {line}: {e}", path.display()))?;
            cells.push(text.to_string());
        }
        cases.push(case);
        lines.push(line);
    }
    Ok(Design {
        columns,
        cases,
        lines,
    })
}

/// One result row: the case's number, its design cells, its figures (an
/// empty cell: no braking time). Numbers print in Rust's shortest form
/// that reads back to the same bits.
fn result_row(k: usize, columns: &[(String, Vec<String>)], figures: &Figures) -> String {
    let cells = columns.iter().map(|(_, cells)| quoted(&cells[k]));
    let values = figures
        .values()
        .map(|v| v.map(|x| x.to_string()).unwrap_or_default());
    std::iter::once((k + 1).to_string())
        .chain(cells)
        .chain(values)
        .collect::<Vec<_>>()
        .join(",")
}

/// A cell as CSV needs it: quoted if it holds a comma or a quote.
fn quoted(cell: &str) -> String {
    if cell.contains([',', '"', '\n']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell.to_string()
    }
}
