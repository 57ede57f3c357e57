//! Measurement files (docs/model.md §10): CSV with one header row, SI units,
//! `#` comment lines and `# key: value` metadata; columns mapped from other
//! rigs' names and units; non-uniform sampling allowed. A native run's
//! [`Recording`] becomes a record here too, so `simulate` and `synth` write
//! through the one writer and their files read back as measurements.
//!
//! Every problem is reported with the file, the line and the column, never a panic.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

pub use super::error::DataError;
use super::error::{MeasurementError, Result};
use crate::scenario::Phase;
use crate::sim::{Recording, Sample};

/// Physical quantity of a column, for unit conversion on reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// s
    Time,
    /// m
    Length,
    /// m/s
    Velocity,
    /// m/s² (or uncalibrated)
    Acceleration,
    /// N
    Force,
    /// A
    Current,
    /// V
    Voltage,
    /// 1 (a fraction; `%` accepted)
    Ratio,
    /// N·m
    Torque,
}

/// One column a rig reads from a measurement file (besides `time`).
#[derive(Clone, Copy, Debug)]
pub struct ColumnDef {
    /// Canonical name in files and on the command line, e.g. `pedal_force`.
    pub name: &'static str,
    pub quantity: Quantity,
    pub required: bool,
    /// The spread (max − min) a record of this rig plausibly has, SI:
    /// `(least, typical, most)`; outside it the unit is likely wrong, and
    /// above `most` no record of the rig can be (it is refused).
    pub span: Option<(f64, f64, f64)>,
    /// The values a reading of the rig can take at all, SI (a pedal's
    /// travel between its stop and its full stroke, give or take a
    /// sensor's offset); outside, the record is refused.
    pub values: Option<(f64, f64)>,
}

impl ColumnDef {
    /// A column every record of the rig has.
    pub const fn required(name: &'static str, quantity: Quantity) -> Self {
        Self {
            name,
            quantity,
            required: true,
            span: None,
            values: None,
        }
    }

    /// A column a record may lack.
    pub const fn optional(name: &'static str, quantity: Quantity) -> Self {
        Self {
            name,
            quantity,
            required: false,
            span: None,
            values: None,
        }
    }

    /// With the spread a record plausibly has: `(least, typical, most)`, SI.
    pub const fn spanning(mut self, least: f64, typical: f64, most: f64) -> Self {
        self.span = Some((least, typical, most));
        self
    }

    /// With the values a reading can take at all, SI.
    pub const fn within(mut self, lowest: f64, highest: f64) -> Self {
        self.values = Some((lowest, highest));
        self
    }
}

/// A record: time and named channels, all SI, all the same length.
#[derive(Clone, Debug, Default)]
pub struct Measurement {
    /// Where it came from (file name), for messages.
    pub source: String,
    /// `# key: value` lines, in file order.
    pub metadata: Vec<(String, String)>,
    /// Time, s, strictly increasing.
    pub time: Vec<f64>,
    /// Channels by canonical name (`pedal_force`, `coil_current`, ...), SI units.
    pub channels: BTreeMap<String, Vec<f64>>,
    /// Per sample, whether it is scored or set apart and why (empty: every
    /// sample is used); `screen` fills it before any fit.
    pub apart: Vec<Apart>,
    /// Per sample, whether the command's reading alone is set apart (an
    /// event whose timing moves the command for longer than the force).
    pub command_apart: Vec<bool>,
}

/// Why a sample is left out of fits, costs and error statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Apart {
    #[default]
    Used,
    /// A reading far from its neighbours (a spike).
    Outlier,
    /// A reading stuck at a limit of its channel.
    Clipped,
    /// Within the timing uncertainty of an event (a release onset).
    Event,
}

impl Measurement {
    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Whether sample `k` is scored (not set apart).
    pub fn used(&self, k: usize) -> bool {
        self.apart.get(k).is_none_or(|a| *a == Apart::Used)
    }

    /// Whether sample `k` of the command is scored.
    pub fn command_used(&self, k: usize) -> bool {
        self.used(k) && !self.command_apart.get(k).copied().unwrap_or(false)
    }

    /// The stretches set apart, `(from, to, why)` with `to` exclusive.
    pub fn apart_ranges(&self) -> Vec<(usize, usize, Apart)> {
        let mut out: Vec<(usize, usize, Apart)> = Vec::new();
        for (k, &a) in self.apart.iter().enumerate() {
            if a == Apart::Used {
                continue;
            }
            match out.last_mut() {
                Some(last) if last.1 == k && last.2 == a => last.1 = k + 1,
                _ => out.push((k, k + 1, a)),
            }
        }
        out
    }

    /// The stretches where only the command is set apart, `(from, to)`.
    pub fn command_apart_ranges(&self) -> Vec<(usize, usize)> {
        let mut out: Vec<(usize, usize)> = Vec::new();
        for (k, &a) in self.command_apart.iter().enumerate() {
            if !a {
                continue;
            }
            match out.last_mut() {
                Some(last) if last.1 == k => last.1 = k + 1,
                _ => out.push((k, k + 1)),
            }
        }
        out
    }

    /// The samples that are scored.
    pub fn used_count(&self) -> usize {
        (0..self.len()).filter(|&k| self.used(k)).count()
    }

    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels.get(name).map(|v| v.as_slice())
    }

    /// A channel the caller cannot do without.
    pub fn require(&self, name: &str) -> Result<&[f64], DataError> {
        self.channel(name).ok_or_else(|| DataError {
            file: self.source.clone(),
            line: None,
            column: Some(name.to_string()),
            message: "the record has no such column (map it with --column)".into(),
        })
    }

    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Duration from the first to the last sample, s.
    pub fn duration(&self) -> f64 {
        match (self.time.first(), self.time.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// The samples `range` as a record of their own (same source, metadata).
    pub fn slice(&self, range: std::ops::Range<usize>) -> Measurement {
        Measurement {
            source: self.source.clone(),
            metadata: self.metadata.clone(),
            time: self.time[range.clone()].to_vec(),
            channels: self
                .channels
                .iter()
                .map(|(k, v)| (k.clone(), v[range.clone()].to_vec()))
                .collect(),
            apart: (self.apart.get(range.clone()))
                .map(<[Apart]>::to_vec)
                .unwrap_or_default(),
            command_apart: (self.command_apart.get(range))
                .map(<[bool]>::to_vec)
                .unwrap_or_default(),
        }
    }
}

/// A recording's channel: its name in files and its value at a sample, SI.
type RunChannel = (&'static str, fn(&Sample) -> f64);

/// A native run's channels, in the order `simulate` writes them: the
/// measurement format's columns (docs/model.md §10), then the model's internal
/// signals; the vehicle's two only for runs with a vehicle.
const RUN_CHANNELS: [RunChannel; 11] = [
    ("pedal_displacement", |s| s.outputs.pedal_displacement),
    ("pedal_force", |s| s.outputs.pedal_force),
    ("coil_current", |s| s.outputs.coil_current),
    ("pedal_velocity", |s| s.outputs.pedal_velocity),
    ("pwm_duty", |s| s.outputs.pwm_duty),
    ("reference_force", |s| s.outputs.reference_force),
    ("target_current", |s| s.outputs.target_current),
    ("pedal_velocity_estimate", |s| {
        s.outputs.pedal_velocity_estimate
    }),
    ("rtz_active", |s| f64::from(u8::from(s.outputs.rtz_active))),
    ("brake_demand", |s| s.outputs.brake_demand),
    ("phase", |s| phase_code(s.phase)),
];
const VEHICLE_CHANNELS: [RunChannel; 2] = [
    ("brake_torque", |s| s.brake_torque),
    ("vehicle_speed", |s| s.vehicle_speed),
];

/// The `phase` channel's codes, the sign of the driver's move; the record
/// carries them in its `phase_codes` metadata line so the file explains itself.
const PHASE_CODES: &str = "1 pressing, 0 holding, -1 releasing";

fn phase_code(phase: Phase) -> f64 {
    match phase {
        Phase::Pressing => 1.0,
        Phase::Holding => 0.0,
        Phase::Releasing => -1.0,
    }
}

/// Every channel a recording may have, in the order `simulate` writes them.
pub fn recording_order() -> Vec<&'static str> {
    RUN_CHANNELS
        .iter()
        .chain(&VEHICLE_CHANNELS)
        .map(|(name, _)| *name)
        .collect()
}

impl Measurement {
    /// A native run as a record: its time, every channel of [`recording_order`]
    /// it has, and the `phase_codes` metadata line.
    pub fn from_recording(recording: &Recording) -> Measurement {
        let vehicle: &[RunChannel] = if recording.has_vehicle {
            &VEHICLE_CHANNELS
        } else {
            &[]
        };
        let channels = RUN_CHANNELS
            .iter()
            .chain(vehicle)
            .map(|(name, value)| {
                let values = recording.samples.iter().map(value).collect();
                (name.to_string(), values)
            })
            .collect();
        Measurement {
            source: recording.scenario.clone(),
            metadata: vec![("phase_codes".into(), PHASE_CODES.into())],
            time: recording.samples.iter().map(|s| s.outputs.time).collect(),
            channels,
            apart: Vec::new(),
            command_apart: Vec::new(),
        }
    }
}

/// How to read a file: which columns, under which names, in which units.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// The rig's columns (besides `time`).
    pub columns: Vec<ColumnDef>,
    /// Canonical name → name in the file (`--column pedal_force=F`); `time` too.
    pub rename: BTreeMap<String, String>,
    /// Canonical name → unit in the file (`--unit pedal_displacement=cm`); `time` too.
    pub units: BTreeMap<String, String>,
    /// Refuse files with more data rows than this (0: 20 million).
    pub max_rows: usize,
}

impl ReadOptions {
    pub fn new(columns: Vec<ColumnDef>) -> Self {
        Self {
            columns,
            ..Default::default()
        }
    }

    /// Parses `NAME=VALUE` items of `--column` / `--unit`.
    pub fn parse_mapping(items: &[String], what: &str) -> Result<BTreeMap<String, String>> {
        let mut out = BTreeMap::new();
        for item in items {
            let pair = item
                .split_once('=')
                .map(|(k, v)| (k.trim(), v.trim()))
                .filter(|(k, v)| !k.is_empty() && !v.is_empty());
            let Some((k, v)) = pair else {
                return Err(MeasurementError::option(
                    format!("--{what} `{item}`"),
                    "expected NAME=VALUE",
                ));
            };
            out.insert(k.to_string(), v.to_string());
        }
        Ok(out)
    }
}

const DEFAULT_MAX_ROWS: usize = 20_000_000;

/// The units a quantity may be given in, with their factors to SI.
pub fn units_of(quantity: Quantity) -> &'static [(&'static str, f64)] {
    match quantity {
        Quantity::Time => &[("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("min", 60.0)],
        Quantity::Length => &[
            ("m", 1.0),
            ("cm", 1e-2),
            ("mm", 1e-3),
            ("um", 1e-6),
            ("in", 0.0254),
        ],
        Quantity::Velocity => &[
            ("m/s", 1.0),
            ("cm/s", 1e-2),
            ("mm/s", 1e-3),
            ("in/s", 0.0254),
        ],
        Quantity::Acceleration => &[("m/s2", 1.0), ("m/s^2", 1.0), ("g", 9.80665), ("1", 1.0)],
        Quantity::Force => &[
            ("N", 1.0),
            ("kN", 1e3),
            ("daN", 10.0),
            ("lbf", 4.448_221_615),
        ],
        Quantity::Current => &[("A", 1.0), ("mA", 1e-3)],
        Quantity::Voltage => &[("V", 1.0), ("mV", 1e-3)],
        Quantity::Ratio => &[("1", 1.0), ("%", 1e-2)],
        Quantity::Torque => &[("N.m", 1.0), ("Nm", 1.0), ("N*m", 1.0), ("N·m", 1.0)],
    }
}

/// Factor from `unit` to SI for a quantity (`None`: not a unit of it); a
/// leading `-` (`-mm`) reads a column that counts the other way.
pub fn unit_factor(quantity: Quantity, unit: &str) -> Option<f64> {
    let u = unit.trim();
    let (sign, u) = match u.strip_prefix('-') {
        Some(rest) => (-1.0, rest.trim_start()),
        None => (1.0, u),
    };
    units_of(quantity)
        .iter()
        .find(|(name, _)| *name == u)
        .map(|(_, f)| sign * *f)
}

/// Reads a measurement file.
pub fn read_csv(path: &Path, options: &ReadOptions) -> Result<Measurement, DataError> {
    let shown = path.display().to_string();
    let text = std::fs::read(path).map_err(|e| DataError {
        file: shown.clone(),
        line: None,
        column: None,
        message: e.to_string(),
    })?;
    read_csv_bytes(&text, &shown, options)
}

/// Reads a measurement from bytes; `source` names it in errors.
pub fn read_csv_bytes(
    bytes: &[u8],
    source: &str,
    options: &ReadOptions,
) -> Result<Measurement, DataError> {
    let at = Locator(source);
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(bytes);
    let headers = match reader.headers() {
        Ok(h) => h.clone(),
        Err(e) => return Err(at.error(e.position().map(|p| p.line()), None, e.to_string())),
    };
    if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
        return Err(at.error(None, None, "empty file: no header row".into()));
    }
    let wanted = resolve_columns(&headers, options, &at)?;
    let max_rows = if options.max_rows == 0 {
        DEFAULT_MAX_ROWS
    } else {
        options.max_rows
    };
    let columns = read_rows(&mut reader, &headers, &wanted, max_rows, &at)?;
    let mut time = Vec::new();
    let mut channels = BTreeMap::new();
    for (column, values) in wanted.into_iter().zip(columns) {
        if column.name == "time" {
            time = values;
        } else {
            channels.insert(column.name.to_string(), values);
        }
    }
    Ok(Measurement {
        source: source.to_string(),
        metadata: read_metadata(bytes),
        time,
        channels,
        apart: Vec::new(),
        command_apart: Vec::new(),
    })
}

/// Names the file in every error of one reading.
struct Locator<'a>(&'a str);

impl Locator<'_> {
    fn error(&self, line: Option<u64>, column: Option<&str>, message: String) -> DataError {
        DataError {
            file: self.0.to_string(),
            line,
            column: column.map(str::to_string),
            message,
        }
    }
}

/// `# key: value` lines (the csv reader skips every `#` line).
fn read_metadata(bytes: &[u8]) -> Vec<(String, String)> {
    let mut metadata = Vec::new();
    for line in bytes.split(|&b| b == b'\n') {
        let line = String::from_utf8_lossy(line);
        if let Some(rest) = line.trim().strip_prefix('#')
            && let Some((k, v)) = rest.split_once(':')
        {
            let k = k.trim();
            if !k.is_empty() && !k.contains(' ') {
                metadata.push((k.to_string(), v.trim().to_string()));
            }
        }
    }
    metadata
}

/// A file column that feeds a canonical column, with its factor to SI.
struct Wanted {
    name: &'static str,
    index: usize,
    factor: f64,
}

/// Which file column feeds which canonical column: `time` first, then the
/// rig's columns the file has (a missing required one is an error).
fn resolve_columns(
    headers: &csv::StringRecord,
    options: &ReadOptions,
    at: &Locator,
) -> Result<Vec<Wanted>, DataError> {
    let header_list = headers.iter().collect::<Vec<_>>().join(", ");
    for key in options.rename.keys().chain(options.units.keys()) {
        if key != "time" && !options.columns.iter().any(|c| c.name == key) {
            let names: Vec<&str> = options.columns.iter().map(|c| c.name).collect();
            let message = format!(
                "not a column of this rig; columns: time, {}",
                names.join(", ")
            );
            return Err(at.error(None, Some(key), message));
        }
    }
    let time = ColumnDef::required("time", Quantity::Time);
    let mut wanted = Vec::new();
    for def in std::iter::once(time).chain(options.columns.iter().copied()) {
        let mapped = options.rename.get(def.name).map(String::as_str);
        let Some(index) = headers.iter().position(|h| h == mapped.unwrap_or(def.name)) else {
            let message = match (mapped, def.required) {
                (Some(n), true) => format!(
                    "required column `{}` (mapped to `{n}`) is missing; the header has: {header_list}",
                    def.name
                ),
                (None, true) => format!(
                    "required column `{}` is missing; the header has: {header_list} (map other names with --column {}=NAME)",
                    def.name, def.name
                ),
                (Some(n), false) => {
                    format!("mapped to `{n}`, which the header does not have: {header_list}")
                }
                (None, false) => continue,
            };
            return Err(at.error(Some(1), Some(def.name), message));
        };
        let factor = match options.units.get(def.name) {
            Some(unit) => unit_factor(def.quantity, unit).ok_or_else(|| {
                let known: Vec<&str> = units_of(def.quantity).iter().map(|(n, _)| *n).collect();
                let message = format!(
                    "unit `{}` does not parse for this column; known: {} (a leading `-` flips the sign)",
                    unit.trim(),
                    known.join(", ")
                );
                at.error(None, Some(def.name), message)
            })?,
            None => 1.0,
        };
        wanted.push(Wanted {
            name: def.name,
            index,
            factor,
        });
    }
    Ok(wanted)
}

/// The data rows, one vector per wanted column, SI; time strictly increasing.
fn read_rows(
    reader: &mut csv::Reader<&[u8]>,
    headers: &csv::StringRecord,
    wanted: &[Wanted],
    max_rows: usize,
    at: &Locator,
) -> Result<Vec<Vec<f64>>, DataError> {
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    let mut record = csv::StringRecord::new();
    let mut rows = 0usize;
    let mut previous_time: Option<(f64, u64)> = None;
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map(|p| p.line());
                return Err(at.error(line, None, format!("malformed CSV: {e}")));
            }
        }
        let line = record.position().map(|p| p.line());
        rows += 1;
        if rows > max_rows {
            let message = format!("more than {max_rows} data rows; split the record");
            return Err(at.error(line, None, message));
        }
        for (column, values) in wanted.iter().zip(&mut columns) {
            let cell = record.get(column.index).unwrap_or("");
            let shown = &headers[column.index];
            let value = parse_cell(cell, line, shown, at)? * column.factor;
            if column.name == "time" {
                check_time(value, previous_time, cell, line, shown, at)?;
                previous_time = Some((value, line.unwrap_or(0)));
            }
            values.push(value);
        }
    }
    if rows < 2 {
        let message = format!("{rows} data rows: a record needs at least 2");
        return Err(at.error(None, None, message));
    }
    Ok(columns)
}

fn parse_cell(cell: &str, line: Option<u64>, column: &str, at: &Locator) -> Result<f64, DataError> {
    let value: f64 = cell
        .parse()
        .map_err(|_| at.error(line, Some(column), format!("`{cell}` is not a number")))?;
    if !value.is_finite() {
        let message = format!("`{cell}` is not a finite number");
        return Err(at.error(line, Some(column), message));
    }
    Ok(value)
}

/// Time must rise strictly: a repeated or falling stamp is a broken record.
fn check_time(
    value: f64,
    previous: Option<(f64, u64)>,
    cell: &str,
    line: Option<u64>,
    column: &str,
    at: &Locator,
) -> Result<(), DataError> {
    let Some((t0, l0)) = previous else {
        return Ok(());
    };
    let message = if value == t0 {
        format!("duplicate timestamp {cell} (same as line {l0})")
    } else if value < t0 {
        format!("time is not increasing: {cell} after {t0} (line {l0})")
    } else {
        return Ok(());
    };
    Err(at.error(line, Some(column), message))
}

/// Opens `path` for writing; an existing file is only replaced with `force`.
pub fn create_output(path: &Path, force: bool) -> Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.write(true);
    if force {
        options.create(true).truncate(true);
    } else {
        options.create_new(true);
    }
    options.open(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::AlreadyExists {
            MeasurementError::Exists {
                path: path.display().to_string(),
            }
        } else {
            MeasurementError::io(path, e)
        }
    })
}

/// Refuses an existing output without `force`, before any work is done
/// ([`create_output`] checks again, atomically, when it writes).
pub fn guard_output(path: &Path, force: bool) -> Result<()> {
    if path.exists() && !force {
        return Err(MeasurementError::Exists {
            path: path.display().to_string(),
        });
    }
    Ok(())
}

/// Writes `text` to a new file (replacing one only with `force`).
pub fn write_output(path: &Path, text: &str, force: bool) -> Result<()> {
    let mut file = create_output(path, force)?;
    file.write_all(text.as_bytes())
        .map_err(|e| MeasurementError::io(path, e))
}

/// Writes a record in the measurement format: metadata, header, SI values.
/// `order` lists the channels to write (those missing are skipped).
pub fn write_csv(data: &Measurement, order: &[&str], path: &Path, force: bool) -> Result<()> {
    let file = create_output(path, force)?;
    write_measurement(file, data, order).map_err(|e| MeasurementError::io(path, e))
}

/// The one writer of the measurement format (docs/model.md §10): `# key: value`
/// lines, one header row (`time`, then the channels of `order` the record has)
/// and the values in Rust's shortest form that parses back to the same `f64`,
/// so a written record reads back bit for bit.
pub fn write_measurement(
    out: impl Write,
    data: &Measurement,
    order: &[&str],
) -> std::io::Result<()> {
    use std::fmt::Write as _;
    let mut out = std::io::BufWriter::new(out);
    // Metadata lines are comments to a CSV reader, so they go in front of the csv writer.
    for (k, v) in &data.metadata {
        writeln!(out, "# {k}: {v}")?;
    }
    let names: Vec<&str> = order
        .iter()
        .copied()
        .filter(|n| data.channels.contains_key(*n))
        .collect();
    let mut writer = csv::Writer::from_writer(out);
    writer.write_field("time")?;
    writer.write_record(&names)?;
    let columns: Vec<&[f64]> = names.iter().map(|n| data.channels[*n].as_slice()).collect();
    let mut cell = String::new();
    for (i, t) in data.time.iter().enumerate() {
        for value in std::iter::once(*t).chain(columns.iter().map(|c| c[i])) {
            cell.clear();
            write!(cell, "{value}").expect("formatting into a String cannot fail");
            writer.write_field(&cell)?;
        }
        writer.write_record(None::<&[u8]>)?;
    }
    writer.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cols() -> Vec<ColumnDef> {
        vec![
            ColumnDef::required("pedal_displacement", Quantity::Length),
            ColumnDef::required("pedal_force", Quantity::Force),
            ColumnDef::optional("pwm_duty", Quantity::Ratio),
        ]
    }

    fn read(text: &str, o: &ReadOptions) -> Result<Measurement, DataError> {
        read_csv_bytes(text.as_bytes(), "d.csv", o)
    }

    #[test]
    fn reads_metadata_mapping_and_units() {
        let mut o = ReadOptions::new(cols());
        o.rename.insert("pedal_force".into(), "F".into());
        o.units.insert("pedal_displacement".into(), "cm".into());
        let m = read(
            "# scenario: ramp-low\n# a comment\ntime,pedal_displacement,F\n0,1,5\n0.001,2,6\n",
            &o,
        )
        .unwrap();
        assert_eq!(m.meta("scenario"), Some("ramp-low"));
        assert_eq!(m.channel("pedal_displacement").unwrap(), &[0.01, 0.02]);
        assert_eq!(m.channel("pedal_force").unwrap(), &[5.0, 6.0]);
        assert!(m.channel("pwm_duty").is_none());
    }

    #[test]
    fn written_records_read_back_bit_for_bit() {
        let awkward = [0.1 + 0.2, -0.0, 1e-300, 5e-324, 123456.789e10, -1.0 / 3.0];
        let mut m = Measurement {
            metadata: vec![("scenario".into(), "ramp-low".into())],
            time: (0..awkward.len()).map(|k| k as f64 * 1e-3 + 1e-9).collect(),
            ..Default::default()
        };
        m.channels.insert("pedal_force".into(), awkward.to_vec());
        m.channels
            .insert("pwm_duty".into(), awkward.iter().map(|v| -v).collect());
        let mut bytes = Vec::new();
        write_measurement(&mut bytes, &m, &["pwm_duty", "pedal_force", "absent"]).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(
            text.starts_with("# scenario: ramp-low\ntime,pwm_duty,pedal_force\n"),
            "{text}"
        );
        let columns = vec![
            ColumnDef::optional("pedal_force", Quantity::Force),
            ColumnDef::optional("pwm_duty", Quantity::Ratio),
        ];
        let back = read_csv_bytes(&bytes, "w.csv", &ReadOptions::new(columns)).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(back.metadata, m.metadata);
        assert_eq!(bits(&back.time), bits(&m.time));
        for (name, values) in &m.channels {
            assert_eq!(bits(back.channel(name).unwrap()), bits(values), "{name}");
        }
    }

    #[test]
    fn bad_input_names_file_line_and_column() {
        let o = ReadOptions::new(cols());
        let e = read("", &o).unwrap_err().to_string();
        assert!(e.contains("d.csv") && e.contains("empty"), "{e}");
        let e = read("time,pedal_force\n0,1\n1,2\n", &o)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("pedal_displacement") && e.contains("missing"),
            "{e}"
        );
        let h = "time,pedal_displacement,pedal_force\n";
        let e = read(&format!("{h}0,0,1\n1,x,2\n"), &o).unwrap_err();
        assert_eq!(
            (e.line, e.column.as_deref()),
            (Some(3), Some("pedal_displacement"))
        );
        let e = read(&format!("{h}0,0,1\n1,0,NaN\n"), &o).unwrap_err();
        assert_eq!(
            (e.line, e.column.as_deref()),
            (Some(3), Some("pedal_force"))
        );
        let e = read(&format!("{h}0,0,1\n0,0,1\n"), &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("d.csv:3") && e.contains("duplicate"), "{e}");
        let e = read(&format!("{h}1,0,1\n0.5,0,1\n"), &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not increasing"), "{e}");
        let mut u = ReadOptions::new(cols());
        u.units.insert("pedal_force".into(), "furlong".into());
        let e = read(&format!("{h}0,0,1\n1,0,1\n"), &u)
            .unwrap_err()
            .to_string();
        assert!(e.contains("furlong") && e.contains("pedal_force"), "{e}");
        let e = read(&format!("{h}0,0,1\n1,0\n"), &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("d.csv:3"), "{e}");
        let mut small = ReadOptions::new(cols());
        small.max_rows = 2;
        let e = read(&format!("{h}0,0,1\n1,0,1\n2,0,1\n"), &small)
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than 2"), "{e}");
    }
}
