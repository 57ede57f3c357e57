//! Input sanity: what a glance at the record shows before any model runs. A
//! column whose spread cannot be its quantity in the unit given (a pedal
//! stroke of 0.12 mm is a stroke in metres read as millimetres), a column
//! that never changes, irregular sampling, gaps, an encoder's steps. Each is
//! a warning with the likely fix; nothing is silently mended. What cannot be
//! a record of the rig at all is refused before, by [`super::guard`].

use std::collections::BTreeMap;

use super::data::{Measurement, unit_factor, units_of};
use super::model::{ColumnDef, ModelUnderTest};
use super::warnings::{Warning, WarningKind};

/// A sampling interval this far from the median counts as irregular.
const JITTER: f64 = 0.05;

/// An interval this many times the median is a gap.
const GAP: f64 = 3.0;

/// Every warning about the record's columns and time axis; `smoothing`: the
/// column the model reconstructs from its quantum crossings when it is quantised.
pub fn check(
    data: &Measurement,
    columns: &[ColumnDef],
    units: &BTreeMap<String, String>,
    smoothing: Option<&str>,
) -> Vec<Warning> {
    let mut out = Vec::new();
    for def in columns {
        if let Some(y) = data.channel(def.name) {
            out.extend(spread(def, y, units.get(def.name).map(String::as_str)));
        }
    }
    if let Some(name) = smoothing
        && let Some(q) = data.channel(name).and_then(quantum)
    {
        let unit = columns
            .iter()
            .find(|c| c.name == name)
            .map(si_unit)
            .unwrap_or("");
        let message = format!(
            "{name} moves in steps of {} (an encoder): the model is driven by the motion through its step crossings; a release shows only half a step after it began",
            shown(q, unit)
        );
        out.push(
            Warning::new(WarningKind::Quantised, message)
                .column(name)
                .value(q),
        );
    }
    out.extend(sampling(&data.time));
    out
}

/// The checked record's inputs outside the range the model was fitted on
/// (by more than a fifth of that range): the motion, its speed and the
/// command. A calibrated model checked there is extrapolating.
pub fn extrapolation(
    model: &dyn ModelUnderTest,
    fitted: &Measurement,
    checked: &Measurement,
) -> Vec<Warning> {
    let channels = model.channels();
    let range = |y: &[f64]| {
        y.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            })
    };
    let speed = |d: &Measurement| {
        model
            .velocity(d)
            .iter()
            .map(|v| v.abs())
            .collect::<Vec<f64>>()
    };
    let inputs: [(&str, &str, Vec<f64>, Vec<f64>); 3] = [
        (
            channels.displacement,
            "m",
            fitted
                .channel(channels.displacement)
                .unwrap_or(&[])
                .to_vec(),
            checked
                .channel(channels.displacement)
                .unwrap_or(&[])
                .to_vec(),
        ),
        ("speed", "m/s", speed(fitted), speed(checked)),
        (
            channels.command,
            "",
            fitted.channel(channels.command).unwrap_or(&[]).to_vec(),
            checked.channel(channels.command).unwrap_or(&[]).to_vec(),
        ),
    ];
    let mut out = Vec::new();
    for (name, unit, a, b) in inputs {
        if a.is_empty() || b.is_empty() {
            continue;
        }
        let ((lo, hi), (clo, chi)) = (range(&a), range(&b));
        let margin = 0.2 * (hi - lo).abs().max(1e-12);
        if chi > hi + margin || clo < lo - margin {
            let message = format!(
                "extrapolation: the validation's {name} spans {} to {} {unit}, the fitted part only {} to {} {unit}: the calibrated model is checked where it was not fitted",
                crate::params::significant(clo),
                crate::params::significant(chi),
                crate::params::significant(lo),
                crate::params::significant(hi)
            );
            out.push(Warning::new(WarningKind::Extrapolation, message).column(name));
        }
    }
    out
}

/// Value with its SI unit, four significant digits.
fn shown(v: f64, unit: &str) -> String {
    format!("{} {unit}", crate::params::significant(v))
}

fn si_unit(def: &ColumnDef) -> &'static str {
    units_of(def.quantity).first().map(|u| u.0).unwrap_or("")
}

/// The spread of a column against the rig's plausible one, with the unit that would fit.
fn spread(def: &ColumnDef, y: &[f64], given: Option<&str>) -> Option<Warning> {
    let (least, typical, most) = def.span?;
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let span = hi - lo;
    let unit = si_unit(def);
    if span.is_nan() || span <= 0.0 {
        let message = format!(
            "{} never changes ({}): the record cannot show what depends on it",
            def.name,
            shown(lo, unit)
        );
        return Some(Warning::new(WarningKind::Constant, message).column(def.name));
    }
    if (least..=most).contains(&span) {
        return None;
    }
    let factor = given
        .and_then(|u| unit_factor(def.quantity, u))
        .unwrap_or(1.0);
    let raw = span / factor;
    // The unit that brings the spread closest to the typical one, if any brings it in range.
    let fix = units_of(def.quantity)
        .iter()
        .filter(|(_, f)| (least..=most).contains(&(raw * f)))
        .min_by(|a, b| {
            let d = |f: f64| (raw * f / typical).ln().abs();
            d(a.1).total_cmp(&d(b.1))
        });
    let said = given.unwrap_or(unit);
    let hint = match fix {
        Some((u, _)) if *u != said => format!(
            "; if the file is in {u}, pass --unit {}={u} (it would span {})",
            def.name,
            shown(raw * unit_factor(def.quantity, u).unwrap_or(1.0), unit)
        ),
        _ => String::new(),
    };
    let message = format!(
        "{} spans {} read as {said}, not what a record of this rig shows ({} to {}){hint}",
        def.name,
        shown(span, unit),
        shown(least, unit),
        shown(most, unit)
    );
    Some(
        Warning::new(WarningKind::Unit, message)
            .column(def.name)
            .value(span),
    )
}

/// Irregular intervals and gaps of the time axis.
fn sampling(time: &[f64]) -> Vec<Warning> {
    let dt: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.len() < 3 {
        return Vec::new();
    }
    let mut sorted = dt.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let mut out = Vec::new();
    let irregular = dt
        .iter()
        .filter(|d| (*d - median).abs() > JITTER * median && **d < GAP * median)
        .count();
    if irregular > 0 {
        let (min, max) = (sorted[0], sorted[sorted.len() - 1].min(GAP * median));
        let message = format!(
            "sampling is irregular: {irregular} of {} intervals differ from the median {} by more than {:.0} % (from {} to {}){}; the model steps each interval as it is",
            dt.len(),
            shown(1e3 * median, "ms"),
            100.0 * JITTER,
            shown(1e3 * min, "ms"),
            shown(1e3 * max, "ms"),
            rounding(&sorted, median)
        );
        out.push(Warning::new(WarningKind::Sampling, message).column("time"));
    }
    let gaps: Vec<(usize, f64)> = dt
        .iter()
        .enumerate()
        .filter(|(_, d)| **d >= GAP * median)
        .map(|(k, d)| (k, *d))
        .collect();
    if let Some(&(k, largest)) = gaps.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
        let message = format!(
            "{} gap(s) in the time axis (intervals of at least {:.0} times the median {}); the largest, {} at t = {} s, is stepped over as one interval",
            gaps.len(),
            GAP,
            shown(1e3 * median, "ms"),
            shown(1e3 * largest, "ms"),
            crate::params::significant(time[k])
        );
        out.push(
            Warning::new(WarningKind::Gap, message)
                .column("time")
                .value(largest),
        );
    }
    out
}

/// "the time column looks rounded to 0.1 ms" when the intervals sit on a coarse grid.
fn rounding(sorted: &[f64], median: f64) -> String {
    let (min, max) = (sorted[0], sorted[sorted.len() - 1]);
    for resolution in [1e-6, 1e-5, 1e-4, 1e-3] {
        let on_grid =
            |d: f64| ((d / resolution).round() * resolution - d).abs() < 1e-3 * resolution;
        if resolution < median && resolution >= (max - min) / 2.0 && on_grid(min) && on_grid(max) {
            return format!(
                ", as if the time column were rounded to {}",
                shown(1e3 * resolution, "ms")
            );
        }
    }
    String::new()
}

/// The step of a quantised column (an encoder): the smallest non-zero change,
/// when nearly every change is a whole number of it and a typical change is
/// a few of them (a column printed with few decimals is not an encoder).
pub fn quantum(y: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = y
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .collect();
    if steps.len() < 20 {
        return None;
    }
    let q = steps.iter().copied().fold(f64::INFINITY, f64::min);
    let mid = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    if *median > 4.0 * q {
        return None;
    }
    let whole = steps
        .iter()
        .filter(|d| {
            let k = (*d / q).round();
            k >= 1.0 && (*d - k * q).abs() < 0.02 * q
        })
        .count();
    (whole as f64 >= 0.98 * steps.len() as f64).then_some(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement::model::Quantity;

    #[test]
    fn a_stroke_in_metres_read_as_millimetres_is_named_with_its_fix() {
        let def =
            ColumnDef::required("pedal_displacement", Quantity::Length).spanning(1e-3, 0.1, 1.0);
        // 0 → 0.12 m written in metres, read with --unit pedal_displacement=mm.
        let y: Vec<f64> = (0..100).map(|k| 1.2e-3 * k as f64 * 1e-3).collect();
        let w = spread(&def, &y, Some("mm")).unwrap();
        assert_eq!(w.kind, WarningKind::Unit);
        assert!(
            w.message.contains("--unit pedal_displacement=m "),
            "{}",
            w.message
        );
        let fine: Vec<f64> = (0..100).map(|k| 1.2e-3 * k as f64).collect();
        assert!(spread(&def, &fine, None).is_none());
    }

    #[test]
    fn irregular_sampling_and_gaps_are_reported() {
        let mut t: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-3).collect();
        for v in t.iter_mut().skip(500) {
            *v += 0.05;
        }
        let w = sampling(&t);
        assert!(w.iter().any(|w| w.kind == WarningKind::Gap), "{w:?}");
        // Dyke's time column: 1/3 ms intervals rounded to 0.1 ms.
        let t: Vec<f64> = (0..3000)
            .map(|k| ((k as f64 / 3000.0) * 1e4).round() / 1e4)
            .collect();
        let w = sampling(&t);
        assert!(
            w.iter()
                .any(|w| w.kind == WarningKind::Sampling
                    && w.message.contains("rounded to 0.1000 ms")),
            "{w:?}"
        );
    }

    #[test]
    fn an_encoder_shows_its_step() {
        let q = 9.4e-5;
        let y: Vec<f64> = (0..500)
            .map(|k| ((0.05 * k as f64 * 1e-3) / q).round() * q)
            .collect();
        let found = quantum(&y).unwrap();
        assert!((found - q).abs() < 1e-9, "{found}");
        let smooth: Vec<f64> = (0..500).map(|k| (k as f64 * 0.01).sin()).collect();
        assert!(quantum(&smooth).is_none());
    }
}
