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
use super::model::{Channels, Drive, Event, ModelUnderTest, Quantity};
use super::noise::{self, Clipping, NoiseEstimate};
use super::regimes::local_slope;
use super::warnings::{Warning, WarningKind};

/// A start time this far from 0 is worth a note when shifted, s.
const NOTEWORTHY_START: f64 = 1.0;

/// What screening found and did.
#[derive(Clone, Debug, Default, Serialize, schemars::JsonSchema)]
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
    /// Open loop: what replaying the model's own run, logged as the record, misses in force by, N RMS.
    pub replay_cost: Option<f64>,
}

/// One spike: when, and how far it stands out, in the channel's unit.
#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct Outlier {
    pub time: f64,
    pub size: f64,
}

#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct Clipped {
    pub channel: String,
    pub level: f64,
    pub count: usize,
    pub first: f64,
}

/// Events of one kind (e.g. `release onset`) and the samples they set apart.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct EventSummary {
    pub kind: &'static str,
    pub count: usize,
    pub samples: usize,
    /// Only the command's samples were set apart.
    pub command_only: bool,
}

/// Whether the motion can show what the model says.
#[derive(Clone, Debug, Default, Serialize, schemars::JsonSchema)]
pub struct Excitation {
    pub excited: bool,
    /// Spread of the imposed motion, SI.
    pub span: f64,
    /// The least spread a record of this rig shows to tell anything, SI.
    pub least: f64,
    pub message: String,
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
                crate::params::significant(c.level),
                c.first
            ));
        }
        for e in &self.events {
            let which = if e.command_only {
                "of the command "
            } else {
                ""
            };
            out.push(format!(
                "event timing: {} × {}, {} sample(s) {which}set apart within their timing uncertainty",
                e.count, e.kind, e.samples
            ));
        }
        out
    }
}

/// What the user says of the controller's timing; what is not said is
/// estimated from the record.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timing {
    /// Where its updates fall on the record's clock, s past each period.
    pub control_phase: Option<f64>,
    /// Whether it read the current the record logged.
    pub feedback_from_record: Option<bool>,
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
    given: Timing,
) -> Result<Prepared> {
    let mut notes = time_base(data, model, time_unit)?;
    let mut screening = screen(data, model);
    // The residuals are weighted by the noise the screening measured, once.
    let mut weights = Weights::estimate(data, model);
    notes.extend(timing(model, data, drive, &weights, given)?);
    if drive == Drive::OpenLoop && excitation(data, model).excited {
        weights.force_replay = replay_cost(model, data, &weights, given)?;
        notes.push(Warning::new(
            WarningKind::TimeBase,
            format!(
                "open-loop replay: replaying the model's own run, logged as this record (its command's noise {}, its sampling), misses it by {:.3} N RMS of force, the least change a fit can claim",
                crate::params::significant(weights.current_sigma),
                weights.force_replay
            ),
        ));
        screening.replay_cost = Some(weights.force_replay);
    }
    screening.notes = notes.clone();
    Ok(Prepared {
        screening,
        weights,
        notes,
    })
}

/// What an open-loop replay of this record costs in force by itself, N RMS:
/// the least change a fit can claim. Measured on the model's twin: where
/// the rig predicts its command closed loop, the model's own closed-loop run
/// on the record's motion and clock is the truth, its command plus a fresh
/// draw of the measured noise is what a logger would have kept, and the
/// replay of that against the truth is the replay's own error (the noise,
/// the hold between samples, the denoising: a 250 Hz record of a clean
/// model misfits by 2 N of replay alone). A rig without a closed loop gets
/// the noise's part alone: the replay of another draw against this one.
fn replay_cost(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    weights: &Weights,
    given: Timing,
) -> Result<f64> {
    let command = model.channels().command;
    let Some(measured) = data.channel(command) else {
        return Ok(0.0);
    };
    let sigma = weights.current_sigma;
    let (command_truth, truth) = match closed_loop_twin(model, data, weights, given)? {
        Some(run) => run,
        None => (
            measured.to_vec(),
            model.simulate(data, Drive::OpenLoop)?.force,
        ),
    };
    let mut logged = data.clone();
    logged
        .channels
        .insert(command.to_string(), with_noise(&command_truth, sigma));
    let replayed = model.simulate(&logged, Drive::OpenLoop)?;
    let diffs: Vec<f64> = (truth.iter().zip(&replayed.force))
        .map(|(x, y)| x - y)
        .collect();
    Ok(super::regimes::ErrorStats::of_used(&diffs, data).rmse)
}

/// The model's own closed-loop run on the record, its timing read from the
/// record as a closed-loop comparison reads it (a controller that read the
/// logged sensor responds to its noise, and that response is in the
/// current a replay must follow): its command and force.
fn closed_loop_twin(
    model: &dyn ModelUnderTest,
    data: &Measurement,
    weights: &Weights,
    given: Timing,
) -> Result<Option<(Vec<f64>, Vec<f64>)>> {
    if !model.drives().contains(&Drive::ClosedLoop) {
        return Ok(None);
    }
    let mut twin = model.clone_box();
    timing(twin.as_mut(), data, Drive::ClosedLoop, weights, given)?;
    let run = twin.simulate(data, Drive::ClosedLoop)?;
    Ok(run.current.map(|current| (current, run.force)))
}

/// `u` with white Gaussian noise of standard deviation `sigma`, seeded.
fn with_noise(u: &[f64], sigma: f64) -> Vec<f64> {
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    (u.iter())
        .map(|v| {
            let z: f64 = StandardNormal.sample(&mut rng);
            v + sigma * z
        })
        .collect()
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
                        crate::params::significant(t0)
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
pub(crate) fn fastest(data: &Measurement, channels: &Channels) -> Option<f64> {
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
            crate::params::significant(s)
        ),
        None => "; check the time column and its unit (--unit time=UNIT)".to_string(),
    };
    Err(MeasurementError::option(
        format!("time read as {read_as}"),
        format!(
            "the {} would move at most {} m/s, {} than any record of the {} rig ({}–{} m/s){hint}",
            channels.displacement,
            crate::params::significant(speed),
            if speed < least { "slower" } else { "faster" },
            model.rig(),
            crate::params::significant(least),
            crate::params::significant(most)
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
    data.command_apart = vec![false; data.len()];
    for e in &events {
        for k in e.from..e.to.min(data.len()) {
            if e.command_only {
                data.command_apart[k] = true;
            } else if data.apart[k] == Apart::Used {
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
                command_only: e.command_only,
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
            crate::params::significant(1e3 * span),
            crate::params::significant(1e3 * least),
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
    given_timing: Timing,
) -> Result<Option<Warning>> {
    let given = given_timing.control_phase;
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
            crate::params::significant(1e3 * found.phase),
            crate::params::significant(1e3 * found.period),
            100.0 * (1.0 - found.cost / found.cost_at_zero.max(1e-300)),
            crate::params::significant(found.phase)
        ));
    }
    match given_timing.feedback_from_record {
        Some(on) => model.set_feedback_from_record(on),
        None => notes.extend(feedback_from_record(model, data, weights)?),
    }
    Ok((!notes.is_empty()).then(|| {
        Warning::new(WarningKind::TimeBase, notes.join("; "))
            .column("time")
            .value(model.control_phase())
    }))
}

/// Where the controller's updates fall on the record's clock, when the
/// record does not start on its grid. First without any model: the
/// measured command kinks where the controller changes the duty, so its
/// second differences, folded over the period, peak at the updates' sample
/// (a kink on one sample: the updates fall on it; shared by two: between
/// them). Then the model places it within that sample: the phase that fits
/// best (scanned, refined, a grid through the samples preferred within 0.1 %),
/// kept if it beats the grid at 0 by a χ² of 10.8 (p = 0.001 for one number).
/// A model that is still wrong (a coil lag off by 20 %) moves a phase found
/// by fit alone; the kinks do not move.
#[derive(Clone, Copy, Debug, Serialize, schemars::JsonSchema)]
pub struct ControlPhase {
    pub phase: f64,
    pub period: f64,
    /// Weighted cost at phase 0 and at the phase found.
    pub cost_at_zero: f64,
    pub cost: f64,
}

/// Where the measured command kinks within the controller's period, s past
/// the record's start, and the neighbouring sample's time when the kinks are
/// shared with it (the updates fall between the two); `None` when the
/// record's sampling does not divide the period or no phase stands out.
fn command_kinks(data: &Measurement, command: &[f64], period: f64) -> Option<(f64, Option<f64>)> {
    let n = command.len();
    let step = data.duration() / (n.max(2) - 1) as f64;
    let per = period / step;
    let m = per.round() as usize;
    if n < 10 * m.max(1) || m < 2 || (per - m as f64).abs() > 0.01 {
        return None;
    }
    // Kinks beyond what the noise makes (3·√6 σ for a second difference), counted per phase.
    let sigma = super::noise::white(command, &|k| data.used(k)).sigma;
    let threshold = 3.0 * 6f64.sqrt() * sigma;
    let mut count = vec![0usize; m];
    for k in 1..n - 1 {
        let kink = (command[k + 1] - 2.0 * command[k] + command[k - 1]).abs();
        if kink > threshold && (k - 1..=k + 1).all(|j| data.used(j)) {
            count[((data.time[k] / step).round() as usize) % m] += 1;
        }
    }
    let best = (0..m).max_by_key(|&b| count[b])?;
    // The typical phase: the median of the others.
    let mut others: Vec<usize> = (0..m).filter(|&b| b != best).map(|b| count[b]).collect();
    others.sort_unstable();
    let typical = others[others.len() / 2];
    if count[best] < 5 || count[best] < 3 * (typical + 1) {
        return None;
    }
    // Shared with a neighbour (half as many kinks or more): between the two.
    let (after, before) = (count[(best + 1) % m], count[(best + m - 1) % m]);
    let side = if after >= before { 1.0 } else { -1.0 };
    let shared = 2 * after.max(before) >= count[best];
    let at = best as f64 * step;
    Some(if shared {
        (at, Some(at + side * step))
    } else {
        (at, None)
    })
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
        m.set_control_phase(phase.rem_euclid(period));
        let p = m.simulate(data, Drive::ClosedLoop)?;
        let r = super::fit::weighted_residual(data, &p, 0.0, weights, &model.channels());
        Ok(super::fit::weighted_cost(&r))
    };
    let step = data.duration() / (data.len().max(2) - 1) as f64;
    let kinks = data
        .channel(model.channels().command)
        .and_then(|u| command_kinks(data, u, period));
    let at_zero = cost(0.0)?;
    let (phase, found) = match kinks {
        // On a sample: the updates fall there.
        Some((at, None)) => (at, if at == 0.0 { at_zero } else { cost(at)? }),
        // Between two samples: the model places it there; no kinks to go by:
        // anywhere in the period.
        Some((at, Some(other))) => refine(&cost, at.min(other), at.max(other), step)?,
        None => scan(&cost, period, step)?,
    };
    if phase.rem_euclid(period) < 1e-9 * period || found >= at_zero {
        return Ok(None);
    }
    // χ² of the gain, the residual's correlation time taken into account.
    let mut m = model.clone_box();
    m.set_control_phase(phase.rem_euclid(period));
    let p = m.simulate(data, Drive::ClosedLoop)?;
    let r = super::fit::weighted_residual(data, &p, 0.0, weights, &model.channels());
    let s2 = (2.0 * found / data.used_count().max(1) as f64).max(1e-300);
    let tau = super::fit::correlation_time(&r[..data.len().min(r.len())]);
    let better = 2.0 * (at_zero - found) / (s2 * tau) > 10.83;
    Ok(better.then_some(ControlPhase {
        phase: phase.rem_euclid(period),
        period,
        cost_at_zero: at_zero,
        cost: found,
    }))
}

/// The whole period scanned (20 points), then refined around the best.
fn scan(cost: &(dyn Fn(f64) -> Result<f64> + Sync), period: f64, step: f64) -> Result<(f64, f64)> {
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
    let h = period / STEPS as f64;
    let refined = refine(cost, grid[best] - h, grid[best] + h, step)?;
    Ok(if refined.1 < costs[best] {
        refined
    } else {
        (grid[best], costs[best])
    })
}

/// Golden section on [a, b]; a grid through the samples is taken when it
/// fits within 0.1 % as well.
fn refine(
    cost: &dyn Fn(f64) -> Result<f64>,
    mut a: f64,
    mut b: f64,
    step: f64,
) -> Result<(f64, f64)> {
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
    let (phase, found) = if fc < fd { (c, fc) } else { (d, fd) };
    let aligned = (phase / step).round() * step;
    let at = cost(aligned)?;
    Ok(if at <= found * 1.001 {
        (aligned, at.min(found))
    } else {
        (phase, found)
    })
}

/// Whether the record logged the sensors the rig's controller read. The
/// model's controller reads the record's current (and force, in a mode that
/// reads it) twice: as logged, and with their noise flattened; the two currents it then makes differ by what a
/// controller makes of that noise alone. If the rig's controller read the
/// same sensor, the measured current shows the same response: its departure
/// from the flattened run is regressed on that difference, and a slope near 1
/// (above ½, three standard errors clear) says it did. Errors of the model
/// (an effect still missing) are alike in both runs and do not correlate
/// with one draw of noise, so the answer does not depend on the model being
/// right. Set on the model when it did; the note says so.
pub fn feedback_from_record(
    model: &mut dyn ModelUnderTest,
    data: &Measurement,
    _weights: &Weights,
) -> Result<Option<String>> {
    let command = model.channels().command;
    let Some(measured) = data.channel(command) else {
        return Ok(None);
    };
    let mut replayed = model.clone_box();
    replayed.set_feedback_from_record(true);
    let mut quiet = data.clone();
    let step = data.duration() / (data.len().max(2) - 1) as f64;
    let sigma = super::noise::white(measured, &|k| data.used(k)).sigma;
    let over = model.control_period().unwrap_or(20.0 * step);
    quiet.channels.insert(
        command.to_string(),
        super::noise::flattened(measured, step, sigma, over),
    );
    // A controller that reads the force sensor read its noise too.
    let force = model.channels().force;
    if let Some(f) = data.channel(force) {
        let sigma = super::noise::white(f, &|k| data.used(k)).sigma;
        quiet.channels.insert(
            force.to_string(),
            super::noise::flattened(f, step, sigma, over),
        );
    }
    let (own, with) = (
        replayed.simulate(&quiet, Drive::ClosedLoop)?.current,
        replayed.simulate(data, Drive::ClosedLoop)?.current,
    );
    let (Some(own), Some(with)) = (own, with) else {
        return Ok(None);
    };
    let used = |k: usize| data.used(k);
    let pairs: Vec<(f64, f64)> = (0..own.len())
        .filter(|&k| used(k))
        .map(|k| (measured[k] - own[k], with[k] - own[k]))
        .collect();
    let den: f64 = pairs.iter().map(|(_, r)| r * r).sum();
    if den.is_nan() || den <= 0.0 {
        return Ok(None);
    }
    let slope = pairs.iter().map(|(d, r)| d * r).sum::<f64>() / den;
    // The standard error of the slope, from what is left about it (correlated).
    let rest: Vec<f64> = pairs.iter().map(|(d, r)| d - slope * r).collect();
    let spread = (rest.iter().map(|d| d * d).sum::<f64>() / rest.len().max(1) as f64).sqrt();
    let tau = super::fit::correlation_time(&rest);
    let se = spread * tau.sqrt() / den.sqrt();
    if slope.is_nan() || slope <= 0.5 || slope <= 3.0 * se {
        return Ok(None);
    }
    model.set_feedback_from_record(true);
    Ok(Some(format!(
        "the rig's controller read the current the record logged: the measured current responds to that sensor's noise as the controller would ({:.2} ± {:.2} of the response), so the model's controller reads it too at its updates",
        slope, se
    )))
}
