//! What the record itself says before any model is fitted: its time base,
//! whether it excites the model at all, its sensor noise (with uncertainty),
//! the samples that cannot be scored as they stand (spikes, readings stuck
//! at a limit, the instants of events whose timing the record resolves only
//! to a sample or an encoder count), and the places where the true force is
//! known (a pedal at rest on its stop).
//!
//! The samples set apart are marked in [`Measurement::apart`]; every
//! residual, cost, error statistic and noise estimate downstream leaves them
//! out, and [`Screening`] reports them with their count and times.

use serde::Serialize;

use super::data::{Apart, Measurement, unit_factor, units_of};
use super::error::{MeasurementError, Result};
use super::fit::Weights;
use super::model::{Channels, Drive, ModelUnderTest, Quantity};
use super::noise::{self, Clipping, NoiseEstimate};
use super::regimes::local_slope;
use super::warnings::{Warning, WarningKind};

/// A start time this far from 0 is worth a note when shifted, s.
const NOTEWORTHY_START: f64 = 1.0;

/// What screening found and did.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Screening {
    /// White noise of the force channel (outliers and clipped readings left out).
    pub force_noise: NoiseEstimate,
    /// The same for the command (coil current), when the record has it.
    pub command_noise: NoiseEstimate,
    /// Force readings far from their neighbours: set apart.
    pub outliers: Vec<Outlier>,
    /// Readings stuck at a limit, per channel: set apart.
    pub clipped: Vec<Clipped>,
    /// Events whose instants the record resolves only roughly: set apart.
    pub events: Vec<EventSummary>,
    /// Samples at rest where the rig's true outputs are known.
    pub rest_samples: usize,
    /// Whether the record moves the rig enough to show its physics.
    pub excitation: Excitation,
    /// Shifted time, notes.
    pub notes: Vec<Warning>,
}

/// One spike: when, and how far it stands out, in the channel's unit.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Outlier {
    pub time: f64,
    pub size: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Clipped {
    pub channel: String,
    pub level: f64,
    pub count: usize,
    pub first: f64,
}

/// Events of one kind (e.g. `release onset`) and the samples they set apart.
#[derive(Clone, Debug, Serialize)]
pub struct EventSummary {
    pub kind: &'static str,
    pub count: usize,
    pub samples: usize,
}

/// Whether the motion can show what the model says.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Excitation {
    pub excited: bool,
    /// Spread of the imposed motion, SI.
    pub span: f64,
    /// The least spread a record of this rig shows to tell anything, SI.
    pub least: f64,
    pub message: String,
}

/// An event of the rig: samples `from..to` are within its timing uncertainty.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Event {
    pub kind: &'static str,
    pub from: usize,
    pub to: usize,
}

impl Screening {
    /// Samples set apart, all reasons.
    pub fn set_apart(&self, data: &Measurement) -> usize {
        data.apart.iter().filter(|a| **a != Apart::Used).count()
    }

    /// One line per reason, for the text, the report and the verdict.
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.outliers.is_empty() {
            let (lo, hi) = self
                .outliers
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), o| {
                    (a.min(o.size.abs()), b.max(o.size.abs()))
                });
            let times: Vec<String> = (self.outliers.iter().take(5))
                .map(|o| format!("{:.3}", o.time))
                .collect();
            out.push(format!(
                "outliers: {} force readings of {:.0}–{:.0} N away from their neighbours, set apart (at t = {}{} s)",
                self.outliers.len(),
                lo,
                hi,
                times.join(", "),
                if self.outliers.len() > 5 { ", …" } else { "" }
            ));
        }
        for c in &self.clipped {
            out.push(format!(
                "clipping: {} readings of {} stuck at {} from t = {:.3} s, set apart",
                c.count,
                c.channel,
                super::fit::significant(c.level),
                c.first
            ));
        }
        for e in &self.events {
            out.push(format!(
                "event timing: {} {}s, {} sample(s) set apart within their timing uncertainty",
                e.count, e.kind, e.samples
            ));
        }
        out
    }
}

/// A record made ready for a model: what screening found, the noise that
/// weights its residuals, and notes on what was read other than written.
pub struct Prepared {
    pub screening: Screening,
    pub weights: Weights,
    pub notes: Vec<Warning>,
}

/// Readies `data` for `model` driven by `drive`, in the order each step
/// needs the one before: the time base (an epoch shifted, an impossible time
/// unit refused; `time_unit` as the file was declared), the screening (samples
/// set apart, the noise), the controller's phase on the record's clock
/// (`control_phase` if given, else estimated) and whether it read the
/// sensor the record logged. Every command runs this before it fits.
pub fn prepare(
    model: &mut dyn ModelUnderTest,
    data: &mut Measurement,
    drive: Drive,
    time_unit: Option<&str>,
    control_phase: Option<f64>,
) -> Result<Prepared> {
    let mut notes = time_base(data, model, time_unit)?;
    let mut screening = screen(data, model);
    // The residuals are weighted by the noise the screening measured, once.
    let weights = Weights::estimate(data, model);
    notes.extend(timing(model, data, drive, &weights, control_phase)?);
    screening.notes = notes.clone();
    Ok(Prepared {
        screening,
        weights,
        notes,
    })
}

/// The record's time axis made usable: a start away from 0 (an epoch
/// clock, a cut record) shifted to 0, with a note when it is noteworthy; a
/// time unit that implies a motion no record of the rig has is refused,
/// with the unit that would fit.
pub fn time_base(
    data: &mut Measurement,
    model: &dyn ModelUnderTest,
    given: Option<&str>,
) -> Result<Vec<Warning>> {
    let mut notes = Vec::new();
    let Some(&t0) = data.time.first() else {
        return Ok(notes);
    };
    if t0 != 0.0 {
        for t in &mut data.time {
            *t -= t0;
        }
        if t0.abs() >= NOTEWORTHY_START {
            notes.push(
                Warning::new(
                    WarningKind::TimeBase,
                    format!(
                        "time starts at {} s (an epoch or a running clock): the record is read from 0 on; the control updates' phase is estimated from it",
                        super::fit::significant(t0)
                    ),
                )
                .column("time")
                .value(t0),
            );
        }
    }
    check_speed(data, model, given)?;
    Ok(notes)
}

/// The fastest motion the record shows, m/s: the 99th percentile of the
/// local slope over ±5 samples (encoder steps and noise averaged out).
fn fastest(data: &Measurement, channels: &Channels) -> Option<f64> {
    let x = data.channel(channels.displacement)?;
    let n = x.len();
    if n < 20 {
        return None;
    }
    let dt = data.duration() / (n - 1) as f64;
    let mut v: Vec<f64> = local_slope(&data.time, x, 5.0 * dt)
        .into_iter()
        .map(f64::abs)
        .collect();
    let k = (0.99 * (n - 1) as f64) as usize;
    let (_, p99, _) = v.select_nth_unstable_by(k, f64::total_cmp);
    Some(*p99)
}

/// Refuses a time unit under which the rig would move implausibly fast or slow.
fn check_speed(data: &Measurement, model: &dyn ModelUnderTest, given: Option<&str>) -> Result<()> {
    let channels = model.channels();
    let (least, most) = model.plausible_speed();
    let Some(speed) = fastest(data, &channels) else {
        return Ok(());
    };
    // A record that hardly moves says nothing about its clock (and is judged not excited).
    let moves = data
        .channel(channels.displacement)
        .map(|x| span(x) >= model.least_motion())
        .unwrap_or(false);
    if !moves || (least..=most).contains(&speed) {
        return Ok(());
    }
    let read_as = given.unwrap_or("s");
    let factor = unit_factor(Quantity::Time, read_as).unwrap_or(1.0);
    // The unit the file would have to be in for the speed to be plausible.
    let fix = units_of(Quantity::Time)
        .iter()
        .filter(|(u, _)| *u != read_as)
        .map(|(u, f)| (*u, speed * factor / f))
        .filter(|(_, s)| (least..=most).contains(s))
        .min_by(|a, b| {
            let typical = (least * most).sqrt();
            (a.1 / typical)
                .ln()
                .abs()
                .total_cmp(&(b.1 / typical).ln().abs())
        });
    let hint = match fix {
        Some((u, s)) => format!(
            "; if the time column is in {u}, pass --unit time={u} (the fastest motion would then be {} m/s)",
            super::fit::significant(s)
        ),
        None => "; check the time column and its unit (--unit time=UNIT)".to_string(),
    };
    Err(MeasurementError::option(
        format!("time read as {read_as}"),
        format!(
            "the {} would move at most {} m/s, {} than any record of the {} rig ({}–{} m/s){hint}",
            channels.displacement,
            super::fit::significant(speed),
            if speed < least { "slower" } else { "faster" },
            model.rig(),
            super::fit::significant(least),
            super::fit::significant(most)
        ),
    ))
}

fn span(y: &[f64]) -> f64 {
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    hi - lo
}

/// Screens the record for `model`'s rig and marks what is set apart.
pub fn screen(data: &mut Measurement, model: &dyn ModelUnderTest) -> Screening {
    let channels = model.channels();
    data.apart = vec![Apart::Used; data.len()];
    let mut out = Screening {
        excitation: excitation(data, model),
        ..Default::default()
    };
    if let Some(force) = data.channel(channels.force).map(<[f64]>::to_vec) {
        let first = noise::white(&force, &|_| true);
        for k in noise::spikes(&force, first.sigma) {
            data.apart[k] = Apart::Outlier;
            let neighbours =
                0.5 * (force[k.saturating_sub(1)] + force[(k + 1).min(force.len() - 1)]);
            out.outliers.push(Outlier {
                time: data.time[k],
                size: force[k] - neighbours,
            });
        }
        mark_clipped(data, channels.force, &force, first.sigma, &mut out);
    }
    if let Some(command) = data.channel(channels.command).map(<[f64]>::to_vec) {
        let first = noise::white(&command, &|_| true);
        mark_clipped(data, channels.command, &command, first.sigma, &mut out);
    }
    let events = if out.excitation.excited {
        model.events(data)
    } else {
        Vec::new()
    };
    for e in &events {
        for k in e.from..e.to.min(data.len()) {
            if data.apart[k] == Apart::Used {
                data.apart[k] = Apart::Event;
            }
        }
    }
    out.events = summarise(&events);
    out.rest_samples = model.at_rest(data).iter().filter(|r| **r).count();
    let used = |k: usize| data.apart[k] == Apart::Used;
    if let Some(force) = data.channel(channels.force) {
        out.force_noise = noise::white(force, &used);
    }
    if let Some(command) = data.channel(channels.command) {
        out.command_noise = noise::white(command, &used);
    }
    out
}

fn mark_clipped(data: &mut Measurement, name: &str, y: &[f64], sigma: f64, out: &mut Screening) {
    for Clipping {
        level,
        samples,
        count,
    } in noise::clipping(y, sigma)
    {
        for &k in &samples {
            data.apart[k] = Apart::Clipped;
        }
        out.clipped.push(Clipped {
            channel: name.to_string(),
            level,
            count,
            first: data.time[samples[0]],
        });
    }
}

fn summarise(events: &[Event]) -> Vec<EventSummary> {
    let mut out: Vec<EventSummary> = Vec::new();
    for e in events {
        let samples = e.to.saturating_sub(e.from);
        match out.iter_mut().find(|s| s.kind == e.kind) {
            Some(s) => {
                s.count += 1;
                s.samples += samples;
            }
            None => out.push(EventSummary {
                kind: e.kind,
                count: 1,
                samples,
            }),
        }
    }
    out
}

/// Whether the imposed motion spans enough to show the rig's physics.
pub fn excitation(data: &Measurement, model: &dyn ModelUnderTest) -> Excitation {
    let channels = model.channels();
    let least = model.least_motion();
    let span = data.channel(channels.displacement).map(span).unwrap_or(0.0);
    let excited = span >= least;
    let message = if excited {
        String::new()
    } else {
        format!(
            "the record does not excite the model: the {} spans {} mm, less than the {} mm a {} record needs to show its physics; nothing can be learned from it",
            channels.displacement,
            super::fit::significant(1e3 * span),
            super::fit::significant(1e3 * least),
            model.rig()
        )
    };
    Excitation {
        excited,
        span,
        least,
        message,
    }
}

/// The controller on the record's clock: its phase as `--control-phase`
/// gives it, else estimated (closed loop), and whether it read the current
/// the record logged; a note for what was found.
fn timing(
    model: &mut dyn ModelUnderTest,
    data: &Measurement,
    drive: Drive,
    weights: &Weights,
    given: Option<f64>,
) -> Result<Option<Warning>> {
    let Some(period) = model.control_period() else {
        return match given {
            Some(_) => Err(MeasurementError::option(
                "--control-phase",
                format!("the {} rig has no controller grid", model.rig()),
            )),
            None => Ok(None),
        };
    };
    if let Some(phase) = given {
        if !(phase.is_finite() && (0.0..period).contains(&phase)) {
            return Err(MeasurementError::option(
                format!("--control-phase {phase}"),
                format!("must be in [0, {period}) s, the controller's period"),
            ));
        }
        model.set_control_phase(phase);
    }
    if drive != Drive::ClosedLoop || !excitation(data, model).excited {
        return Ok(None);
    }
    let mut notes = Vec::new();
    if given.is_none()
        && let Some(found) = control_phase(model, data, weights)?
    {
        model.set_control_phase(found.phase);
        notes.push(format!(
            "the controller's updates fall {} ms past each {} ms of the record's clock (estimated from the record: {:.1} % less cost than on the grid at 0; --control-phase {} sets it)",
            super::fit::significant(1e3 * found.phase),
            super::fit::significant(1e3 * found.period),
            100.0 * (1.0 - found.cost / found.cost_at_zero.max(1e-300)),
            super::fit::significant(found.phase)
        ));
    }
    if let Some(note) = feedback_from_record(model, data, weights)? {
        notes.push(note);
    }
    Ok((!notes.is_empty()).then(|| {
        Warning::new(WarningKind::TimeBase, notes.join("; "))
            .column("time")
            .value(model.control_phase())
    }))
}

/// Where the controller's updates fall on the record's clock, when the
/// record does not start on its grid: the phase (in `[0, period)`, s) that
/// fits the record best, scanned over the period and refined, kept if it
/// beats the grid at 0 by a χ² of 10.8 (p = 0.001 for one number).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ControlPhase {
    pub phase: f64,
    pub period: f64,
    /// Weighted cost at phase 0 and at the phase found.
    pub cost_at_zero: f64,
    pub cost: f64,
}

/// Estimates the control phase of `model` on `data` (closed loop only).
pub fn control_phase(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    weights: &Weights,
) -> Result<Option<ControlPhase>> {
    let Some(period) = model.control_period() else {
        return Ok(None);
    };
    let cost = |phase: f64| -> Result<f64> {
        let mut m = model.clone_box();
        m.set_control_phase(phase);
        let p = m.simulate(data, Drive::ClosedLoop)?;
        let r = super::fit::weighted_residual(data, &p, 0.0, weights, &model.channels());
        Ok(super::fit::weighted_cost(&r))
    };
    const STEPS: usize = 20;
    let grid: Vec<f64> = (0..STEPS)
        .map(|j| j as f64 * period / STEPS as f64)
        .collect();
    let costs = super::parallel::map(&grid, "estimating the control phase", |&p| cost(p))
        .into_iter()
        .collect::<Result<Vec<f64>>>()?;
    let best = (0..STEPS)
        .min_by(|&a, &b| costs[a].total_cmp(&costs[b]))
        .unwrap_or(0);
    // Golden section inside the two neighbouring grid cells.
    let h = period / STEPS as f64;
    let (mut a, mut b) = (grid[best] - h, grid[best] + h);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (cost(c)?, cost(d)?);
    for _ in 0..8 {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - g * (b - a);
            fc = cost(c)?;
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + g * (b - a);
            fd = cost(d)?;
        }
    }
    let (mut phase, mut found) = [(c, fc), (d, fd), (grid[best], costs[best])]
        .into_iter()
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap_or((0.0, costs[0]));
    // A grid through the samples (a logger clocked by the controller) is
    // taken when it fits within 0.1 % as well.
    let step = data.duration() / (data.len().max(2) - 1) as f64;
    let aligned = (phase / step).round() * step;
    if aligned != phase {
        let at = cost(aligned)?;
        if at <= found * 1.001 {
            (phase, found) = (aligned, at.min(found));
        }
    }
    // χ² of the gain, the residual's correlation time taken into account.
    let mut m = model.clone_box();
    m.set_control_phase(phase);
    let p = m.simulate(data, Drive::ClosedLoop)?;
    let r = super::fit::weighted_residual(data, &p, 0.0, weights, &model.channels());
    let s2 = (2.0 * found / data.used_count().max(1) as f64).max(1e-300);
    let tau = super::fit::correlation_time(&r[..data.len().min(r.len())]);
    let better = 2.0 * (costs[0] - found) / (s2 * tau) > 10.83;
    Ok(better.then_some(ControlPhase {
        phase: phase.rem_euclid(period),
        period,
        cost_at_zero: costs[0],
        cost: found,
    }))
}

/// Whether the record logged the sensor the rig's controller read: the
/// model's controller reading the record's current at its updates fits it
/// better than reading its own, by the same χ² as a phase. Set on the
/// model when it does; the note says so.
pub fn feedback_from_record(
    model: &mut dyn ModelUnderTest,
    data: &Measurement,
    weights: &Weights,
) -> Result<Option<String>> {
    let cost_of = |m: &dyn ModelUnderTest| -> Result<(f64, f64)> {
        let p = m.simulate(data, Drive::ClosedLoop)?;
        let r = super::fit::weighted_residual(data, &p, 0.0, weights, &m.channels());
        let tau = super::fit::correlation_time(&r[..data.len().min(r.len())]);
        Ok((super::fit::weighted_cost(&r), tau))
    };
    let mut replayed = model.clone_box();
    replayed.set_feedback_from_record(true);
    let (own, _) = cost_of(model)?;
    let (with, tau) = cost_of(replayed.as_ref())?;
    let s2 = (2.0 * with / data.used_count().max(1) as f64).max(1e-300);
    let chi2 = 2.0 * (own - with) / (s2 * tau);
    if chi2.is_nan() || chi2 <= 10.83 {
        return Ok(None);
    }
    model.set_feedback_from_record(true);
    Ok(Some(format!(
        "the rig's controller read the current the record logged: the model's controller reads it too at its updates ({:.1} % less cost), so what that sensor's noise did through the loop is replayed",
        100.0 * (1.0 - with / own.max(1e-300))
    )))
}
