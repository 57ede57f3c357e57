//! The calibrate loop on real measurements of an MR damper
//! (Dyke's white-noise tests, `../shared/data/dyke-mr-damper/train.csv`).
//!
//! The last 20 % of the record are held out: the loop never sees them, and
//! the calibrated model's error there estimates the error on the rest of the
//! record. Skipped (with a message) where the data is absent; point
//! `MRPEDAL_DYKE_DATA` at the file to use another location.

use std::path::PathBuf;

use mrpedal::measurement::adequacy::Verdict;
use mrpedal::measurement::calibrate::calibrate;
use mrpedal::measurement::data::{ReadOptions, read_csv};
use mrpedal::measurement::diagnose::{Options, Validation};
use mrpedal::measurement::rigs::damper::{CommandUnit, DamperRigModel};
use mrpedal::measurement::warnings::WarningKind;
use mrpedal::measurement::{Drive, ModelUnderTest};

fn data_file() -> Option<PathBuf> {
    let path = std::env::var_os("MRPEDAL_DYKE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../shared/data/dyke-mr-damper/train.csv")
        });
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "SKIPPED: {} not found (set MRPEDAL_DYKE_DATA)",
            path.display()
        );
        None
    }
}

#[test]
fn calibrate_on_dyke_adds_lag_and_hysteresis_and_the_error_falls() {
    let Some(path) = data_file() else { return };
    let model = DamperRigModel::bingham(CommandUnit::Volt);
    let mut read = ReadOptions::new(model.columns());
    for (k, v) in [
        ("time", "t"),
        ("displacement", "D"),
        ("velocity", "V"),
        ("command", "Y"),
        ("force", "F"),
    ] {
        read.rename.insert(k.into(), v.into());
    }
    for (k, v) in [
        ("displacement", "cm"),
        ("velocity", "cm/s"),
        ("command", "V"),
    ] {
        read.units.insert(k.into(), v.into());
    }
    let record = read_csv(&path, &read).unwrap();
    let split = record.len() * 4 / 5;
    let fit_part = record.slice(0..split);
    // The model runs over the whole record (its state right where the held-out part
    // starts); only the last 20 % are scored.
    let held_out = Validation::tail(record.clone(), split);
    let options = Options {
        drive: Drive::OpenLoop,
        ..Options::default()
    };
    let started = std::time::Instant::now();
    // Round 0 is Bingham's model, fitted: the loop fits a rig's core parameters first.
    let calibration = calibrate(
        &model,
        &fit_part,
        Some(&held_out),
        &options,
        6,
        None,
        |_| {},
    )
    .unwrap();
    let elapsed = started.elapsed().as_secs_f64();
    for r in &calibration.rounds {
        eprintln!(
            "round {}: {:<22} fit RMSE {:7.1} N, held-out RMSE {:7.1} N  ({})",
            r.round,
            r.label(),
            r.rmse_force,
            r.validation_rmse_force.unwrap_or(f64::NAN),
            r.why
        );
    }
    eprintln!("calibrate took {elapsed:.1} s");
    let added = &calibration.added;
    assert!(added.iter().any(|a| a.contains("command_lag")), "{added:?}");
    assert!(
        added.iter().any(|a| a.contains("preyield_hysteresis")),
        "{added:?}"
    );
    for w in calibration.rounds.windows(2) {
        assert!(
            w[1].rmse_force < w[0].rmse_force,
            "RMSE rose: {} -> {}",
            w[0].rmse_force,
            w[1].rmse_force
        );
    }
    let first = &calibration.rounds[0];
    let last = calibration.rounds.last().unwrap();
    // Bingham leaves about 300 N; the calibrated model must get well below the
    // hand-built Bouc-Wen's 120 N on data it never saw (115 N when this was written).
    assert!((250.0..350.0).contains(&first.validation_rmse_force.unwrap()));
    assert!(
        last.validation_rmse_force.unwrap() < 125.0,
        "held-out RMSE {}",
        last.validation_rmse_force.unwrap()
    );
    assert!(elapsed < 60.0, "calibrate took {elapsed:.1} s");

    // What the model still lacks is far above the record's noise (about 2 N on a
    // quiet stretch, its README says): unexplained, never "nothing is missing".
    let a = &calibration.adequacy;
    eprintln!("{}", a.message);
    assert_eq!(a.verdict, Verdict::Unexplained, "{}", a.message);
    assert!(
        (1.0..4.0).contains(&a.noise_floor_rmse),
        "{}",
        a.noise_floor_rmse
    );
    assert!(a.ratio > 20.0, "{}", a.ratio);
    // Every fitted value is physical, and one on a physical bound is warned about.
    let catalogue = model.parameters();
    for p in &last.parameters {
        let info = catalogue.iter().find(|i| i.name == p.name).unwrap();
        let (lo, hi) = info.physical;
        assert!(
            (lo..=hi).contains(&p.value),
            "{} = {} outside [{lo}, {hi}]",
            p.name,
            p.value
        );
        if info.at_physical_bound(p.value).is_some() {
            assert!(
                calibration
                    .warnings
                    .iter()
                    .any(|w| w.kind == WarningKind::PhysicalBound
                        && w.parameter.as_deref() == Some(p.name)),
                "{} = {} on its physical bound without a warning",
                p.name,
                p.value
            );
        }
    }
    for w in &calibration.warnings {
        eprintln!("warning: {}", w.message);
    }
}

const MAPPING: [&str; 14] = [
    "--column",
    "time=t",
    "--column",
    "displacement=D",
    "--column",
    "velocity=V",
    "--column",
    "command=Y",
    "--column",
    "force=F",
    "--unit",
    "displacement=cm",
    "--unit",
    "velocity=cm/s",
];

/// Runs `mrpedal` with `--json` and the record's mapping; what it printed.
fn json_of(mut command: std::process::Command) -> serde_json::Value {
    let out = command.arg("--json").args(MAPPING).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn calibrate_cli_prints_the_rounds_as_json() {
    let Some(path) = data_file() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let (report, params) = (tmp.path().join("report"), tmp.path().join("damper.json"));
    let mut calibrate = std::process::Command::new(env!("CARGO_BIN_EXE_mrpedal"));
    calibrate
        .arg("calibrate")
        .arg(&path)
        .arg("--report")
        .arg(&report)
        .arg("--out")
        .arg(&params)
        .args(["--rig", "damper", "--command-unit", "V", "--holdout", "0.2"]);
    let v = json_of(calibrate);
    let rounds = v["rounds"].as_array().unwrap();
    assert!(rounds.len() >= 3);
    for r in rounds {
        assert!(r["rmse_force"].is_f64() && r["validation_rmse_force"].is_f64());
    }
    assert!(v["before"]["rmse_force"].as_f64() > v["after"]["rmse_force"].as_f64());
    assert!(v["validation"]["rmse_force"].as_f64().unwrap() < 120.0);
    assert!(v["added"].as_array().unwrap().len() >= 2);
    assert_eq!(v["rig"], "damper");
    assert!(v["parameters"]["command_lag"]["value"].is_f64());
    assert_eq!(v["adequacy"]["verdict"], "unexplained");
    assert!(v["adequacy"]["ratio"].as_f64().unwrap() > 20.0);
    // The record's time column is rounded to 0.1 ms: reported, not silently used.
    assert!(
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w["kind"] == "sampling"),
        "{}",
        v["warnings"]
    );
    for r in rounds {
        assert!(
            ["start", "refit", "add"].contains(&r["action"].as_str().unwrap()),
            "{r}"
        );
    }
    // The same report as the pedal's: rounds, each round's loops, before, after, validation.
    for file in [
        "index.md",
        "report.html",
        "after_window1.svg",
        "rounds.svg",
        "round0_loops.svg",
        "after_force.svg",
        "validation_force.svg",
    ] {
        assert!(report.join(file).exists(), "{file} missing");
    }

    // The parameter file starts compare where calibrate ended: over the whole record
    // the error is that of the fitted and the held-out parts.
    let mut compare = std::process::Command::new(env!("CARGO_BIN_EXE_mrpedal"));
    compare
        .arg("compare")
        .arg(&path)
        .args(["--rig", "damper", "--params"])
        .arg(&params);
    let c = json_of(compare);
    let whole = c["rmse_force"].as_f64().unwrap();
    let (fitted, held) = (
        v["after"]["rmse_force"].as_f64().unwrap(),
        v["validation"]["rmse_force"].as_f64().unwrap(),
    );
    assert!(
        (0.95 * fitted.min(held)..1.05 * fitted.max(held)).contains(&whole),
        "{whole} against {fitted} fitted, {held} held out"
    );
    assert_eq!(c["drive"], "open-loop");
}
