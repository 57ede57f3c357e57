//! Where a report came from: the tool and its version, the command line,
//! the input files (size and a content hash), how their columns and units
//! were read, and when. A report read a month later, or by someone else,
//! says what made it.

use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use super::data::{self, Measurement, ReadOptions};

/// One input file.
#[derive(Clone, Debug)]
pub struct Input {
    /// As the command named it.
    pub path: String,
    /// What it was used for: "record", "validation record".
    pub role: &'static str,
    pub bytes: Option<u64>,
    /// FNV-1a, 64 bits, of the file's bytes, hexadecimal.
    pub hash: Option<String>,
    pub rows: usize,
    pub duration: f64,
    /// `# key: value` lines of the file.
    pub metadata: Vec<(String, String)>,
}

/// How one canonical column was read.
#[derive(Clone, Debug)]
pub struct ColumnRead {
    pub name: String,
    /// The file's header name it came from.
    pub column: String,
    /// The unit the file's values were read in (converted to SI).
    pub unit: String,
    /// Whether the unit was given (`--unit`) or the SI default.
    pub unit_given: bool,
}

#[derive(Clone, Debug)]
pub struct Provenance {
    pub tool: String,
    /// The rig the record was read as.
    pub rig: String,
    pub command: String,
    pub inputs: Vec<Input>,
    pub columns: Vec<ColumnRead>,
    /// UTC, ISO 8601 (`SOURCE_DATE_EPOCH` if set, for reproducible reports).
    pub date: String,
}

impl Provenance {
    /// For a run on `record` (and `validation`, if one was read from another file).
    pub fn of(
        rig: &str,
        record: &Measurement,
        validation: Option<&Measurement>,
        read: &ReadOptions,
    ) -> Self {
        let mut inputs = vec![input(record, "record")];
        if let Some(v) = validation.filter(|v| v.source != record.source) {
            inputs.push(input(v, "validation record"));
        }
        Self {
            tool: format!("mrpedal {}", env!("CARGO_PKG_VERSION")),
            rig: rig.to_string(),
            command: command_line(),
            inputs,
            columns: columns(record, read),
            date: now(),
        }
    }
}

fn input(m: &Measurement, role: &'static str) -> Input {
    let bytes = std::fs::read(Path::new(&m.source)).ok();
    Input {
        path: m.source.clone(),
        role,
        bytes: bytes.as_ref().map(|b| b.len() as u64),
        hash: bytes.as_deref().map(|b| format!("{:016x}", fnv1a(b))),
        rows: m.len(),
        duration: m.duration(),
        metadata: m.metadata.clone(),
    }
}

/// Time and every column of the rig the record has, with the file's name and unit for it.
fn columns(record: &Measurement, read: &ReadOptions) -> Vec<ColumnRead> {
    let time = data::ColumnDef::required("time", data::Quantity::Time);
    std::iter::once(time)
        .chain(read.columns.iter().copied())
        .filter(|c| c.name == "time" || record.channels.contains_key(c.name))
        .map(|c| {
            let given = read.units.get(c.name);
            ColumnRead {
                name: c.name.to_string(),
                column: read
                    .rename
                    .get(c.name)
                    .cloned()
                    .unwrap_or_else(|| c.name.to_string()),
                unit: given.cloned().unwrap_or_else(|| {
                    data::units_of(c.quantity)
                        .first()
                        .map(|u| u.0.to_string())
                        .unwrap_or_default()
                }),
                unit_given: given.is_some(),
            }
        })
        .collect()
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The process's command line, each argument quoted for a POSIX shell where it needs it.
fn command_line() -> String {
    let mut args = std::env::args_os().map(|a| a.to_string_lossy().into_owned());
    let program = args
        .next()
        .map(|p| {
            Path::new(&p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or(p)
        })
        .unwrap_or_else(|| "mrpedal".into());
    std::iter::once(program)
        .chain(args)
        .map(|a| quoted(&a))
        .collect::<Vec<_>>()
        .join(" ")
}

fn quoted(arg: &str) -> String {
    let plain = !arg.is_empty()
        && arg
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+%@".contains(c));
    if plain {
        arg.to_string()
    } else {
        format!("'{}'", arg.replace('\'', r"'\''"))
    }
}

/// Now (or `SOURCE_DATE_EPOCH`), UTC, as `2024-05-01 12:34:56 UTC`.
fn now() -> String {
    let seconds = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map(|d| d.as_secs() as i64)
                .unwrap_or(0)
        });
    utc(seconds)
}

/// Seconds since 1970 as a UTC date and time (the proleptic Gregorian calendar).
fn utc(seconds: i64) -> String {
    let (days, rest) = (seconds.div_euclid(86_400), seconds.rem_euclid(86_400));
    // Howard Hinnant's days-to-civil.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_and_quoting() {
        assert_eq!(utc(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc(951_782_400), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc(1_735_689_599), "2024-12-31 23:59:59 UTC");
        assert_eq!(quoted("--column"), "--column");
        assert_eq!(quoted("pedal_force=F"), "pedal_force=F");
        assert_eq!(quoted("my file.csv"), "'my file.csv'");
        assert_eq!(quoted("it's"), r"'it'\''s'");
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
    }
}
