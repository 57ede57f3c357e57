//! The force–current map learned across presses (mode `rtzrc-learned-map`,
//! docs/model.md §6).
//!
//! RTZ (Eq. 15) returns the current to 0 at every release, so every press
//! starts from the same magnetic state and the force the plant gives for a
//! commanded force is repeatable from press to press. Where the inverse of
//! Eq. 14 disagrees with the plant, the force sensor sees the same error at
//! the same displacement each time; this module keeps that error, a
//! correction per displacement node, and updates it once per press
//! (iterative learning control, applied at the release, never inside the
//! press that measured it).
//!
//! Bounded by construction: a fixed table of [`NODES`] corrections, each
//! clamped to ±`limit`, updated by a fraction `rate` of the press's mean
//! error at the node. Nothing here allocates.
//!
//! The force sensor is supervised: a reading that is absent (no value, or
//! not finite) or implausible (further from the reference than
//! [`PLAUSIBLE_FLOOR`] plus the fraction `plausible_error` of it while a
//! settled press goes on) switches the mode to RTZRC's own
//! behaviour at once, with the learned table frozen, until
//! [`RECOVERY_READINGS`] consecutive plausible readings have been seen. Each
//! switch is an [`Event`] in a small fixed log.

use serde::{Deserialize, Serialize};

use super::Bpcc;
use crate::params::{BPCC_POINTS, LearnedMapParams};

/// Nodes of the correction table, evenly spread over the BPCC's displacement
/// range (5 mm apart on the default 0–120 mm table: the table resolves the
/// bias within each BPCC stage, docs/model.md §7).
pub const NODES: usize = 25;

/// A press is settled, and its readings checked and learned from, once the
/// pedal has travelled this far forward since the press began, m. Four
/// pre-yield displacements (docs/model.md §2): φ ≥ 0.98 and friction fully
/// developed, so what remains is the map, not the start of the press.
pub const SETTLING_TRAVEL: f64 = 2.0e-3;

/// The part of the plausible force error that does not grow with the
/// reference, N: about the 0 A force (friction and spring, "about 16 N",
/// docs/model.md §4), which the reference asks less than at the start of
/// the stroke.
pub const PLAUSIBLE_FLOOR: f64 = 20.0;

/// Consecutive plausible readings before a fallback ends (1 s at 20 ms).
pub const RECOVERY_READINGS: u32 = 50;

/// Entries kept in the event log (the oldest is overwritten).
pub const LOG_LENGTH: usize = 8;

/// What the force sensor supervision concluded at the last update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ForceSensorStatus {
    /// Readings plausible: the learned map is applied and learns.
    #[default]
    Ok,
    /// Falling back to RTZRC: a reading was absent (none, or not finite).
    Absent,
    /// Falling back to RTZRC: a reading was implausible for a settled press.
    Implausible,
}

impl ForceSensorStatus {
    /// Whether the mode acts as RTZRC because of the force sensor.
    pub fn is_fallback(self) -> bool {
        self != ForceSensorStatus::Ok
    }
}

/// One entry of the mode's log.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Index of the control update (0 = the first).
    pub update: u64,
    /// The status from this update on.
    pub status: ForceSensorStatus,
    /// The reading that caused it, N (NaN when absent).
    pub reading: f64,
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let update = self.update;
        match self.status {
            ForceSensorStatus::Ok => write!(
                f,
                "control update {update}: force readings plausible again; learned map back on"
            ),
            ForceSensorStatus::Absent => write!(
                f,
                "control update {update}: force reading absent; falling back to RTZRC (learned map frozen)"
            ),
            ForceSensorStatus::Implausible => write!(
                f,
                "control update {update}: force reading {:.1} N implausible; falling back to RTZRC (learned map frozen)",
                self.reading
            ),
        }
    }
}

/// How one update's force reading is used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The reading, if there is one.
    pub force: Option<f64>,
    /// The encoder reading it belongs to, m.
    pub displacement: f64,
    /// BPCC at that displacement, N.
    pub reference_force: f64,
    /// RTZ coefficient ξ at this update (false: releasing).
    pub rtz_active: bool,
    /// The velocity estimate is above 0.
    pub moving_forward: bool,
    /// The previous update's command was free (target above 0, duty not clamped),
    /// so the force now says something about the map.
    pub command_was_free: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnedMap {
    /// Force the plant gives above the reference at each node, N.
    correction: [f64; NODES],
    /// This press's Σ w·e and Σ w per node (w the node's interpolation weight).
    press_error: [f64; NODES],
    press_weight: [f64; NODES],
    /// Encoder reading where the present press began, m (None while releasing).
    press_start: Option<f64>,
    /// Presses whose errors have been learned.
    presses_learned: u32,
    status: ForceSensorStatus,
    plausible_run: u32,
    log: [Event; LOG_LENGTH],
    /// Entries written to the log in all (the newest is at `(written − 1) % LOG_LENGTH`).
    written: u64,
    /// Entries handed out by [`LearnedMap::take_events`] (or overwritten before).
    taken: u64,
}

impl Default for LearnedMap {
    fn default() -> Self {
        Self {
            correction: [0.0; NODES],
            press_error: [0.0; NODES],
            press_weight: [0.0; NODES],
            press_start: None,
            presses_learned: 0,
            status: ForceSensorStatus::Ok,
            plausible_run: 0,
            log: [Event::default(); LOG_LENGTH],
            written: 0,
            taken: 0,
        }
    }
}

/// The two nodes around `s` and the weight of the upper one (hat functions).
fn nodes_around(bpcc: &Bpcc, s: f64) -> (usize, f64) {
    let x = &bpcc.table().displacement;
    let spacing = (x[BPCC_POINTS - 1] - x[0]) / (NODES - 1) as f64;
    let u = ((s - x[0]) / spacing).clamp(0.0, (NODES - 1) as f64);
    // NaN clamps to NaN; `as usize` makes it 0, the table's start.
    let k = (u as usize).min(NODES - 2);
    let weight = if u.is_nan() { 0.0 } else { u - k as f64 };
    (k, weight)
}

impl LearnedMap {
    /// The learned correction at displacement `s`, N (linear between nodes).
    pub fn correction_at(&self, bpcc: &Bpcc, s: f64) -> f64 {
        let (k, w) = nodes_around(bpcc, s);
        (1.0 - w) * self.correction[k] + w * self.correction[k + 1]
    }

    /// The correction table, N, node by node.
    pub fn corrections(&self) -> &[f64; NODES] {
        &self.correction
    }

    pub fn status(&self) -> ForceSensorStatus {
        self.status
    }

    pub fn presses_learned(&self) -> u32 {
        self.presses_learned
    }

    /// The log, oldest entry first.
    pub fn events(&self) -> impl Iterator<Item = &Event> {
        let n = self.written.min(LOG_LENGTH as u64);
        (self.written - n..self.written).map(|k| &self.log[(k % LOG_LENGTH as u64) as usize])
    }

    /// Entries ever written (more than [`LOG_LENGTH`] means the oldest are gone).
    pub fn events_written(&self) -> u64 {
        self.written
    }

    /// The log as a queue for a reader outside the controller (the FMU's
    /// logger): hands each entry not taken before to `each`, oldest first,
    /// and returns how many were overwritten before they could be taken.
    /// Allocates nothing.
    pub fn take_events(&mut self, mut each: impl FnMut(&Event)) -> u64 {
        let oldest_kept = self.written.saturating_sub(LOG_LENGTH as u64);
        let lost = oldest_kept.saturating_sub(self.taken);
        for k in self.taken.max(oldest_kept)..self.written {
            each(&self.log[(k % LOG_LENGTH as u64) as usize]);
        }
        self.taken = self.written;
        lost
    }

    /// Whether everything in it is a number this mode can hold.
    pub fn is_finite(&self, params: &LearnedMapParams) -> bool {
        self.correction
            .iter()
            .all(|c| c.is_finite() && c.abs() <= params.limit)
            && self.press_error.iter().all(|x| x.is_finite())
            && self.press_weight.iter().all(|w| w.is_finite() && *w >= 0.0)
            && self.press_start.is_none_or(f64::is_finite)
    }

    /// Takes one update's reading: supervises the sensor, learns from it and
    /// closes the press at a release. Returns the status from now on.
    pub fn observe(
        &mut self,
        bpcc: &Bpcc,
        params: &LearnedMapParams,
        update: u64,
        reading: Reading,
    ) -> ForceSensorStatus {
        if !reading.rtz_active {
            // Released (Eq. 15's ξ = 0): the press is over; learn from it.
            if self.press_start.take().is_some() {
                self.end_press(params);
            }
        } else if self.press_start.is_none() {
            self.press_start = Some(reading.displacement);
        }
        // Only while the encoder shows the pedal going forward: a release
        // unloads the damper (the clutch freewheels) up to one period before
        // the encoder can show it, and a held pedal says nothing new.
        let settled = reading.moving_forward
            && self
                .press_start
                .is_some_and(|start| reading.displacement - start >= SETTLING_TRAVEL);
        let verdict = match reading.force {
            Some(f) if f.is_finite() => {
                let error = f - reading.reference_force;
                let plausible =
                    PLAUSIBLE_FLOOR + params.plausible_error * reading.reference_force.abs();
                if settled && error.abs() > plausible {
                    ForceSensorStatus::Implausible
                } else {
                    if settled && reading.command_was_free && self.status == ForceSensorStatus::Ok {
                        self.accumulate(bpcc, reading.displacement, error);
                    }
                    ForceSensorStatus::Ok
                }
            }
            _ => ForceSensorStatus::Absent,
        };
        self.supervise(verdict, settled, update, reading.force);
        self.status
    }

    /// The status machine: any bad reading falls back at once (and forgets
    /// the press so far); [`RECOVERY_READINGS`] plausible settled readings in
    /// a row end the fallback.
    fn supervise(
        &mut self,
        verdict: ForceSensorStatus,
        settled: bool,
        update: u64,
        force: Option<f64>,
    ) {
        if verdict.is_fallback() {
            self.plausible_run = 0;
            self.press_error = [0.0; NODES];
            self.press_weight = [0.0; NODES];
            if self.status != verdict {
                self.status = verdict;
                self.record(update, force);
            }
        } else if self.status.is_fallback() && settled {
            self.plausible_run += 1;
            if self.plausible_run >= RECOVERY_READINGS {
                self.status = ForceSensorStatus::Ok;
                self.record(update, force);
            }
        }
    }

    fn record(&mut self, update: u64, force: Option<f64>) {
        self.log[(self.written % LOG_LENGTH as u64) as usize] = Event {
            update,
            status: self.status,
            reading: force.unwrap_or(f64::NAN),
        };
        self.written += 1;
    }

    fn accumulate(&mut self, bpcc: &Bpcc, s: f64, error: f64) {
        let (k, w) = nodes_around(bpcc, s);
        self.press_error[k] += (1.0 - w) * error;
        self.press_weight[k] += 1.0 - w;
        self.press_error[k + 1] += w * error;
        self.press_weight[k + 1] += w;
    }

    /// Iterative learning at the end of a press: each node seen in it moves
    /// by `rate` times the press's mean error there, kept within ±`limit`.
    fn end_press(&mut self, params: &LearnedMapParams) {
        // Less than a quarter of a reading's weight says too little about a node.
        const MIN_WEIGHT: f64 = 0.25;
        let mut learned = false;
        for j in 0..NODES {
            let weight = self.press_weight[j];
            if weight >= MIN_WEIGHT && params.rate > 0.0 {
                let mean = self.press_error[j] / weight;
                self.correction[j] =
                    (self.correction[j] + params.rate * mean).clamp(-params.limit, params.limit);
                learned = true;
            }
        }
        self.press_error = [0.0; NODES];
        self.press_weight = [0.0; NODES];
        if learned {
            self.presses_learned += 1;
        }
    }

    /// Keeps the corrections within a (new, smaller) limit.
    pub fn clamp_to(&mut self, limit: f64) {
        for c in &mut self.correction {
            *c = c.clamp(-limit, limit);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{BpccTable, LearnedMapParams};

    fn reading(s: f64, force: Option<f64>, rtz_active: bool) -> Reading {
        let bpcc = Bpcc::new(BpccTable::default());
        Reading {
            force,
            displacement: s,
            reference_force: bpcc.force(s),
            rtz_active,
            moving_forward: rtz_active,
            command_was_free: true,
        }
    }

    /// One press from 0 to 120 mm with the force `offset(F_ref)` above the BPCC, then a release.
    fn press(map: &mut LearnedMap, params: &LearnedMapParams, offset: impl Fn(f64) -> f64) {
        let bpcc = Bpcc::new(BpccTable::default());
        for k in 0..=120 {
            let s = k as f64 * 1e-3;
            let f = bpcc.force(s);
            map.observe(&bpcc, params, k, reading(s, Some(f + offset(f)), true));
        }
        map.observe(&bpcc, params, 121, reading(0.119, Some(0.0), false));
    }

    #[test]
    fn learns_once_per_press_and_stays_within_its_limit() {
        let bpcc = Bpcc::new(BpccTable::default());
        let params = LearnedMapParams::default();
        let mut map = LearnedMap::default();
        press(&mut map, &params, |_| 10.0);
        assert_eq!(map.presses_learned(), 1);
        // Learned at the release: rate × error away from the settling travel at the start.
        assert!((map.correction_at(&bpcc, 0.06) - params.rate * 10.0).abs() < 1e-9);
        // A plant that never answers: the corrections stop at the limit.
        for _ in 0..50 {
            press(&mut map, &params, |f| 15.0 + 0.2 * f);
        }
        assert!(map.corrections().iter().all(|c| c.abs() <= params.limit));
        assert_eq!(map.correction_at(&bpcc, 0.06), params.limit);
    }

    #[test]
    fn a_frozen_map_does_not_move() {
        let bpcc = Bpcc::new(BpccTable::default());
        let params = LearnedMapParams {
            rate: 0.0,
            ..Default::default()
        };
        let mut map = LearnedMap::default();
        press(&mut map, &params, |_| 10.0);
        assert_eq!(map.correction_at(&bpcc, 0.06), 0.0);
        assert_eq!(map.presses_learned(), 0);
    }

    #[test]
    fn an_absent_or_implausible_reading_falls_back_and_says_so() {
        let bpcc = Bpcc::new(BpccTable::default());
        let params = LearnedMapParams::default();
        let mut map = LearnedMap::default();
        assert!(
            map.observe(&bpcc, &params, 0, reading(0.0, None, true))
                .is_fallback()
        );
        assert_eq!(map.status(), ForceSensorStatus::Absent);
        let implausible = Some(0.0);
        map.observe(&bpcc, &params, 1, reading(0.05, implausible, true));
        assert_eq!(map.status(), ForceSensorStatus::Implausible);
        let log: Vec<String> = map.events().map(|e| e.to_string()).collect();
        assert_eq!(log.len(), 2);
        assert!(
            log[0].contains("absent") && log[0].contains("RTZRC"),
            "{log:?}"
        );
        assert!(log[1].contains("implausible"), "{log:?}");
        // Plausible settled readings end the fallback after RECOVERY_READINGS.
        for k in 0..RECOVERY_READINGS as u64 {
            let s = 0.01 + k as f64 * 1e-3;
            map.observe(&bpcc, &params, 2 + k, reading(s, Some(bpcc.force(s)), true));
        }
        assert_eq!(map.status(), ForceSensorStatus::Ok);
        assert!(
            map.events()
                .last()
                .unwrap()
                .to_string()
                .contains("plausible again")
        );
    }

    #[test]
    fn the_log_keeps_the_newest_entries() {
        let bpcc = Bpcc::new(BpccTable::default());
        let params = LearnedMapParams::default();
        let mut map = LearnedMap::default();
        for k in 0..(2 * LOG_LENGTH as u64) {
            let force = if k % 2 == 0 { None } else { Some(f64::NAN) };
            map.observe(&bpcc, &params, k, reading(0.0, force, true));
            map.status = ForceSensorStatus::Ok; // force a new entry each time
        }
        assert_eq!(map.events().count(), LOG_LENGTH);
        assert_eq!(map.events().next().unwrap().update, LOG_LENGTH as u64);
        assert_eq!(map.events_written(), 2 * LOG_LENGTH as u64);
    }
}
