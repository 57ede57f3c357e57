//! What cannot be a record of the rig as the options read it, refused
//! before any model runs, with the likely fix in the message (the warnings
//! of [`super::sanity`] are for what is merely unusual):
//!
//! - a column whose values or spread no record of the rig can have (a pedal
//!   stroke of 120 m: millimetres read as metres), given by the rig's
//!   columns ([`ColumnDef::span`]'s most, [`ColumnDef::values`]);
//! - a motion that is both smaller and slower than any the rig shows by the
//!   same factor (a 0.12 mm stroke at 0.08 mm/s: metres declared as
//!   millimetres);
//! - a rig that gives out energy over a closed cycle of its motion (a
//!   displacement that falls while the pressing force rises: a sign flipped);
//! - a measured velocity that disagrees with the displacement over time (a
//!   unit of time, displacement or velocity, or a sign).
//!
//! A unit with a leading `-` (`--unit pedal_displacement=-mm`) reads a column
//! that counts the other way.

use std::collections::BTreeMap;

use super::data::{DataError, Measurement, Quantity, unit_factor, units_of};
use super::error::Result;
use super::model::{ColumnDef, ModelUnderTest};
use super::regimes::local_slope;
use super::screen::fastest;

/// The bulk of a column, for judging its range: the 1st to the 99th
/// percentile (a spike of the load cell does not make a record impossible).
const BULK: (f64, f64) = (0.01, 0.99);

/// A closed cycle counts when it carries at least this share of the work
/// through the whole record.
const CYCLE_SHARE: f64 = 0.5;

/// A rig of dampers and springs takes energy in over a closed cycle; giving
/// out more than this share of the energy moved through it is a sign error
/// (what its springs and its state may hand back is far less).
const GIVEN_OUT: f64 = 0.5;

/// A closed cycle returns to its start within this share of the stroke.
const RETURN: f64 = 0.01;

/// A measured velocity and the displacement's rate agree in shape at least
/// this well (correlation) before their ratio is judged.
const SAME_SHAPE: f64 = 0.8;

/// The ratio of a measured velocity to the displacement's rate may be this
/// far from 1 (a sensor's calibration); a unit is ≥ 2.54 times another.
const RATIO: f64 = 2.0;

/// Refuses the record if it cannot be one of `model`'s rig as `units` read it.
pub fn refuse(
    data: &Measurement,
    model: &dyn ModelUnderTest,
    units: &BTreeMap<String, String>,
) -> Result<()> {
    let read = Read { data, model, units };
    let columns = model.columns();
    for def in &columns {
        if let Some(y) = data.channel(def.name) {
            read.range(def, y)?;
        }
    }
    let channels = model.channels();
    if let Some(def) = columns.iter().find(|c| c.name == channels.displacement) {
        read.small_and_slow(def)?;
    }
    read.passive()?;
    read.velocity_agrees()?;
    Ok(())
}

/// A record with the units it is read in.
struct Read<'a> {
    data: &'a Measurement,
    model: &'a dyn ModelUnderTest,
    units: &'a BTreeMap<String, String>,
}

impl Read<'_> {
    fn refused(&self, column: &str, message: String) -> DataError {
        DataError {
            file: self.data.source.clone(),
            line: None,
            column: Some(column.to_string()),
            message,
        }
    }

    /// The unit a column was read in, as the user wrote it, and its factor to SI.
    fn unit(&self, name: &str, quantity: Quantity) -> (String, f64) {
        match self.units.get(name) {
            Some(u) => (
                u.trim().to_string(),
                unit_factor(quantity, u).unwrap_or(1.0),
            ),
            None => (si_unit(quantity).to_string(), 1.0),
        }
    }

    fn def(&self, name: &str) -> Option<ColumnDef> {
        self.model.columns().into_iter().find(|c| c.name == name)
    }

    /// Values or a spread no record of the rig can have.
    fn range(&self, def: &ColumnDef, y: &[f64]) -> Result<(), DataError> {
        let (lo, hi) = bulk(y);
        let span = hi - lo;
        let too_wide = def.span.is_some_and(|(_, _, most)| span > most);
        let outside = def.values.is_some_and(|(a, b)| lo < a || hi > b);
        if !(too_wide || outside) {
            return Ok(());
        }
        let (said, given) = self.unit(def.name, def.quantity);
        let si = si_unit(def.quantity);
        // Under which unit the file's numbers would be a record of the rig.
        let fix = signed_units(def.quantity)
            .filter(|(_, f)| {
                let (a, b) = ordered(lo / given * f, hi / given * f);
                fits(def, a, b)
            })
            .min_by(|x, y| {
                let raw = span / given.abs();
                closeness(def, raw, x.1).total_cmp(&closeness(def, raw, y.1))
            });
        let what = match (too_wide, def.values) {
            (true, _) => format!(
                "spans {} read as {said}, more than any record of the {} rig can ({} at most)",
                shown(span, si),
                self.model.rig(),
                shown(def.span.map_or(0.0, |s| s.2), si)
            ),
            (false, Some((a, b))) => format!(
                "reads from {} to {} read as {said}, where a reading of the {} rig lies within {} to {}",
                shown(lo, si),
                shown(hi, si),
                self.model.rig(),
                shown(a, si),
                shown(b, si)
            ),
            (false, None) => unreachable!("outside needs values"),
        };
        let hint = match fix {
            Some((u, f)) => {
                let (a, b) = ordered(lo / given * f, hi / given * f);
                format!(
                    "; if the file is in {}, pass --unit {}={u}{} (it would read from {} to {})",
                    describe(&u),
                    def.name,
                    self.velocity_follows(def.name, f / given),
                    shown(a, si),
                    shown(b, si)
                )
            }
            None => format!(
                "; check the column and its unit (--unit {}=UNIT; a leading - flips the sign)",
                def.name
            ),
        };
        Err(self.refused(def.name, format!("{what}{hint}")))
    }

    /// A motion smaller and slower than the rig's by one factor: a unit declared too small.
    fn small_and_slow(&self, def: &ColumnDef) -> Result<(), DataError> {
        let (Some((least, _, most)), Some(x)) = (def.span, self.data.channel(def.name)) else {
            return Ok(());
        };
        let (lo, hi) = bulk(x);
        let span = hi - lo;
        if !(span > 0.0 && span < least) {
            return Ok(());
        }
        let (slow, quick) = self.model.plausible_speed();
        let Some(speed) = fastest(self.data, &self.model.channels()) else {
            return Ok(());
        };
        if speed >= slow {
            return Ok(());
        }
        let (said, given) = self.unit(def.name, def.quantity);
        let fix = signed_units(def.quantity)
            .filter(|(_, f)| *f > 0.0)
            .map(|(u, f)| (keep_sign(&u, given), f / given.abs()))
            .filter(|(_, k)| {
                let (a, b) = ordered(lo * k, hi * k);
                (least..=most).contains(&(span * k))
                    && (slow..=quick).contains(&(speed * k))
                    && fits(def, a, b)
            })
            .min_by(|a, b| closeness(def, span, a.1).total_cmp(&closeness(def, span, b.1)));
        let Some((u, k)) = fix else {
            return Ok(());
        };
        let message = format!(
            "spans {} and moves at most {} read as {said}: smaller and slower than any record of the {} rig ({} and {} m/s at least) by the same factor; if the file is in {}, pass --unit {}={u}{} (it would span {} at up to {} m/s)",
            shown(span, "m"),
            shown(speed, "m/s"),
            self.model.rig(),
            shown(least, "m"),
            crate::params::significant(slow),
            describe(&u),
            def.name,
            self.velocity_follows(def.name, k),
            shown(span * k, "m"),
            crate::params::significant(speed * k)
        );
        Err(self.refused(def.name, message))
    }

    /// Over a closed cycle of its motion a rig of dampers and springs takes
    /// energy in; a record in which it gives out most of what moved through
    /// it reads the displacement or the force with the wrong sign.
    fn passive(&self) -> Result<(), DataError> {
        let channels = self.model.channels();
        let (Some(x), Some(f)) = (
            self.data.channel(channels.displacement),
            self.data.channel(channels.force),
        ) else {
            return Ok(());
        };
        let (lo, hi) = bulk(x);
        if hi - lo < self.model.least_motion() || x.len() < 3 {
            return Ok(());
        }
        let Some(cycle) = closed_cycle(x, f, RETURN * (hi - lo)) else {
            return Ok(());
        };
        let whole = work(x, f, 0, x.len() - 1);
        if cycle.gross < CYCLE_SHARE * whole.gross || cycle.net > -GIVEN_OUT * cycle.gross {
            return Ok(());
        }
        let t0 = self.data.time[0];
        let (xname, fname) = (channels.displacement, channels.force);
        let (xu, _) = self.unit(xname, Quantity::Length);
        let (fu, _) = self.unit(fname, Quantity::Force);
        let flip_x = format!(
            "--unit {xname}={}{}",
            flipped(&xu),
            self.velocity_follows(xname, -1.0)
        );
        let flip_f = format!("--unit {fname}={}", flipped(&fu));
        let (flo, fhi) = bulk(f);
        let fixes = if -flo > fhi {
            format!("the {fname} counts the other way ({flip_f}), or the {xname} does ({flip_x})")
        } else {
            format!("the {xname} counts the other way ({flip_x}), or the {fname} does ({flip_f})")
        };
        let message = format!(
            "over the closed cycle of the motion from t = {} s to {} s the record has the {} rig give out {} J of the {} J moved through it, where a rig of dampers and springs takes energy in: {fixes}",
            crate::params::significant(self.data.time[cycle.from] - t0),
            crate::params::significant(self.data.time[cycle.to] - t0),
            self.model.rig(),
            crate::params::significant(-cycle.net),
            crate::params::significant(cycle.gross),
        );
        Err(self.refused(xname, message))
    }

    /// How the measured velocity goes with the displacement's rate:
    /// (correlation, ratio), when the record has both and moves.
    fn rate_agreement(&self) -> Option<(f64, f64)> {
        let channels = self.model.channels();
        let x = self.data.channel(channels.displacement)?;
        let v = self.data.channel(channels.velocity?)?;
        let n = x.len();
        let (lo, hi) = bulk(x);
        // However little it moves (a unit may make it look still): the
        // correlation tells motion from noise.
        if n < 20 || hi - lo <= 0.0 {
            return None;
        }
        let dt = self.data.duration() / (n - 1) as f64;
        let rate = local_slope(&self.data.time, x, 5.0 * dt);
        let (mut sv, mut ss, mut vv) = (0.0, 0.0, 0.0);
        for (r, v) in rate.iter().zip(v) {
            sv += r * v;
            ss += r * r;
            vv += v * v;
        }
        (ss > 0.0 && vv > 0.0).then(|| (sv / (ss * vv).sqrt(), sv / ss))
    }

    /// ` --unit VELOCITY=UNIT` when the displacement `column` read `k` times
    /// as large (negative: the other way) needs the measured velocity read
    /// otherwise to agree with it; empty when it agrees already or nothing fits.
    fn velocity_follows(&self, column: &str, k: f64) -> String {
        let channels = self.model.channels();
        let (Some(vname), Some((corr, ratio))) = (channels.velocity, self.rate_agreement()) else {
            return String::new();
        };
        let (Some(def), Some(v)) = (self.def(vname), self.data.channel(vname)) else {
            return String::new();
        };
        // The velocity over the displacement's rate once the displacement is read anew.
        let after = corr.signum() * ratio.abs() / k;
        let agrees = |r: f64| (1.0 / RATIO..=RATIO).contains(&r);
        if column != channels.displacement || corr.abs() < SAME_SHAPE || agrees(after) {
            return String::new();
        }
        let (_, vf) = self.unit(vname, Quantity::Velocity);
        let (lo, hi) = bulk(v);
        signed_units(Quantity::Velocity)
            .find(|(_, f)| {
                let c = f / vf;
                agrees(after * c)
                    && def.span.is_none_or(|(least, _, most)| {
                        (least..=most).contains(&((hi - lo) * c.abs()))
                    })
            })
            .map(|(u, _)| format!(" --unit {vname}={u}"))
            .unwrap_or_default()
    }

    /// A measured velocity must be the displacement's rate, in sign and size.
    fn velocity_agrees(&self) -> Result<(), DataError> {
        let channels = self.model.channels();
        let (Some(vname), Some((corr, ratio))) = (channels.velocity, self.rate_agreement()) else {
            return Ok(());
        };
        let xname = channels.displacement;
        let (vu, vf) = self.unit(vname, Quantity::Velocity);
        if corr <= -SAME_SHAPE {
            return Err(self.refused(
                vname,
                format!(
                    "falls where the {xname} rises (correlation {:.2} with its rate): the velocity counts the other way; pass --unit {vname}={}",
                    corr,
                    flipped(&vu)
                ),
            ));
        }
        if corr < SAME_SHAPE || (1.0 / RATIO..=RATIO).contains(&ratio) {
            return Ok(());
        }
        let (xu, xf) = self.unit(xname, Quantity::Length);
        let (tu, tf) = self.unit("time", Quantity::Time);
        let speed = fastest(self.data, &channels).unwrap_or(0.0);
        let (slow, quick) = self.model.plausible_speed();
        let agrees = |r: f64| (1.0 / RATIO..=RATIO).contains(&r);
        let mut fixes = Vec::new();
        // The time column in another unit: the rate scales by 1/a.
        for (u, f) in units_of(Quantity::Time) {
            let a = f / tf;
            if *u != tu && agrees(ratio * a) && (slow..=quick).contains(&(speed / a)) {
                fixes.push(format!(
                    "--unit time={u} (the fastest motion would be {} m/s)",
                    crate::params::significant(speed / a)
                ));
            }
        }
        // The displacement in another unit: the rate scales by b.
        if let (Some(def), Some(x)) = (self.def(xname), self.data.channel(xname)) {
            let (lo, hi) = bulk(x);
            for (u, f) in units_of(Quantity::Length) {
                let b = f / xf.abs();
                let fine = def
                    .span
                    .is_none_or(|(least, _, most)| (least..=most).contains(&((hi - lo) * b)));
                if *u != xu && agrees(ratio / b) && fine && (slow..=quick).contains(&(speed * b)) {
                    fixes.push(format!("--unit {xname}={}", keep_sign(u, xf)));
                }
            }
        }
        // The velocity in another unit.
        if let (Some(def), Some(v)) = (self.def(vname), self.data.channel(vname)) {
            let (lo, hi) = bulk(v);
            for (u, f) in units_of(Quantity::Velocity) {
                let c = f / vf.abs();
                let fine = def
                    .span
                    .is_none_or(|(least, _, most)| (least..=most).contains(&((hi - lo) * c)));
                if *u != vu && agrees(ratio * c) && fine {
                    fixes.push(format!("--unit {vname}={}", keep_sign(u, vf)));
                }
            }
        }
        let hint = match fixes.len() {
            0 => format!("check the units of time, {xname} and {vname}"),
            1 => format!("pass {}", fixes[0]),
            _ => format!("pass one of {}", fixes.join(", ")),
        };
        Err(self.refused(
            vname,
            format!(
                "says the motion is {} times as fast as the {xname} read over time (time read as {tu}, {xname} as {xu}, {vname} as {vu}): {hint}",
                crate::params::significant(ratio)
            ),
        ))
    }
}

/// The SI unit of a quantity, as the files write it.
fn si_unit(quantity: Quantity) -> &'static str {
    units_of(quantity).first().map_or("", |u| u.0)
}

/// Every unit of a quantity and its negation, with their factors to SI.
fn signed_units(quantity: Quantity) -> impl Iterator<Item = (String, f64)> {
    units_of(quantity)
        .iter()
        .flat_map(|(u, f)| [(u.to_string(), *f), (format!("-{u}"), -*f)])
}

/// `-mm` for `mm`, `mm` for `-mm`.
fn flipped(unit: &str) -> String {
    match unit.strip_prefix('-') {
        Some(u) => u.to_string(),
        None => format!("-{unit}"),
    }
}

/// `unit`, with a `-` if the column was read with a negative factor.
fn keep_sign(unit: &str, factor: f64) -> String {
    if factor < 0.0 {
        format!("-{unit}")
    } else {
        unit.to_string()
    }
}

/// "mm", or "mm counting the other way" for `-mm`.
fn describe(unit: &str) -> String {
    match unit.strip_prefix('-') {
        Some(u) => format!("{u} counting the other way"),
        None => unit.to_string(),
    }
}

fn ordered(a: f64, b: f64) -> (f64, f64) {
    if a <= b { (a, b) } else { (b, a) }
}

/// Whether readings from `a` to `b` (SI) can be a record of the rig.
fn fits(def: &ColumnDef, a: f64, b: f64) -> bool {
    def.span
        .is_none_or(|(least, _, most)| (least..=most).contains(&(b - a)))
        && def.values.is_none_or(|(lo, hi)| a >= lo && b <= hi)
}

/// How far a spread `raw · factor` is from the rig's typical one (log), for picking a unit.
fn closeness(def: &ColumnDef, raw: f64, factor: f64) -> f64 {
    let typical = def.span.map_or(1.0, |s| s.1);
    let sign = if factor < 0.0 { 1e-9 } else { 0.0 };
    (raw * factor.abs() / typical).ln().abs() + sign
}

/// The bulk of `y`: its 1st and 99th percentiles.
fn bulk(y: &[f64]) -> (f64, f64) {
    if y.is_empty() {
        return (0.0, 0.0);
    }
    let mut v = y.to_vec();
    let at = |v: &mut Vec<f64>, q: f64| {
        let k = (q * (v.len() - 1) as f64).round() as usize;
        *v.select_nth_unstable_by(k, f64::total_cmp).1
    };
    (at(&mut v, BULK.0), at(&mut v, BULK.1))
}

fn shown(v: f64, unit: &str) -> String {
    // `+ 0.0`: no "-0".
    format!("{} {unit}", crate::params::significant(v + 0.0))
}

/// Work done on the rig from sample `from` to `to`: net and gross, J.
#[derive(Clone, Copy, Debug)]
struct Work {
    from: usize,
    to: usize,
    net: f64,
    gross: f64,
}

fn work(x: &[f64], f: &[f64], from: usize, to: usize) -> Work {
    let (mut net, mut gross) = (0.0, 0.0);
    for k in from..to {
        let w = 0.5 * (f[k] + f[k + 1]) * (x[k + 1] - x[k]);
        net += w;
        gross += w.abs();
    }
    Work {
        from,
        to,
        net,
        gross,
    }
}

/// The longest closed cycle of the motion that starts at the record's start
/// or ends at its end (back within `tolerance` of where it began).
fn closed_cycle(x: &[f64], f: &[f64], tolerance: f64) -> Option<Work> {
    let n = x.len();
    let back_to_start = (1..n).rev().find(|&k| (x[k] - x[0]).abs() <= tolerance);
    let from_end = (0..n - 1).find(|&k| (x[k] - x[n - 1]).abs() <= tolerance);
    [back_to_start.map(|b| (0, b)), from_end.map(|a| (a, n - 1))]
        .into_iter()
        .flatten()
        .filter(|(a, b)| b > a)
        .map(|(a, b)| work(x, f, a, b))
        .max_by(|a, b| a.gross.total_cmp(&b.gross))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_read_the_other_way_and_cycles_close() {
        assert_eq!(unit_factor(Quantity::Length, "-mm"), Some(-1e-3));
        assert_eq!(flipped("-cm"), "cm");
        assert_eq!(flipped("m"), "-m");
        // Pressed against a damper and released: work goes in.
        let x: Vec<f64> = (0..200)
            .map(|k| 0.1 * (std::f64::consts::PI * k as f64 / 199.0).sin())
            .collect();
        let f: Vec<f64> = (0..200)
            .map(|k| if k < 100 { 300.0 } else { 5.0 })
            .collect();
        let c = closed_cycle(&x, &f, 1e-3).unwrap();
        assert!(c.net > 0.9 * c.gross, "{c:?}");
        let flipped: Vec<f64> = x.iter().map(|v| -v).collect();
        let c = closed_cycle(&flipped, &f, 1e-3).unwrap();
        assert!(c.net < -0.9 * c.gross, "{c:?}");
        assert_eq!(bulk(&[3.0, 1.0, 2.0]), (1.0, 3.0));
    }
}
