//! The measurement subcommands from the outside: bad input gives a clear
//! error naming file, line and column (never a panic), outputs are never
//! replaced without --force, the --json shapes, and one set of options for every rig.

use std::io::Write;
use std::process::Output;

use crate::cli::{mrpedal, stderr, synth_hidden_friction, write};

fn assert_clean_error(o: &Output, must: &[&str]) {
    let e = stderr(o);
    assert!(!o.status.success(), "should fail: {e}");
    assert!(!e.contains("panicked"), "panic: {e}");
    for m in must {
        assert!(e.contains(m), "`{m}` not in: {e}");
    }
}

const HEADER: &str = "time,pedal_displacement,pedal_force,coil_current\n";

#[test]
fn bad_files_give_located_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("empty.csv", String::new(), vec!["empty.csv", "empty"]),
        (
            "missing.csv",
            "time,pedal_displacement,pedal_force\n0,0,1\n0.001,0,1\n".into(),
            vec!["missing.csv", "coil_current", "missing"],
        ),
        (
            "text.csv",
            format!("{HEADER}0,0,1,0\n0.001,0,abc,0\n"),
            vec!["text.csv:3", "pedal_force", "abc"],
        ),
        (
            "nan.csv",
            format!("{HEADER}0,0,1,0\n0.001,NaN,1,0\n"),
            vec!["nan.csv:3", "pedal_displacement", "finite"],
        ),
        (
            "back.csv",
            format!("# c\n{HEADER}0,0,1,0\n0.002,0,1,0\n0.001,0,1,0\n"),
            vec!["back.csv:5", "time", "not increasing"],
        ),
        (
            "dup.csv",
            format!("{HEADER}0,0,1,0\n0.001,0,1,0\n0.001,0,1,0\n"),
            vec!["dup.csv:4", "time", "duplicate"],
        ),
        (
            "short.csv",
            format!("{HEADER}0,0,1,0\n0.001,0,1\n"),
            vec!["short.csv:3"],
        ),
    ];
    for (name, text, must) in &cases {
        write(d, name, text);
        for cmd in ["compare", "diagnose"] {
            let o = mrpedal(&[cmd, name], d);
            assert_clean_error(&o, must);
        }
    }
    write(d, "ok.csv", &format!("{HEADER}0,0,1,0\n0.001,0,1,0\n"));
    let o = mrpedal(&["compare", "ok.csv", "--unit", "pedal_force=furlong"], d);
    assert_clean_error(&o, &["pedal_force", "furlong"]);
    let o = mrpedal(&["compare", "ok.csv", "--column", "pedal_force=F"], d);
    assert_clean_error(&o, &["pedal_force", "`F`"]);
    let o = mrpedal(&["compare", "nope.csv"], d);
    assert_clean_error(&o, &["nope.csv"]);
}

#[test]
fn column_and_unit_mapping_and_a_million_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Another rig's names and units: cm, kN, mA; non-uniform time.
    let mut f = std::io::BufWriter::new(std::fs::File::create(d.join("big.csv")).unwrap());
    writeln!(f, "# rig: other\nt,x_cm,F_kN,I_mA").unwrap();
    let mut t: f64 = 0.0;
    for k in 0..1_000_000u64 {
        t += if k % 2 == 0 { 0.0009 } else { 0.0011 };
        let s = 6.0 * (1.0 - (t * 0.5).cos());
        writeln!(f, "{t:.7},{s:.5},0.01,0").unwrap();
    }
    drop(f);
    let o = mrpedal(
        &[
            "compare",
            "big.csv",
            "--json",
            "--column",
            "time=t",
            "--column",
            "pedal_displacement=x_cm",
            "--column",
            "pedal_force=F_kN",
            "--column",
            "coil_current=I_mA",
            "--unit",
            "pedal_displacement=cm",
            "--unit",
            "pedal_force=kN",
            "--unit",
            "coil_current=mA",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["samples"], 1_000_000);
    assert!(v["mae_force"].as_f64().unwrap().is_finite());
}

#[test]
fn workflow_json_shapes_and_no_overwrite_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    synth_hidden_friction(d, "ramp-high");
    let before = std::fs::read(d.join("d.csv")).unwrap();
    let o = mrpedal(&["synth", "--scenario", "ramp-low", "--out", "d.csv"], d);
    assert_clean_error(&o, &["d.csv", "--force"]);
    assert_eq!(std::fs::read(d.join("d.csv")).unwrap(), before);

    let model = ["--effects", "spring,viscous,coil_lag,hysteresis,inertia"];
    let mut args = vec!["diagnose", "d.csv", "--json"];
    args.extend(model);
    let o = mrpedal(&args, d);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["baseline"]["mae_force"].as_f64().unwrap() > 3.0);
    assert!(v["baseline"]["rmse_force"].is_number());
    assert_eq!(v["ranking"][0]["effect"], "friction");
    assert_eq!(v["ranking"][0]["significant"], true);
    assert!(v["ranking"][0]["explained_fraction"].as_f64().unwrap() > 0.5);
    // The verdict on the residual and the warnings, with the keys the JSON format promises (docs/measurement.md, "The commands").
    for key in ["noise_floor_rmse", "residual_rmse", "ratio"] {
        assert!(v["adequacy"][key].is_f64(), "{key}: {}", v["adequacy"]);
    }
    assert!(["at-noise", "unexplained"].contains(&v["adequacy"]["verdict"].as_str().unwrap()));
    assert!(v["warnings"].is_array());
    // The reference the changes are scored against: the model as given, its free parameters fitted.
    assert!(v["reference"]["parameters"].is_object());
    // Sensor faults are candidates next to the physical effects.
    let ranked: Vec<&str> = v["ranking"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|c| c["effect"].as_str())
        .collect();
    assert!(
        ranked.contains(&"sensor_force_offset") && ranked.contains(&"sensor_force_gain"),
        "{ranked:?}"
    );

    std::fs::write(d.join("p.json"), "keep").unwrap();
    let mut args = vec![
        "fit", "d.csv", "--add", "friction", "--out", "p.json", "--json",
    ];
    args.extend(model);
    let o = mrpedal(&args, d);
    assert_clean_error(&o, &["p.json", "--force"]);
    assert_eq!(std::fs::read_to_string(d.join("p.json")).unwrap(), "keep");
    args.push("--force");
    let o = mrpedal(&args, d);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (b, a) = (
        v["before"]["mae_force"].as_f64().unwrap(),
        v["after"]["mae_force"].as_f64().unwrap(),
    );
    assert!(a < 0.5 * b, "{b} -> {a}");
    assert_eq!(v["added"][0], "friction");
    assert!(v["parameters"]["friction_force"]["value"].as_f64().unwrap() > 18.0);

    // The calibrated file is accepted by compare and reproduces the fit's error.
    let o = mrpedal(&["compare", "d.csv", "--params", "p.json", "--json"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((c["mae_force"].as_f64().unwrap() - a).abs() < 1e-9);

    let mut args = vec!["calibrate", "d.csv", "--json", "--report", "rep"];
    args.extend(model);
    let o = mrpedal(&args, d);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["added"], serde_json::json!(["friction"]));
    for r in v["rounds"].as_array().unwrap() {
        assert!(
            ["start", "refit", "add"].contains(&r["action"].as_str().unwrap()),
            "{r}"
        );
    }
    assert_eq!(v["rounds"][1]["action"], "add");
    // (A noise-free model against the virtual rig's noisy current loop may stay
    // above twice the floor: docs/model.md §14.)
    assert!(["at-noise", "unexplained"].contains(&v["adequacy"]["verdict"].as_str().unwrap()));
    assert!(v["warnings"].is_array());
    assert!(v["after"]["mae_force"].as_f64().unwrap() < v["before"]["mae_force"].as_f64().unwrap());
    assert!(d.join("rep/index.md").exists() && d.join("rep/report.html").exists());
    let html = std::fs::read_to_string(d.join("rep/report.html")).unwrap();
    assert!(html.contains("<h2>Rounds</h2>") && html.contains("id=\"after_force\""));
    let o = mrpedal(&args, d);
    assert_clean_error(&o, &["rep", "--force"]);
}

#[test]
fn pedal_holdout_and_rig_options() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    synth_hidden_friction(d, "intermittent");
    let model = ["--effects", "spring,viscous,coil_lag,hysteresis,inertia"];
    // --holdout works for the pedal as for the damper: the end of the record is only compared with.
    let mut args = vec![
        "calibrate",
        "d.csv",
        "--holdout",
        "0.3",
        "--json",
        "--max-rounds",
        "1",
    ];
    args.extend(model);
    let o = mrpedal(&args, d);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rig"], "pedal");
    assert_eq!(v["added"][0], "friction");
    for r in v["rounds"].as_array().unwrap() {
        assert!(r["validation_rmse_force"].is_f64(), "{r}");
    }
    let (held, fitted) = (
        v["validation"]["rmse_force"].as_f64().unwrap(),
        v["after"]["rmse_force"].as_f64().unwrap(),
    );
    assert!(
        held < 2.0 * fitted,
        "held-out {held} against fitted {fitted}"
    );

    for (extra, must) in [
        (
            vec!["--holdout", "0.3", "--validate", "d.csv"],
            vec!["--holdout", "exclude"],
        ),
        (vec!["--holdout", "1.5"], vec!["--holdout 1.5", "between"]),
        (
            vec!["--rig", "damper", "--controller", "pid"],
            vec!["--controller", "pedal"],
        ),
        (
            vec!["--command-unit", "V"],
            vec!["--command-unit", "damper"],
        ),
        (vec!["--rig", "bench"], vec!["bench", "pedal", "damper"]),
        (
            vec!["--effects", "spring,flux"],
            vec!["--effects", "flux", "coil_lag"],
        ),
    ] {
        let mut args = vec!["calibrate", "d.csv"];
        args.extend(extra);
        assert_clean_error(&mrpedal(&args, d), &must);
    }
    // A damper record is read with the damper's columns.
    let o = mrpedal(&["compare", "d.csv", "--rig", "damper"], d);
    assert_clean_error(&o, &["d.csv", "displacement", "--column"]);
}

/// `simulate` writes a measurement record: the documented header, the
/// `phase_codes` line, every value read back bit for bit, and `compare` and
/// `diagnose` take it as they take a rig's record.
#[test]
fn a_simulated_run_reads_back_as_a_measurement() {
    use mrpedal::measurement::data::{self, Measurement, ReadOptions};
    use mrpedal::measurement::model::{ColumnDef, Quantity};
    use mrpedal::vehicle::{FlywheelBench, VehicleKind};

    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let o = mrpedal(&["simulate", "--scenario", "stepped", "--out", "s.csv"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(d.join("s.csv")).unwrap();
    let header = text.lines().find(|l| !l.starts_with('#')).unwrap();
    assert_eq!(
        header,
        "time,pedal_displacement,pedal_force,coil_current,pedal_velocity,pwm_duty,\
         reference_force,target_current,pedal_velocity_estimate,rtz_active,brake_demand,\
         phase,brake_torque,vehicle_speed"
    );
    let read = data::read_csv(
        &d.join("s.csv"),
        &ReadOptions::new(
            data::recording_order()
                .into_iter()
                .map(|name| ColumnDef::required(name, Quantity::Ratio))
                .collect(),
        ),
    )
    .unwrap();
    for key in ["scenario", "controller", "effects", "generator"] {
        assert!(read.meta(key).is_some(), "no `# {key}:` line");
    }
    assert_eq!(
        read.meta("phase_codes"),
        Some("1 pressing, 0 holding, -1 releasing")
    );

    let scenario = mrpedal::scenario::by_name("stepped", 0).unwrap();
    let mut options = mrpedal::sim::RunOptions::new(mrpedal::params::SystemParams::default());
    options.vehicle = Some(VehicleKind::Bench(FlywheelBench::default()));
    let native = Measurement::from_recording(&mrpedal::sim::run(&scenario, &options).unwrap());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&read.time), bits(&native.time));
    assert_eq!(read.channels.len(), native.channels.len());
    for (name, values) in &native.channels {
        assert_eq!(bits(read.channel(name).unwrap()), bits(values), "{name}");
    }
    let phases: std::collections::BTreeSet<i64> = read
        .channel("phase")
        .unwrap()
        .iter()
        .map(|&p| p as i64)
        .collect();
    assert_eq!(phases, [-1, 0, 1].into());

    let json = |command: &str| -> serde_json::Value {
        let o = mrpedal(&[command, "s.csv", "--json"], d);
        assert!(o.status.success(), "{command}: {}", stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let compared = json("compare");
    assert_eq!(compared["samples"], read.len());
    let mae = compared["mae_force"].as_f64().unwrap();
    assert_eq!(mae, 0.0, "the model on its own run, read back");
    let diagnosed = json("diagnose");
    assert_eq!(diagnosed["baseline"]["mae_force"].as_f64(), Some(mae));
}

/// A record's CSV text with `change(column, value)` applied to every cell
/// (`#` lines kept): a unit, a sign or an epoch a rig's logger might give it.
fn transformed(text: &str, change: impl Fn(&str, f64) -> f64) -> String {
    let mut out = String::new();
    let mut header: Option<Vec<String>> = None;
    for line in text.lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            out.push_str(line);
        } else if let Some(names) = &header {
            let cells: Vec<String> = (names.iter().zip(line.split(',')))
                .map(|(name, cell)| format!("{:?}", change(name, cell.parse().unwrap())))
                .collect();
            out.push_str(&cells.join(","));
        } else {
            header = Some(line.split(',').map(str::to_string).collect());
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// A bare damper on a test machine (Bouc–Wen, a lagging command, a load
/// cell 40 N off) under two sines of `amplitude` m, 0.5 ms samples, SI.
fn damper_record(amplitude: f64) -> String {
    use mrpedal::measurement::ModelUnderTest;
    use mrpedal::measurement::rigs::damper::{CommandUnit, DamperRigModel};
    let mut truth = DamperRigModel::bingham(CommandUnit::Ampere);
    for name in ["preyield_hysteresis", "command_lag"] {
        let e = truth.effect(name).unwrap();
        truth.set_enabled(e, true);
    }
    let n = 6000;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * 5e-4).collect();
    let (a, b) = (amplitude, 0.4 * amplitude);
    let x: Vec<f64> = (time.iter())
        .map(|t| a * (7.0 * t).sin() + b * (31.0 * t).sin())
        .collect();
    let v: Vec<f64> = (time.iter())
        .map(|t| 7.0 * a * (7.0 * t).cos() + 31.0 * b * (31.0 * t).cos())
        .collect();
    let u: Vec<f64> = (time.iter())
        .map(|t| if (t * 2.3).fract() < 0.5 { 0.2 } else { 1.4 })
        .collect();
    let f = truth.force(&time, &x, &v, &u);
    let mut csv = String::from("time,displacement,velocity,command,force\n");
    for k in 0..n {
        let noise = 2.0 * ((k * 7919 % 1000) as f64 / 1000.0 - 0.5);
        csv.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?}\n",
            time[k],
            x[k],
            v[k],
            u[k],
            f[k] + 40.0 + noise
        ));
    }
    csv
}

/// Whether `text` has `option` whole (`=m` is not `=mm`).
fn says(text: &str, option: &str) -> bool {
    text.match_indices(option).any(|(at, _)| {
        (text[at + option.len()..].chars().next())
            .is_none_or(|c| !(c.is_alphanumeric() || c == '/'))
    })
}

/// `compare --json` on `file` with `extra` options: the JSON, or the error text.
fn compared(d: &std::path::Path, file: &str, extra: &[&str]) -> Result<serde_json::Value, String> {
    let mut args = vec!["compare", file, "--json"];
    args.extend(extra);
    let o = mrpedal(&args, d);
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "panic: {e}");
    if o.status.success() {
        Ok(serde_json::from_slice(&o.stdout).unwrap())
    } else {
        assert!(o.stdout.is_empty(), "a refusal prints no result");
        Err(e)
    }
}

/// A column's role in a record: its name differs from rig to rig.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    Time,
    X,
    V,
    F,
}

/// A fault of a rig's logger or of the options a record is read with.
struct Fault {
    what: &'static str,
    /// What the logger did to each column.
    change: fn(Role, f64) -> f64,
    /// The units the record is (wrongly) read with.
    read_as: &'static [(Role, &'static str)],
    /// The units the message must name, which read it as the original.
    fix: &'static [(Role, &'static str)],
}

const FAULTS: [Fault; 5] = [
    Fault {
        what: "millimetres read as metres",
        change: |r, y| {
            if matches!(r, Role::X | Role::V) {
                1e3 * y
            } else {
                y
            }
        },
        read_as: &[],
        fix: &[(Role::X, "mm"), (Role::V, "mm/s")],
    },
    Fault {
        what: "metres declared as millimetres",
        change: |_, y| y,
        read_as: &[(Role::X, "mm")],
        fix: &[(Role::X, "m")],
    },
    Fault {
        what: "the displacement counting the other way",
        change: |r, y| {
            if matches!(r, Role::X | Role::V) {
                -y
            } else {
                y
            }
        },
        read_as: &[],
        fix: &[(Role::X, "-m"), (Role::V, "-m/s")],
    },
    Fault {
        what: "the force counting the other way",
        change: |r, y| if r == Role::F { -y } else { y },
        read_as: &[],
        fix: &[(Role::F, "-N")],
    },
    Fault {
        what: "time in milliseconds",
        change: |r, y| if r == Role::Time { 1e3 * y } else { y },
        read_as: &[],
        fix: &[(Role::Time, "ms")],
    },
];

/// Issue 20, 1: what cannot be a record of the rig as read is refused with
/// the fix, for both rigs; the fix the message names reads it as the
/// original (the same error); an epoch clock is shifted with a note. Each
/// rig's record and the sizes of the faults are drawn at random.
#[test]
fn impossible_units_and_signs_are_refused_with_their_fix() {
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::{Rng, SeedableRng};
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * (rng.next_u64() as f64 / u64::MAX as f64);
    let scenario = ["ramp-low", "ramp-high", "intermittent"][(uniform(0.0, 2.999)) as usize];
    let seed = format!("{}", uniform(1.0, 1000.0) as u64);
    let o = mrpedal(
        &[
            "synth",
            "--scenario",
            scenario,
            "--seed",
            &seed,
            "--out",
            "pedal.csv",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let pedal = std::fs::read_to_string(d.join("pedal.csv")).unwrap();
    let damper = damper_record(uniform(0.004, 0.02));
    let epoch = uniform(1.0e9, 1.8e9);
    // rig, its columns (displacement, velocity, force), its options.
    let rigs: [(&str, &str, [&str; 3], Vec<&str>); 2] = [
        (
            "pedal",
            &pedal,
            ["pedal_displacement", "pedal_velocity", "pedal_force"],
            vec![],
        ),
        (
            "damper",
            &damper,
            ["displacement", "velocity", "force"],
            vec!["--rig", "damper"],
        ),
    ];
    for (rig, text, [x, v, f], options) in rigs {
        std::fs::write(d.join(format!("{rig}.csv")), text).unwrap();
        let original = compared(d, &format!("{rig}.csv"), &options).unwrap();
        let mae = original["mae_force"].as_f64().unwrap();
        let name = |role: Role| match role {
            Role::Time => "time",
            Role::X => x,
            Role::V => v,
            Role::F => f,
        };
        let role = |column: &str| {
            [Role::Time, Role::X, Role::V, Role::F]
                .into_iter()
                .find(|r| name(*r) == column)
        };
        let units = |list: &[(Role, &str)]| -> Vec<String> {
            list.iter()
                .flat_map(|(r, u)| ["--unit".to_string(), format!("{}={u}", name(*r))])
                .collect()
        };
        for fault in FAULTS {
            let file = format!("{rig}-{}.csv", fault.what.replace(' ', "-"));
            let changed = transformed(text, |c, y| role(c).map_or(y, |r| (fault.change)(r, y)));
            std::fs::write(d.join(&file), changed).unwrap();
            let mut args: Vec<String> = options.iter().map(|o| o.to_string()).collect();
            args.extend(units(fault.read_as));
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let what = fault.what;
            let e = compared(d, &file, &args)
                .map(|v| v["warnings"].to_string())
                .expect_err(&format!("{rig}, {what}: accepted"));
            let fix = units(fault.fix);
            for pair in fix.chunks(2) {
                let m = pair.join(" ");
                assert!(says(&e, &m), "{rig}, {what}: `{m}` not in {e}");
            }
            // Read as the message says: the original's error.
            let mut args: Vec<&str> = options.clone();
            args.extend(fix.iter().map(String::as_str));
            let v =
                compared(d, &file, &args).unwrap_or_else(|e| panic!("{rig}, {what}, fixed: {e}"));
            let again = v["mae_force"].as_f64().unwrap();
            assert!(
                (again - mae).abs() < 1e-6 * mae.max(1.0),
                "{rig}, {what}: {again} against {mae}"
            );
        }
        // An epoch clock: shifted to 0 with a note, the same error.
        let file = format!("{rig}-epoch.csv");
        std::fs::write(
            d.join(&file),
            transformed(text, |c, y| if c == "time" { y + epoch } else { y }),
        )
        .unwrap();
        let v = compared(d, &file, &options).unwrap();
        let again = v["mae_force"].as_f64().unwrap();
        assert!(
            (again - mae).abs() < 1e-3 * mae.max(1.0),
            "{rig}, epoch {epoch}: {again} against {mae}"
        );
        assert!(
            v["warnings"]
                .as_array()
                .unwrap()
                .iter()
                .any(|w| w["kind"] == "time-base"
                    && w["message"].as_str().unwrap().contains("time starts at")),
            "{rig}: {}",
            v["warnings"]
        );
    }
}

/// What is merely unusual stays a warning: a pedal that hardly moves, a
/// still one, are read (and judged not excited), not refused.
#[test]
fn what_is_merely_unusual_is_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    synth_hidden_friction(d, "ramp-medium");
    let text = std::fs::read_to_string(d.join("d.csv")).unwrap();
    for (name, scale) in [("small.csv", 5e-3), ("still.csv", 0.0)] {
        let changed = transformed(&text, |c, y| match c {
            "pedal_displacement" => 0.05 + scale * y,
            "pedal_velocity" => scale * y,
            _ => y,
        });
        std::fs::write(d.join(name), changed).unwrap();
        let v = compared(d, name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!v["warnings"].as_array().unwrap().is_empty(), "{name}");
    }
}
