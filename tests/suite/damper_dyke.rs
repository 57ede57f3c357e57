//! The calibrate loop on real measurements of an MR damper
//! (Dyke's white-noise tests, `../shared/data/dyke-mr-damper/train.csv`).
//!
//! The last 20 % of the record are held out: the loop never sees them, and
//! the calibrated model's error there estimates the error on the rest of the
//! record. Skipped (with a message) where the data is absent; point
//! `MRPEDAL_DYKE_DATA` at the file to use another location.
//!
//! The loop runs once, through the command line (which calls the library's
//! `calibrate`): the rounds, the verdict and the physical ranges are checked
//! on its JSON, the report and the parameter file on what it wrote.

use std::path::PathBuf;

use mrpedal::measurement::ModelUnderTest;
use mrpedal::measurement::rigs::damper::{CommandUnit, DamperRigModel};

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
fn calibrate_on_dyke_adds_lag_and_hysteresis_and_the_error_falls() {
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
    let started = std::time::Instant::now();
    let v = json_of(calibrate);
    let elapsed = started.elapsed().as_secs_f64();
    eprintln!("calibrate took {elapsed:.1} s");
    assert!(elapsed < 60.0, "calibrate took {elapsed:.1} s");
    let rounds = v["rounds"].as_array().unwrap();
    assert!(rounds.len() >= 3);
    check_rounds(&v);
    check_verdict_and_ranges(&v);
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
    // The same report as the pedal's: rounds, each round's loops, before, after,
    // validation; its charts inline in report.html, no SVG file beside it.
    for file in ["index.md", "report.html"] {
        assert!(report.join(file).exists(), "{file} missing");
    }
    let html = std::fs::read_to_string(report.join("report.html")).unwrap();
    for chart in [
        "after_window1",
        "round0_loops",
        "before_force",
        "after_force",
        "validation_force",
    ] {
        assert!(
            html.contains(&format!("<div class=\"chart\" id=\"{chart}\"><svg")),
            "chart {chart} missing"
        );
    }
    assert!(html.contains("<h2>Rounds</h2>") && html.len() < 1_500_000);
    let svgs = std::fs::read_dir(&report)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert_eq!(svgs, 0, "SVG files beside report.html");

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

/// The loop adds the command's lag and the pre-yield hysteresis, every round
/// lowers the error, and the held-out error ends well below Bingham's.
fn check_rounds(v: &serde_json::Value) {
    let rounds = v["rounds"].as_array().unwrap();
    for r in rounds {
        eprintln!(
            "round {}: {:<8} {:<22} fit RMSE {:7.1} N, held-out RMSE {:7.1} N",
            r["round"], r["action"], r["added"], r["rmse_force"], r["validation_rmse_force"]
        );
    }
    let added = crate::cli::added(v);
    assert!(added.contains(&"command_lag"), "{added:?}");
    assert!(added.contains(&"preyield_hysteresis"), "{added:?}");
    let rmse = |r: &serde_json::Value| r["rmse_force"].as_f64().unwrap();
    for w in rounds.windows(2) {
        assert!(
            rmse(&w[1]) < rmse(&w[0]),
            "RMSE rose: {} -> {}",
            rmse(&w[0]),
            rmse(&w[1])
        );
    }
    // Bingham leaves about 300 N on the held-out part; the calibrated model
    // gets below the hand-built Bouc-Wen's 120 N (114 N when this was written).
    let held_out = |r: &serde_json::Value| r["validation_rmse_force"].as_f64().unwrap();
    assert!((250.0..350.0).contains(&held_out(&rounds[0])));
    assert!(held_out(rounds.last().unwrap()) < 120.0);
}

/// What the model still lacks is far above the record's noise (about 2 N on a
/// quiet stretch): unexplained, never "nothing is missing". Every fitted value
/// is physical, and one on a physical bound is warned about.
fn check_verdict_and_ranges(v: &serde_json::Value) {
    let a = &v["adequacy"];
    eprintln!("{}", v["remaining"]);
    assert_eq!(a["verdict"], "unexplained", "{a}");
    let floor = a["noise_floor_rmse"].as_f64().unwrap();
    assert!((1.0..4.0).contains(&floor), "{floor}");
    assert!(a["ratio"].as_f64().unwrap() > 20.0, "{a}");
    let warnings = v["warnings"].as_array().unwrap();
    let catalogue = DamperRigModel::bingham(CommandUnit::Volt).parameters();
    let fitted = v["parameters"].as_object().unwrap();
    assert!(fitted.len() >= 4, "{fitted:?}");
    for (name, p) in fitted {
        let value = p["value"].as_f64().unwrap();
        let info = catalogue.iter().find(|i| i.name == name).unwrap();
        let (lo, hi) = info.physical;
        assert!(
            (lo..=hi).contains(&value),
            "{name} = {value} outside [{lo}, {hi}]"
        );
        if info.at_physical_bound(value).is_some() {
            assert!(
                warnings
                    .iter()
                    .any(|w| w["kind"] == "physical-bound" && w["parameter"] == name.as_str()),
                "{name} = {value} on its physical bound without a warning"
            );
        }
    }
    for w in warnings {
        eprintln!("warning: {}", w["message"]);
    }
}
